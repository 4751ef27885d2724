#!/usr/bin/python3
"""Plot the receiver waveforms of a run: velocity components and |v| against time, one panel
per receiver, PPV marked. usage: tools/plot_receivers.py OUTPUT_DIR [PNG]"""
import sys, os
import h5py
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

out = sys.argv[1]
png = sys.argv[2] if len(sys.argv) > 2 else os.path.join(out, "receivers.png")
with h5py.File(os.path.join(out, "receivers.h5")) as f:
    t, v = f["/time"][:], f["/velocity"][:]
    names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["/names"][:]]
    scene = f.attrs.get("scene", "")
    scene = scene.decode() if isinstance(scene, bytes) else scene
n = len(names)
fig, axes = plt.subplots(n, 1, figsize=(8, 1.8 * n + 0.6), sharex=True, squeeze=False)
for r, ax in enumerate(axes[:, 0]):
    for c, lab in enumerate("xyz"):
        ax.plot(t * 1e3, v[r, :, c] * 1e3, lw=0.8, label="v" + lab)
    speed = np.linalg.norm(v[r], axis=1)
    k = int(np.argmax(speed))
    ax.plot(t * 1e3, speed * 1e3, "k", lw=0.6, alpha=0.5, label="|v|")
    ax.plot(t[k] * 1e3, speed[k] * 1e3, "ro", ms=3)
    ax.set_ylabel("%s\nmm/s" % names[r])
    ax.text(0.99, 0.85, "PPV %.3g mm/s" % (speed[k] * 1e3), transform=ax.transAxes, ha="right",
            fontsize=8)
axes[0, 0].legend(ncol=4, fontsize=7, loc="lower right")
axes[-1, 0].set_xlabel("time (ms)")
fig.suptitle("receivers: %s" % scene)
fig.tight_layout()
fig.savefig(png, dpi=90)
print(png)
