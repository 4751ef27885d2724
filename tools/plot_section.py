#!/usr/bin/python3
"""Vertical section through the charge of a DEM run (paper figs. 10-13): left, the blocks
cut by the plane y = y_charge at the last snapshot, coloured by |displacement|, with
displacement vectors; right, the uplift u_z of the free surface along that line at every
snapshot. usage: tools/plot_section.py OUTPUT_DIR [PNG]"""
import json, os, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import PolyCollection
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from snapshots import read_snapshot, snapshot_list

out = sys.argv[1]
png = sys.argv[2] if len(sys.argv) > 2 else os.path.join(out, "section.png")
summary = json.load(open(os.path.join(out, "summary.json")))
charge = summary["charges"][0]["position_m"] if summary.get("charges") else None
steps = snapshot_list(out)


def read(pvtu):
    corners, f = read_snapshot(out, pvtu)
    return corners, f["displacement"]


def select(pts, disp, y0, z_top):
    """Blocks the plane y = y0 cuts, and those on the free top, by their reference position
    (blocks may have split between snapshots, so each snapshot selects its own)."""
    ref = pts - disp[:, None, :]
    lo, hi = ref[:, :, 1].min(axis=1), ref[:, :, 1].max(axis=1)
    cut = (lo <= y0 + 1e-9) & (hi >= y0 - 1e-9)
    surface = cut & (ref[:, :, 2].max(axis=1) >= z_top - 1e-9)
    return cut, surface


pts0, disp0 = read(steps[0][1])
y0 = charge[1] if charge else 0.5 * (pts0[:, :, 1].min() + pts0[:, :, 1].max())
# A charge sits on block faces: cut a quarter of the finest block beside it, through one row of
# blocks, not along the faces (where round-off decides which side is drawn).
y0 += 0.25 * summary.get("finest_block_m", 0.0)
z_top = pts0[:, :, 2].max()
fig, ax = plt.subplots(1, 2, figsize=(13, 4.8))
pts, disp = read(steps[-1][1])
cut, _ = select(pts, disp, y0, z_top)
faces = [p[[0, 1, 5, 4]][:, [0, 2]] for p in pts[cut]]   # the block's y-min face, in x-z
mag = np.linalg.norm(disp[cut], axis=1)
pc = PolyCollection(faces, array=np.log10(np.maximum(mag, 1e-6)), cmap="viridis",
                    edgecolors="k", linewidths=0.2)
ax[0].add_collection(pc)
c = pts[cut].mean(axis=1)
ax[0].quiver(c[:, 0], c[:, 2], disp[cut, 0], disp[cut, 2], color="w", width=0.002)
ax[0].autoscale(); ax[0].set_aspect("equal")
ax[0].set_title("t = %.4g s: blocks at y = %.3g m, colour log10 |u| (m)" % (steps[-1][0], y0), fontsize=9)
fig.colorbar(pc, ax=ax[0], shrink=0.8)
for t, f in steps[1:]:
    p, d = read(f)
    _, surface = select(p, d, y0, z_top)
    x = p[surface, :, 0].mean(axis=1)
    order = np.argsort(x)
    ax[1].plot(x[order], d[surface, 2][order] * 1e3, label="t = %.4g s" % t)
if charge:
    ax[1].axvline(charge[0], color="k", lw=0.5)
ax[1].set_xlabel("x (m)"); ax[1].set_ylabel("surface uplift u_z (mm)")
ax[1].set_title("%s: free-surface uplift along y = %.3g m" % (summary["scene"], y0), fontsize=9)
ax[1].legend(fontsize=7)
fig.tight_layout(); fig.savefig(png, dpi=90); print(png)
