#!/usr/bin/python3
"""Cavity pressure histories (cavity.csv) of one or more runs, with the Duvall fit
p = p0 (e^(-a t) - e^(-b t)) (paper eq. 23) of each, and the energy that went into breaking
joints. A dotted line per run marks the pressure at which the gas would hold an elastic
cavity still (tools/cavity_static.py: the adiabat against the Lame expansion); a run whose
joints cannot break settles on it, breaking rock gives way below it.
usage: tools/plot_cavity.py PNG OUTPUT_DIR [OUTPUT_DIR...]"""
import json, os, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from scipy.optimize import curve_fit
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cavity_static import static_pressure



def table(path):
    """Columns of a blastfield CSV by name (its '#' lines are comments)."""
    rows = [l for l in open(path) if not l.startswith("#")]
    names = rows[0].strip().split(",")
    data = np.array([[float(x) for x in r.split(",")] for r in rows[1:]])
    return {n: data[:, k] for k, n in enumerate(names)}


png, dirs = sys.argv[1], sys.argv[2:]
fig, ax = plt.subplots(1, 2, figsize=(11, 4))
for d in dirs:
    c = table(os.path.join(d, "cavity.csv"))
    s = json.load(open(os.path.join(d, "summary.json")))
    e = table(os.path.join(d, "energy.csv"))
    t, p = c["time_s"], c["pressure_Pa"]
    label = os.path.basename(os.path.normpath(d))
    line, = ax[0].semilogy(t * 1e3, np.maximum(p, 1) / 1e6, label=label)
    p_static = static_pressure(d)
    ax[0].axhline(p_static / 1e6, ls=":", color=line.get_color(), lw=1)
    print("%s: elastic static pressure %.4g Pa; mean over the last third %.4g Pa"
          % (label, p_static, p[t >= 2 * t[-1] / 3].mean()))
    try:
        duvall = lambda t, p0, a, r: p0 * (np.exp(-a * t) - np.exp(-a * r * t))
        k = p > 0
        (p0, a, r), _ = curve_fit(duvall, t[k], p[k], p0=(p.max() * 2, 1e3, 10), maxfev=20000)
        print("%s: peak %.4g Pa; Duvall fit p0 %.4g Pa, alpha %.4g 1/s, beta %.4g 1/s"
              % (label, p.max(), p0, a, a * r))
    except Exception as ex:
        print("%s: peak %.4g Pa; no Duvall fit (%s)" % (label, p.max(), ex))
    col = line.get_color()
    ax[1].semilogy(e["time_s"] * 1e3, np.maximum(e["breakage_J"] + e["friction_J"], 1e-3), color=col,
                   label=label + " breakage+friction")
    ax[1].semilogy(e["time_s"] * 1e3, np.maximum(e["external_J"], 1e-3), "--", color=col,
                   label=label + " gas work")
ax[0].set_xlabel("time (ms)"); ax[0].set_ylabel("cavity pressure (MPa)"); ax[0].legend(fontsize=8)
ax[1].set_xlabel("time (ms)"); ax[1].set_ylabel("energy (J)"); ax[1].legend(fontsize=7)
fig.tight_layout(); fig.savefig(png, dpi=90); print(png)
