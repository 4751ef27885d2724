#!/usr/bin/python3
"""Rock pressure around a charge (the paper's fig. 7): the horizontal section z = z_charge of
a DEM run's snapshots, each block coloured by its `pressure` (-trace(sigma)/3 of its mean
stress, compression positive) less its value in the first snapshot (the geostatic state; not
when blocks have split since), on a log scale, with contours through the block centres. One panel per chosen
snapshot time (the nearest snapshot to each).
usage: tools/plot_pressure.py OUTPUT_DIR PNG [TIME_S ...]   (default: 1 ms and 2 ms)"""
import json, os, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.collections import PolyCollection
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from snapshots import read_snapshot, reference_corners, snapshot_list


def snapshot(out, pvtu):
    corners, f = read_snapshot(out, pvtu, ("displacement", "pressure"))
    return reference_corners(corners, f["displacement"]), f["pressure"]


out, png = sys.argv[1], sys.argv[2]
times = [float(t) for t in sys.argv[3:]] or [1e-3, 2e-3]
s = json.load(open(os.path.join(out, "summary.json")))
charge = np.array(s["charges"][0]["position_m"])
z0 = charge[2] + 0.25 * s["finest_block_m"]   # beside the charge's faces, not along them
steps = snapshot_list(out)
# The change from the first snapshot (the geostatic state), while the blocks are the same ones.
_, p_initial = snapshot(out, steps[0][1])
fig, axs = plt.subplots(1, len(times), figsize=(6.2 * len(times), 5.2), squeeze=False)
for ax, want in zip(axs[0], times):
    t, pvtu = min(steps, key=lambda st: abs(st[0] - want))
    ref, p = snapshot(out, pvtu)
    change = len(p) == len(p_initial)
    if change:
        p = p - p_initial
    cut = (ref[:, :, 2].min(axis=1) <= z0) & (ref[:, :, 2].max(axis=1) >= z0)
    p_mpa = p[cut] / 1e6
    # The pressure falls by orders of magnitude from the cavity: colour by log10 |p|.
    logp = np.log10(np.maximum(np.abs(p_mpa), 1e-3))
    pc = PolyCollection([q[[0, 1, 2, 3]][:, [0, 1]] for q in ref[cut]], array=logp, cmap="viridis",
                        edgecolors="k", linewidths=0.05)
    pc.set_clim(-2, max(0, logp.max()))
    ax.add_collection(pc)
    c = ref[cut].mean(axis=1)
    ax.tricontour(c[:, 0], c[:, 1], logp, levels=[-1.5, -1, -0.5, 0, 0.5, 1], colors="w", linewidths=0.7)
    ax.autoscale(); ax.set_aspect("equal")
    ax.set_title("%s, t = %.3g ms: log10 |rock pressure%s| (MPa) at z = %.3g m;\ncontours at "
                 "0.03, 0.1, 0.3, 1, 3, 10 MPa" % (s["scene"], t * 1e3, " change" if change else "", z0),
                 fontsize=8)
    fig.colorbar(pc, ax=ax, shrink=0.8)
fig.tight_layout(); fig.savefig(png, dpi=100); print(png)
