#!/usr/bin/python3
"""Plane P and S waves down a column of blocks (issue 2, test 1).

Runs the shipped scenes inputs/verification/dem_p_wave.prm and dem_s_wave.prm through the
command line and checks, at receivers 10-70 m down the column:
  - the front speed (time of the half-amplitude crossing between receivers) against
    c_p = sqrt((lambda + 2 mu)/rho) and c_s = sqrt(mu/rho): within 2%;
  - the particle velocity behind the front (mean over the ringing) against sigma/(rho c):
    within 3%.
usage: verify_waves.py BLASTFIELD_BIN SOURCE_DIR WORK_DIR {p|s}
"""
import subprocess, sys, os
import numpy as np
import h5py

binary, source, work, kind = sys.argv[1:5]
rho, E, nu, load = 2400.0, 18e9, 0.25, 1e6
lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
c = np.sqrt((lam + 2 * mu) / rho) if kind == "p" else np.sqrt(mu / rho)
component = 2 if kind == "p" else 0
sign = -1 if kind == "p" else 1   # the pressure pushes down (-z); the traction is along +x
scene = os.path.join(source, "inputs/verification/dem_%s_wave.prm" % kind)
out = os.path.join(work, "waves_" + kind)
subprocess.run([binary, "run", scene, "--output", out, "--set", "Output/Progress interval=0",
                "--set", "Output/Write snapshots=false"], check=True, stdout=subprocess.DEVNULL)
with h5py.File(os.path.join(out, "receivers.h5")) as f:
    t, v, pos = f["/time"][:], f["/velocity"][:], f["/positions"][:]
v_ref = load / (rho * c)
arrival, plateau = [], []
for r in range(len(pos)):
    s = sign * v[r, :, component]
    k = int(np.argmax(s > 0.5 * v_ref))
    assert k > 0, "the wave never reached receiver %d" % r
    arrival.append(t[k - 1] + (0.5 * v_ref - s[k - 1]) / (s[k] - s[k - 1]) * (t[k] - t[k - 1]))
    # mean from 1 to 6 ms after the front (the lattice rings around the plateau)
    window = (t > arrival[-1] + 1e-3) & (t < arrival[-1] + 6e-3)
    plateau.append(np.mean(s[window]))
depth = pos[0, 2] - pos[:, 2]
speed = np.polyfit(np.array(arrival), depth, 1)[0]
err_c = abs(speed / c - 1)
err_v = max(abs(p / v_ref - 1) for p in plateau)
print("%s wave: speed %.1f m/s (reference %.1f, error %.2f%%); particle velocity %s m/s "
      "(reference %.4f, worst error %.2f%%)" % (kind.upper(), speed, c, 100 * err_c,
      ", ".join("%.4f" % p for p in plateau), v_ref, 100 * err_v))
ok = err_c < 0.02 and err_v < 0.03
sys.exit(0 if ok else 1)
