#!/usr/bin/python3
"""Standard crater, Table 1 of the paper: crater radius against charge mass for the seven rows
(log-log, with the paper's radii and both fitted exponents), and the scaled surface uplift
u_z / w against r / w of every row at its end time. Prints the table as markdown.
usage: tools/plot_crater.py PNG DIR_0.512 DIR_1 ... DIR_64
(one output folder per row, in the order of Table 1: the runs of inputs/paper/crater_<mass>kg.prm)"""
import json, os, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

PAPER = [(0.512, 0.8, 0.75), (1.0, 1.0, 1.00), (1.728, 1.2, 1.10), (3.375, 1.5, 1.40),
         (8.0, 2.0, 2.10), (27.0, 3.0, 2.90), (64.0, 4.0, 3.90)]
png, args = sys.argv[1], sys.argv[2:]
dirs = args
rows = []
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8))
for (q, w, r_paper), d in zip(PAPER, dirs):
    s = json.load(open(os.path.join(d, "summary.json")))
    a = np.genfromtxt(os.path.join(d, "surface.csv"), delimiter=",", names=True, skip_header=1)
    coarse = s.get("coarse_block_m")
    rows.append((q, w, r_paper, s["crater_radius_m"], s["wall_seconds"], s["n_blocks"],
                 s["energy_balance_error"], s["status"]))
    edges = np.arange(0, 2.5, 0.125)
    rr = a["r_m"] / w
    prof = [a["uz_m"][(rr >= lo) & (rr < lo + 0.125)].mean() / w if ((rr >= lo) & (rr < lo + 0.125)).any()
            else np.nan for lo in edges]
    ax2.semilogy(edges + 0.0625, prof, "o-", ms=3, label="%g kg" % q)
q = np.array([r[0] for r in rows]); r = np.array([r[3] for r in rows])
rp = np.array([r[2] for r in rows])
k, c = np.polyfit(np.log(q), np.log(r), 1)
kp, cp = np.polyfit(np.log(q), np.log(rp), 1)
qq = np.geomspace(0.4, 80, 50)
ax1.loglog(q, rp, "ks", label="paper, Table 1 (exponent %.3f)" % kp)
ax1.loglog(q, r, "ro", label="blastfield, the paper's blocks (exponent %.3f)" % k)
ax1.loglog(qq, np.exp(c) * qq ** k, "r--", lw=0.8)
ax1.loglog(qq, np.exp(cp) * qq ** kp, "k:", lw=0.8)
ax1.set_xlabel("charge mass Q (kg)"); ax1.set_ylabel("crater radius (m)")
ax1.set_title("standard crater: radius against charge"); ax1.legend(fontsize=8)
thr = json.load(open(os.path.join(dirs[0], "summary.json")))["crater_uplift_threshold_m"] / PAPER[0][1]
ax2.axhline(thr, color="k", lw=0.8, ls="--", label="criterion u_z = %g w" % thr)
ax2.set_xlabel("r / w"); ax2.set_ylabel("surface uplift u_z / w at t = 10 ms per m of w")
ax2.set_ylim(1e-3, 1); ax2.legend(fontsize=7, ncol=2); ax2.set_title("scaled surface uplift")
fig.tight_layout(); fig.savefig(png, dpi=110)
print("| Q (kg) | w (m) | paper r (m) | ours r (m) | difference | blocks | wall (s) | energy balance |")
print("|---|---|---|---|---|---|---|---|")
for q_, w_, rp_, r_, wall, nb, eb, st in rows:
    print("| %g | %g | %.2f | %.2f | %+.0f%% | %d | %.0f | %.1e%s |"
          % (q_, w_, rp_, r_, 100 * (r_ / rp_ - 1), nb, wall, eb, "" if st == "completed" else " " + st))
print("fitted exponent: ours %.3f, paper's table %.3f" % (k, kp))
