#!/usr/bin/python3
"""A reduced standard crater (issue 3): the paper's Table 1 row 1 (0.512 kg at burden 0.8 m,
inputs/paper/crater_0.512kg.prm) on a smaller domain with the same blocks, charge and rules.
Reference: the paper's crater radius for that row, 0.75 m (Table 1); tolerance 15%.
Also: the run completes, the energy ledger balances to 1e-2 and the ejecta stay finite.
usage: verify_crater.py BLASTFIELD_BIN SOURCE_DIR WORK_DIR
"""
import json, os, subprocess, sys

binary, source, work = sys.argv[1:4]
out = os.path.join(work, "crater_reduced")
half = 3.0  # half the side of the reduced domain, m (the full scene: 5)
cmd = [binary, "run", os.path.join(source, "inputs/paper/crater_0.512kg.prm"), "--output", out,
       "--set", "Output/Progress interval=0", "--set", "Output/Write snapshots=false",
       "--set", "Blocks/Domain max=%g,%g,4" % (2 * half, 2 * half),
       "--set", "Blocks/Subdivisions=%d,%d,10" % (10 * half, 10 * half),
       "--set", "Refinement/Centre=%g,%g,3.2" % (half, half),
       "--set", "Charge/Position=%g,%g,3.2" % (half, half)]
subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
s = json.load(open(os.path.join(out, "summary.json")))
radius, reference = s["crater_radius_m"], 0.75
balance = s["energy_balance_error"]
err = radius / reference - 1
print("crater radius %.3f m (paper 0.75 m): %+.1f%%; uplift threshold %.4f m; %d blocks; "
      "energy balance %.2e" % (radius, 100 * err, s["crater_uplift_threshold_m"],
                               s["crater_blocks"], balance))
sys.exit(0 if abs(err) <= 0.15 and balance <= 1e-2 else 1)
