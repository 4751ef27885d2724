#!/usr/bin/python3
"""The split zone of self-splitting runs in plan and in section, for box or Voronoi blocks: the
blocks finer than the coarse lattice in the last snapshot, at their t = 0 centres, in the
horizontal slab through the charge (plan) and in the vertical slab y = y_charge (section), each
dot coloured by its level. A round zone is what an isotropic rock gives; the boxes' cross is
their joint planes (docs/paper_reproduction.md). One row per run.
usage: tools/plot_split_plan.py PNG OUTPUT_DIR [OUTPUT_DIR...]"""
import json, os, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from snapshots import read_cell_centres, snapshot_list

png, outs = sys.argv[1], sys.argv[2:]
fig, axs = plt.subplots(len(outs), 2, figsize=(11, 4.6 * len(outs)), squeeze=False)
for row, out in zip(axs, outs):
    t, pvtu = snapshot_list(out)[-1]
    centres, f = read_cell_centres(out, pvtu, ("displacement", "level"))
    s = json.load(open(os.path.join(out, "summary.json")))
    charge = np.array(s["charges"][0]["position_m"])
    ref = centres - f["displacement"] - charge
    fine = f["level"] > 0
    slab = 0.3   # m either side of the charge's planes
    top = max(1, f["level"].max())
    reach = ""
    rj = os.path.join(out, "split_reach.json")
    r = json.load(open(rj)) if os.path.exists(rj) else None
    if r and abs(r["time_s"] - t) <= 1e-9 * max(t, 1e-300):  # tools/split_reach.py of this snapshot
        reach = "\nreach, mean over cones (farthest): axes %.2f (%.2f), face %.2f (%.2f), " \
                "body %.2f (%.2f) m" % tuple(r[c][k] for c in ("axis", "face diagonal", "body diagonal")
                                                   for k in ("mean_m", "max_m"))
    name = os.path.basename(os.path.normpath(out))
    for ax, (i, j, k, label) in zip(row, ((0, 1, 2, "plan through the charge"),
                                          (0, 2, 1, "section y = y_charge"))):
        sel = fine & (np.abs(ref[:, k]) < slab)
        sc = ax.scatter(ref[sel, i], ref[sel, j], c=f["level"][sel], s=2, cmap="viridis",
                        vmin=0, vmax=top)
        ax.set_aspect("equal")
        ax.set_xlabel("xyz"[i] + " from the charge (m)")
        ax.set_ylabel("xyz"[j] + " from the charge (m)")
        ax.set_title("%s, %s, t = %.3g ms\n%d blocks%s" % (name, label, t * 1e3, s["n_blocks"], reach),
                     fontsize=8)
        fig.colorbar(sc, ax=ax, shrink=0.7, label="level")
fig.tight_layout(); fig.savefig(png, dpi=90); print(png)
