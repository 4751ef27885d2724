#!/usr/bin/python3
"""The paper's cavity scenes (inputs/paper/cavity_pressure_*.prm) against the static elastic
cavity (tools/cavity_static.py: the gas adiabat, eq. 19-22, against the Lame expansion of a
cavity in an infinite elastic medium, dV/V = 3p/(4G)).

1. With joints that cannot break, the cavity pressure settles on the elastic one: the mean over
   the last third of the run within 5%, for the refined cavity in both readings of the charge
   (`charge plus expansion`: 0.03 kg; `charge blocks`: the blocks are the explosive) and for the
   unrefined one in the `charge blocks` reading (the same static pressure: it is scale-free).
2. With the paper's joints (c 4.16 MPa, no tension), the refined cavity settles at least 20%
   below it, with breakage in the ledger: breaking rock gives way (paper section 4.2(1)).
3. The paper's comparison, in the `charge blocks` reading: the refined cavity pressure is below
   the unrefined one from the start for at least 0.5 ms, and over that window the refined mesh's
   breakage (its unbreakable minus its breakable pressure) accounts for at least 80% of the
   mean gap (docs/paper_reproduction.md, section 4.2(1)).
usage: verify_cavity_static.py BLASTFIELD_BIN SOURCE_DIR WORK_DIR
"""
import json, os, subprocess, sys
import numpy as np

binary, source, work = sys.argv[1:4]
sys.path.insert(0, os.path.join(source, "tools"))
from cavity_static import static_pressure

UNBREAKABLE = ["--set", "Rock/Cohesion=1e13", "--set", "Rock/Tensile strength=1e13"]


def run(name, scene, extra, history=None):
    out = os.path.join(work, "cavity_static", name)
    subprocess.run([binary, "run", os.path.join(source, "inputs/paper", scene), "--output", out,
                    "--set", "Output/Progress interval=0", "--set", "Output/Write snapshots=false"]
                   + extra, check=True, stdout=subprocess.DEVNULL)
    rows = [l for l in open(os.path.join(out, "cavity.csv")) if not l.startswith("#")][1:]
    t, p = zip(*[(float(r.split(",")[0]), float(r.split(",")[2])) for r in rows])
    if history is not None:
        history[name] = (t, p)
    late = [pi for ti, pi in zip(t, p) if ti >= 2 * t[-1] / 3]
    s = json.load(open(os.path.join(out, "summary.json")))
    return sum(late) / len(late), static_pressure(out), s


ok = True
histories = {}
for name, scene, extra in [
        ("refined_charge_unbreakable", "cavity_pressure_refined.prm", UNBREAKABLE),
        ("refined_blocks_unbreakable", "cavity_pressure_refined_charge_blocks.prm", UNBREAKABLE),
        ("unrefined_blocks_unbreakable", "cavity_pressure_unrefined_charge_blocks.prm",
         UNBREAKABLE)]:
    p, ref, s = run(name, scene, extra, histories)
    err = p / ref - 1
    good = abs(err) <= 0.05 and s["energy"]["breakage_J"] == 0
    ok &= good
    print("%-30s late mean %.4g Pa, elastic %.4g Pa: %+.1f%% (tolerance 5%%) %s"
          % (name, p, ref, 100 * err, "ok" if good else "FAILED"))

p, ref, s = run("refined_blocks", "cavity_pressure_refined_charge_blocks.prm", [], histories)
brk = s["energy"]["breakage_J"]
good = p <= 0.8 * ref and brk > 0 and s["energy_balance_error"] <= 1e-3
ok &= good
print("%-30s late mean %.4g Pa = %.2f of the elastic %.4g Pa (must be <= 0.8); breakage %.4g J; "
      "balance %.2e %s" % ("refined_blocks (breakable)", p, p / ref, ref, brk,
                           s["energy_balance_error"], "ok" if good else "FAILED"))
run("unrefined_blocks", "cavity_pressure_unrefined_charge_blocks.prm", [], histories)
grid = np.linspace(0, 3e-3, 3001)
P = {k: np.interp(grid, *v) for k, v in histories.items()}
gap = P["unrefined_blocks"] - P["refined_blocks"]
above = (gap < 0) & (grid > 0)   # both start at P0
below_until = grid[np.argmax(above)] if above.any() else grid[-1]
window = grid < below_until
breakage = (P["refined_blocks_unbreakable"] - P["refined_blocks"])[window].mean()
share = breakage / gap[window].mean()
good = below_until >= 5e-4 and share >= 0.8
ok &= good
print("refined below unrefined (charge blocks) until %.3g ms (must be >= 0.5); mean gap %.4g Pa, "
      "of it the refined mesh's breakage %.4g Pa = %.2f (must be >= 0.8) %s"
      % (below_until * 1e3, gap[window].mean(), breakage, share, "ok" if good else "FAILED"))
sys.exit(0 if ok else 1)
