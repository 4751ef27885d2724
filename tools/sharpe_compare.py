#!/usr/bin/python3
"""Receivers of a run with a Hann pressure on a charge cavity (Charge/Pressure model = history,
History = hann) against Sharpe's closed form (REFERENCES 1.1) for the sphere of the cavity's
volume: per receiver the distance in cavity radii, the peak radial velocity against Sharpe's
and the correlation of the two waveforms. Grouped by the receiver's name prefix (ax, dg, dd:
axis, face and body diagonal in the shipped stations files).

--low-pass HZ filters both waveforms alike (zero-phase Butterworth of order 4) before comparing
them: the model is compared in the band its blocks and cells resolve. The Hann pressure's second
derivative jumps at 0 and at its duration, so Sharpe's velocity has kinks whose content lies above
what 1 m blocks carry (their P-wave speed is 5% low at 5.5 blocks per wavelength); that part rings
in any discretisation of this size and is no test of it.

The cavity of blocks is not a sphere: its far field is stronger than Sharpe's by about h / (2 a)
(h the blocks on the cavity's wall, a the radius of the sphere of its volume), measured at four
resolutions in docs/verification.md. This tool prints the run's estimate beside the errors.

usage: tools/sharpe_compare.py [--low-pass HZ] [--plot PNG] OUTPUT_DIR [OUTPUT_DIR...]
       (writes sharpe_compare.json into each OUTPUT_DIR; --plot draws the first one's receivers:
       the model's radial velocity unfiltered and low-passed against Sharpe's, low-passed alike)"""
import json, math, os, sys

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fem", "tools"))
from fem_verify import Sharpe, pressure  # noqa: E402


def value(p, path):
    node = p
    for key in path.split("/"):
        node = node[key]
    return node["value"]


def low_pass(signal, dt, hz):
    from scipy.signal import butter, sosfiltfilt
    return sosfiltfilt(butter(4, hz, fs=1.0 / dt, output="sos"), signal)


def compare(out, low_pass_hz=None):
    s = json.load(open(os.path.join(out, "summary.json")))
    p = json.load(open(os.path.join(out, "parameters.json")))
    if value(p, "Charge/Pressure model") != "history" or value(p, "Charge/History") != "hann":
        raise SystemExit("%s: needs Charge/Pressure model = history, History = hann" % out)
    T, P0 = float(value(p, "Charge/Duration")), float(value(p, "Charge/Amplitude"))
    rho, E, nu = (float(value(p, "Rock/" + k)) for k in ("Density", "Young's modulus", "Poisson's ratio"))
    cp = math.sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu) * rho))
    charge = s["charges"][0]
    a = (3 * charge["cavity_volume_m3"] / (4 * math.pi)) ** (1 / 3)
    h = charge.get("cavity_wall_block_m")
    est = charge.get("cavity_source_error_estimate")  # h / (2a), from the run
    c0 = np.array(charge["position_m"])
    with h5py.File(os.path.join(out, "receivers.h5")) as f:
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["names"][:]]
        t, v, pos = f["time"][:], f["velocity"][:], f["positions"][:]
    if low_pass_hz and not np.allclose(np.diff(t), t[1] - t[0], rtol=1e-6):
        raise SystemExit("%s: --low-pass needs evenly sampled receivers" % out)
    filt = (lambda x: low_pass(x, t[1] - t[0], low_pass_hz)) if low_pass_hz else (lambda x: x)
    ref = Sharpe(a, rho, cp, nu, lambda x: pressure("hann", x, P0, T=T), t[-1] + 1e-9, breaks=[T])
    rows, curves = [], []
    for k, name in enumerate(names):
        d = pos[k] - c0
        r = float(np.linalg.norm(d))
        raw = v[k] @ (d / r)
        vr, vref = filt(raw), filt(ref.velocity(r, t))
        curves.append((name, r / a, raw, vr, vref))
        rows.append({"name": name, "r_over_a": r / a, "peak_m_s": float(np.max(np.abs(vr))),
                     "peak_sharpe_m_s": float(np.max(np.abs(vref))),
                     "peak_error": float(np.max(np.abs(vr)) / np.max(np.abs(vref)) - 1),
                     "correlation": float(np.corrcoef(vr, vref)[0, 1])})
    return {"cavity_radius_m": a, "cavity_wall_block_m": h,
            "source_error_estimate": est, "c_p_m_s": cp,
            "low_pass_hz": low_pass_hz, "receivers": rows, "_curves": (t, curves)}


def plot(res, png, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t, curves = res["_curves"]
    n = len(curves)
    cols = 3 if n >= 3 else n
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.6 * rows), squeeze=False)
    band = "low-passed at %g Hz" % res["low_pass_hz"] if res["low_pass_hz"] else "unfiltered"
    for ax, (name, ra, raw, vr, vref), row in zip(axes.flat, curves, res["receivers"]):
        if res["low_pass_hz"]:
            ax.plot(1e3 * t, 1e3 * raw, color="0.75", lw=0.8, label="model, unfiltered")
        ax.plot(1e3 * t, 1e3 * vr, "C0", lw=1.4, label="model, " + band)
        ax.plot(1e3 * t, 1e3 * vref, "k--", lw=1.2, label="Sharpe, " + band)
        ax.set_title("%s, %.0f a: peak %+.1f%%, correlation %.4f"
                     % (name, ra, 100 * row["peak_error"], row["correlation"]), fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes.flat[n:]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("time (ms)", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("radial velocity (mm/s)", fontsize=8)
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


if __name__ == "__main__":
    args, hz, png = sys.argv[1:], None, None
    while args[:1] in (["--low-pass"], ["--plot"]) and len(args) > 1:
        if args[0] == "--low-pass":
            hz = float(args[1])
        else:
            png = args[1]
        args = args[2:]
    if not args:
        raise SystemExit(__doc__)
    for i, out in enumerate(args):
        res = compare(out, hz)
        if png and i == 0:
            plot(res, png, "%s: a = %.4f m, wall blocks %g m" % (os.path.basename(os.path.abspath(out)),
                                                                  res["cavity_radius_m"],
                                                                  res["cavity_wall_block_m"] or 0))
        json.dump({k: x for k, x in res.items() if not k.startswith("_")},
                  open(os.path.join(out, "sharpe_compare.json"), "w"), indent=1)
        est = res["source_error_estimate"]
        print("%s (sphere of the cavity's volume, a = %.4f m%s%s):" % (
            out, res["cavity_radius_m"],
            ", both low-passed at %g Hz" % hz if hz else "",
            ", wall blocks %g m: expect about %+.1f%% from the cavity's blocks"
            % (res["cavity_wall_block_m"], 100 * est) if est else ""))
        for r in res["receivers"]:
            print("  %-6s %5.1f a: peak %.4g m/s, Sharpe %.4g, error %+6.1f%%, correlation %.4f"
                  % (r["name"], r["r_over_a"], r["peak_m_s"], r["peak_sharpe_m_s"], 100 * r["peak_error"],
                     r["correlation"]))
