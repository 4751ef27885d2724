#!/usr/bin/python3
"""Where blocks split, for one or more self-splitting runs side by side: the section y =
y_charge of the last snapshot, each block coloured by its refinement level, and how far the
blocks finer than the coarse lattice reach from the charge along x (in the band of the charge's
horizontal joint plane), downwards and upwards (in the band of its vertical plane).
usage: tools/plot_split_zone.py PNG OUTPUT_DIR [OUTPUT_DIR...]"""
import json, os, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import PolyCollection
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from snapshots import read_snapshot, reference_corners, snapshot_list


def last_snapshot(out):
    t, pvtu = snapshot_list(out)[-1]
    corners, f = read_snapshot(out, pvtu, ("displacement", "level"))
    return t, reference_corners(corners, f["displacement"]), f["level"]


png, outs = sys.argv[1], sys.argv[2:]
cols = min(2, len(outs)); rows = (len(outs) + cols - 1) // cols
fig, axs = plt.subplots(rows, cols, figsize=(6.5 * cols, 3.2 * rows), squeeze=False)
for ax in axs.flat[len(outs):]:
    ax.set_visible(False)
runs = [last_snapshot(out) for out in outs]
top = max(1, max(level.max() for _, _, level in runs))   # one colour scale for all panels
for ax, out, (t, ref, level) in zip(axs.flat, outs, runs):
    s = json.load(open(os.path.join(out, "summary.json")))
    charge = np.array(s["charges"][0]["position_m"])
    centre = ref.mean(axis=1) - charge
    coarse = (ref[:, :, 0].max(axis=1) - ref[:, :, 0].min(axis=1)).max()
    fine = level > 0
    band_x = fine & (np.abs(centre[:, 1]) < 0.5 * coarse) & (np.abs(centre[:, 2]) < coarse)
    band_z = fine & (np.abs(centre[:, 1]) < 0.5 * coarse) & (np.abs(centre[:, 0]) < coarse)
    reach = (np.abs(centre[band_x, 0]).max(), -centre[band_z, 2].min(), centre[band_z, 2].max())
    print("%s: t %.3g ms, %d blocks, %d rounds, finest %.4g m; split zone reaches %.2f m along x, "
          "%.2f m down, %.2f m up; breakage %.4g J; balance %.2e"
          % (os.path.basename(os.path.normpath(out)), t * 1e3, s["n_blocks"], s["n_block_splits"],
             s["finest_block_m"], *reach, s["energy"]["breakage_J"], s["energy_balance_error"]))
    y0 = charge[1] + 0.25 * s["finest_block_m"]   # beside the charge's faces, not along them
    cut = (ref[:, :, 1].min(axis=1) <= y0) & (ref[:, :, 1].max(axis=1) >= y0)
    pc = PolyCollection([p[[0, 1, 5, 4]][:, [0, 2]] for p in ref[cut]], array=level[cut],
                        cmap="viridis", edgecolors="k", linewidths=0.05)
    pc.set_clim(0, top)
    ax.add_collection(pc); ax.autoscale(); ax.set_aspect("equal")
    ax.set_title("%s, t = %.3g ms\n%d blocks, finest %.4g m, reach %.2f m along x"
                 % (os.path.basename(os.path.normpath(out)), t * 1e3, s["n_blocks"],
                    s["finest_block_m"], reach[0]), fontsize=8)
    fig.colorbar(pc, ax=ax, shrink=0.7, label="level")
fig.tight_layout(); fig.savefig(png, dpi=100); print(png)
