#!/usr/bin/python3
"""Cavity pressure histories (cavity.csv) of one or more runs, with the Duvall fit
p = p0 (e^(-a t) - e^(-b t)) (paper eq. 23) of each, and the energy that went into breaking
joints. usage: tools/plot_cavity.py PNG OUTPUT_DIR [OUTPUT_DIR...]"""
import json, os, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from scipy.optimize import curve_fit

png, dirs = sys.argv[1], sys.argv[2:]
fig, ax = plt.subplots(1, 2, figsize=(11, 4))
for d in dirs:
    c = np.genfromtxt(os.path.join(d, "cavity.csv"), delimiter=",", names=True, skip_header=1)
    s = json.load(open(os.path.join(d, "summary.json")))
    e = np.genfromtxt(os.path.join(d, "energy.csv"), delimiter=",", names=True, skip_header=3)
    t, p = c["time_s"], c["pressure_Pa"]
    label = s["scene"]
    ax[0].semilogy(t * 1e3, np.maximum(p, 1) / 1e6, label=label)
    try:
        duvall = lambda t, p0, a, r: p0 * (np.exp(-a * t) - np.exp(-a * r * t))
        k = p > 0
        (p0, a, r), _ = curve_fit(duvall, t[k], p[k], p0=(p.max() * 2, 1e3, 10), maxfev=20000)
        print("%s: peak %.4g Pa; Duvall fit p0 %.4g Pa, alpha %.4g 1/s, beta %.4g 1/s"
              % (label, p.max(), p0, a, a * r))
    except Exception as ex:
        print("%s: peak %.4g Pa; no Duvall fit (%s)" % (label, p.max(), ex))
    ax[1].plot(e["time_s"] * 1e3, e["breakage_J"] + e["friction_J"], label=label + " breakage+friction")
    ax[1].plot(e["time_s"] * 1e3, e["external_J"], "--", label=label + " gas work")
ax[0].set_xlabel("time (ms)"); ax[0].set_ylabel("cavity pressure (MPa)"); ax[0].legend(fontsize=8)
ax[1].set_xlabel("time (ms)"); ax[1].set_ylabel("energy (J)"); ax[1].legend(fontsize=7)
fig.tight_layout(); fig.savefig(png, dpi=90); print(png)
