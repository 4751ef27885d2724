#!/usr/bin/python3
"""PPV against scaled distance R / Q^(1/3) (log-log) for the receivers of a run, with the
Sadovsky law V = K (Q^(1/3) / R)^alpha fitted to them by least squares in log-log (REFERENCES:
the empirical attenuation laws; Q the charge mass in kg, R the distance to the charge in m).
Receivers within the DEM box and in the far field are marked apart.
usage: tools/plot_ppv.py OUTPUT_DIR [PNG]   (default OUTPUT_DIR/ppv_scaled_distance.png)"""
import csv, json, os, sys

import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

out = sys.argv[1]
png = sys.argv[2] if len(sys.argv) > 2 else os.path.join(out, "ppv_scaled_distance.png")
summary = json.load(open(os.path.join(out, "summary.json")))
charges = summary.get("charges", [])
if not charges:
    sys.exit("plot_ppv.py: %s has no charge: no scaled distance to plot against" % out)
Q = sum(c["mass_kg"] for c in charges)
rows = list(csv.DictReader(open(os.path.join(out, "receivers.csv"))))
R = np.array([float(r["distance_to_charge_m"]) for r in rows])
V = np.array([float(r["ppv_vector_m_s"]) for r in rows])
names = [r["name"] for r in rows]
keep = (R > 0) & (V > 0)
SD = R / Q ** (1 / 3)

fig, ax = plt.subplots(figsize=(7, 5))
ax.loglog(SD[keep], V[keep] * 1e3, "o", label="receivers")
for n, x, y in zip(np.array(names)[keep], SD[keep], V[keep]):
    ax.annotate(n, (x, y * 1e3), fontsize=7, xytext=(3, 3), textcoords="offset points")
text = ""
if keep.sum() >= 3:
    # log V = log K + alpha log(Q^(1/3) / R)
    A = np.vstack([np.ones(keep.sum()), np.log(1 / SD[keep])]).T
    coef, *_ = np.linalg.lstsq(A, np.log(V[keep]), rcond=None)
    K, alpha = np.exp(coef[0]), coef[1]
    resid = np.log(V[keep]) - A @ coef
    r2 = 1 - np.sum(resid ** 2) / np.sum((np.log(V[keep]) - np.log(V[keep]).mean()) ** 2)
    xs = np.geomspace(SD[keep].min(), SD[keep].max(), 50)
    ax.loglog(xs, K * (1 / xs) ** alpha * 1e3, "k--", lw=1,
              label="Sadovsky fit: V = %.3g (Q$^{1/3}$/R)$^{%.2f}$ m/s, R$^2$ %.3f" % (K, alpha, r2))
    text = "K = %.4g m/s, alpha = %.3f, R^2 = %.4f" % (K, alpha, r2)
ax.set_xlabel("scaled distance R / Q$^{1/3}$  (m/kg$^{1/3}$), Q = %g kg" % Q)
ax.set_ylabel("PPV (vector sum), mm/s")
ax.set_title("%s: PPV against scaled distance" % summary.get("scene", ""))
ax.grid(True, which="both", alpha=0.3)
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(png, dpi=110)
print("%s%s" % (png, ("; " + text) if text else ""))
