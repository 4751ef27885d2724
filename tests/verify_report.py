#!/usr/bin/python3
"""Tests of ./blastfield report (tools/report/, docs/report.md). usage:
  verify_report.py MODE SRC WORK [BIN]
MODE: analysis | fit | verdicts | numbers | render | sac | bad_input | end_to_end.
Each mode states its reference and tolerance where it checks; synthetic run folders (receivers.h5,
summary.json, energy.csv written here) give exact references, end_to_end runs a short real scene."""
import html
import html.parser
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import time

import numpy as np

MODE, SRC, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
BIN = sys.argv[4] if len(sys.argv) > 4 else None
sys.path.insert(0, os.path.join(SRC, "tools"))
REPORT = os.path.join(SRC, "tools", "report.py")
PY = "/usr/bin/python3"
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


def fresh(name):
    d = os.path.join(WORK, "report_" + name)
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    return d


# ------------------------------------------------------------------------------------------------
# A synthetic run folder: receivers.h5, summary.json, energy.csv as the run writes them
# (docs/user_guide.md section 4).

def windowed_cosine(t, A, f, T):
    """A cos(2 pi f (t - T/2)) sin^2(pi t / T): its peak |v| = A exactly at t = T/2."""
    return A * np.cos(2 * np.pi * f * (t - T / 2)) * np.sin(np.pi * t / T) ** 2


def synthetic_run(folder, structures=("", "industrial", "historic", ""), with_structures=True,
                  charges=((0.0, 0.0, -2.0, 20.0),), n_t=2001, dt=1e-4, warnings=None):
    import h5py
    t = np.arange(n_t) * dt + dt / 2
    T = t[-1] + dt / 2
    n = len(structures)
    names = ["s%d" % (10 * (k + 1)) for k in range(n)]
    pos = np.array([[10.0 * (k + 1) + 0.3, 2.0 * k, 0.0] for k in range(n)])
    rng = np.random.default_rng(7)
    vel = np.zeros((n, n_t, 3))
    for r in range(n):
        R = np.linalg.norm(pos[r] - np.array(charges[0][:3])) if charges else 10.0
        amp = 1.5 * (R / 20.0 ** (1 / 3)) ** -1.6 * math.exp(rng.normal(0, 0.1))
        vel[r, :, 0] = windowed_cosine(t, amp, 40.0 + 7 * r, T)
        vel[r, :, 1] = windowed_cosine(t, 0.4 * amp, 95.0, T)
        vel[r, :, 2] = windowed_cosine(t, 0.7 * amp, 23.0 + 3 * r, T)
    with h5py.File(os.path.join(folder, "receivers.h5"), "w") as f:
        f["time"] = t
        f.create_dataset("names", data=names, dtype=h5py.string_dtype())
        if with_structures:
            f.create_dataset("structures", data=list(structures), dtype=h5py.string_dtype())
        f["positions"] = pos
        f["velocity"] = vel
        f["ppv"] = np.linalg.norm(vel, axis=2).max(axis=1)
        params = {"Model": {"value": "dem"}, "Charge": {"Shape": {"value": "point"}},
                  "Rock": {"Density": {"value": "2400"}},
                  "Blocks": {"Domain min": {"value": "-10, -10, -10"},
                             "Domain max": {"value": "60, 20, 0"},
                             "Subdivisions": {"value": "70, 30, 10"}}}
        f.attrs["parameters"] = json.dumps(params)
        f.attrs["scene"] = "synthetic"
        f.attrs["units"] = "time s, positions m, velocity m/s, ppv m/s"
    summary = {"scene": "synthetic", "status": "completed", "model": "dem", "n_ranks": 1,
               "charges": [{"position_m": list(c[:3]), "mass_kg": c[3], "gas_mass_kg": c[3],
                            "fire_time_s": 0, "cavity_volume_m3": 0.01} for c in charges],
               "steps": 4321, "dt_s": 2.345678901e-05, "n_blocks": 21000, "finest_block_m": 0.25,
               "dt_dem_s": 2.345678901e-05, "dt_dem_critical_s": 3.1e-05, "end_time_s": 0.2,
               "simulated_time_s": 0.2000123, "wall_seconds": 123.456789,
               "wall_seconds_by_part": {"dem": 100.5, "output": 3.25},
               "energy": {"time_s": 0.2, "kinetic_J": 1.5, "elastic_J": 2.5, "damping_J": 0.25,
                          "friction_J": 0, "breakage_J": 0, "splitting_J": 0, "boundary_J": 0.125,
                          "external_J": 4.375, "interface_J": 0},
               "energy_balance_error": 1.25e-12, "n_receivers": n}
    if warnings is not None:
        summary["warnings"] = list(warnings)
    with open(os.path.join(folder, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    with open(os.path.join(folder, "energy.csv"), "w") as f:
        f.write("# synthetic ledger\ntime_s,kinetic_J,elastic_J,damping_J,friction_J,breakage_J,"
                "boundary_J,external_J,splitting_J,interface_J,balance_error\n")
        for k in range(11):
            tt = 0.02 * k
            f.write("%g,%g,%g,%g,0,0,%g,%g,0,0,%g\n" % (tt, 1.5 * (1 - math.exp(-40 * tt)),
                                                        2.5 * (1 - math.exp(-40 * tt)), 0.025 * k,
                                                        0.0125 * k, 4.375, 1e-13 * k))
    return t, names, pos, vel


def report(args, timeout=600):
    t0 = time.time()
    p = subprocess.run([PY, REPORT] + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       timeout=timeout)
    return p.returncode, p.stdout.decode(), p.stderr.decode(), time.time() - t0


# ------------------------------------------------------------------------------------------------
# An HTML table reader (html.parser): cells with their data attributes, by table id.

class Tables(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.tables, self.current, self.row, self.cell = {}, None, None, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table":
            self.current = a.get("id", "")
            self.tables[self.current] = []
        elif tag == "tr" and self.current is not None:
            self.row = {"attrs": a, "cells": []}
            self.tables[self.current].append(self.row)
        elif tag in ("td", "th") and self.row is not None:
            self.cell = {"attrs": a, "text": ""}
            self.row["cells"].append(self.cell)

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self.cell = None
        elif tag == "table":
            self.current = None

    def handle_data(self, data):
        if self.cell is not None:
            self.cell["text"] += data


def read_tables(path):
    p = Tables()
    with open(path) as f:
        p.feed(f.read())
    return p.tables


def displayed_ok(text, exact, digits=4):
    """The text is exact rounded to `digits` significant digits (within half a unit of the last)."""
    shown = float(text.replace("\u2014", "nan").replace("\u2020", ""))  # dash: none; dagger: a mark
    if exact == 0:
        return shown == 0
    unit = 10 ** (math.floor(math.log10(abs(exact))) - digits + 1)
    return abs(shown - exact) <= 0.5 * unit * (1 + 1e-9)


def fft_peak(s, dt):
    """Independent of the report: Hann window (m - 1 in the denominator), zero padding to the power
    of two >= 4 m, the largest bin from 1 to n/2 - 1 (receivers.csv's rule, docs/user_guide.md)."""
    m = len(s)
    n = 2 ** int(math.ceil(math.log2(4 * m)))
    w = np.hanning(m)
    a = np.abs(np.fft.fft(w * s, n))[:n // 2]
    return float(np.argmax(a[1:]) + 1) / (n * dt)


def check_numbers(folder, digits=4):
    """Every number in the receivers table against receivers.h5 and summary.json, computed here."""
    import h5py
    with h5py.File(os.path.join(folder, "receivers.h5"), "r") as f:
        t = f["time"][:]
        names = list(f["names"].asstr()[:])
        pos = f["positions"][:]
        vel = f["velocity"][:]
        ppv = f["ppv"][:]
        params = json.loads(f.attrs["parameters"])
    summary = json.load(open(os.path.join(folder, "summary.json")))
    c = np.array(summary["charges"][0]["position_m"]) if summary["charges"] else None
    if c is not None and params.get("Charge", {}).get("Shape", {}).get("value") == "column":
        # distances to the middle of a column charge (user_guide: receivers.csv)
        c = 0.5 * (c + np.array([float(x) for x in params["Charge"]["End"]["value"].split(",")]))
    Q = sum(x["mass_kg"] for x in summary["charges"])
    tables = read_tables(os.path.join(folder, "report.html"))
    rows = {r["attrs"].get("data-receiver"): r for r in tables["receivers"] if "data-receiver" in r["attrs"]}
    check(sorted(rows) == sorted(names), "receivers table lists every receiver of receivers.h5 (%d)" % len(names))
    dt = t[1] - t[0]
    worst, worst_disp, n_cells = 0.0, True, 0
    for r, name in enumerate(names):
        exp = {"x_m": pos[r, 0], "y_m": pos[r, 1], "z_m": pos[r, 2],
               "ppv_x_m_s": np.abs(vel[r, :, 0]).max(), "ppv_y_m_s": np.abs(vel[r, :, 1]).max(),
               "ppv_z_m_s": np.abs(vel[r, :, 2]).max(), "ppv_vector_m_s": ppv[r]}
        big = int(np.argmax([exp["ppv_%s_m_s" % k] for k in "xyz"]))
        exp["dominant_frequency_hz"] = fft_peak(vel[r, :, big], dt)
        if c is not None:
            d = float(np.linalg.norm(pos[r] - c))
            exp["distance_m"] = d
            exp["scaled_distance_cube_root_m_kg13"] = d / Q ** (1 / 3)
        for cell in rows[name]["cells"]:
            key = cell["attrs"].get("data-key")
            if key in exp:
                v = float(cell["attrs"]["data-value"])
                scale = float(cell["attrs"]["data-scale"])
                worst = max(worst, rel(v, exp[key]) if exp[key] != 0 else abs(v))
                worst_disp &= displayed_ok(cell["text"], exp[key] * scale, digits)
                n_cells += 1
    check(worst <= 1e-9, "%d receiver-table values equal receivers.h5 (largest relative difference "
          "%.2e <= 1e-9)" % (n_cells, worst))
    check(worst_disp, "their displayed text is the value rounded to %d significant digits" % digits)
    stamp = {r["cells"][1]["attrs"].get("data-key"): r["cells"][1]["attrs"].get("data-value")
             for r in tables["stamp"] if len(r["cells"]) > 1}
    ok = all(float(stamp[k]) == float(summary[k]) for k in ("steps", "dt_s", "wall_seconds") if k in summary)
    check(ok, "stamp: steps, dt_s and wall_seconds equal summary.json exactly")
    return tables


# ------------------------------------------------------------------------------------------------

def mode_analysis():
    from report import analysis
    # Reference: v = A cos(w (t - T/2)) sin^2(pi t / T) with A = 12 mm/s, f = 37 Hz, T = 1 s,
    # T/2 a sample: PPV = A exactly there. Closed forms (37 cycles: cos(w (t - T/2)) = -cos(w t)):
    #   u = -(A/2) [sin(w t)/w - (sin((w+W) t)/(w+W) + sin((w-W) t)/(w-W))/2],  W = 2 pi / T
    #   a = -(A/2) [-w sin(w t) + ((w+W) sin((w+W) t) + (w-W) sin((w-W) t))/2]
    A, f, T, dt = 0.012, 37.0, 1.0, 1e-4
    t = np.arange(int(round(T / dt)) + 1) * dt
    w, W = 2 * np.pi * f, 2 * np.pi / T
    v = np.zeros((len(t), 3))
    v[:, 0] = windowed_cosine(t, A, f, T)
    v[:, 1] = windowed_cosine(t, 0.005, 80.0, T)
    out = analysis.analyse(t, v)
    check(rel(out["ppv_m_s"][0], A) <= 1e-6, "PPV x = %.9g m/s against 12 mm/s (<= 1e-6 relative)" % out["ppv_m_s"][0])
    check(out["ppv_vector_m_s"] == np.linalg.norm(v, axis=1).max(), "vector PPV %.9g m/s = max |v| "
          "over the samples" % out["ppv_vector_m_s"])
    check(out["ppv_m_s"][2] == 0 and out["frequency_fft_hz"][2] == 0 and
          math.isnan(out["frequency_zero_crossing_hz"][2]), "silent z: PPV 0, no frequency")
    n_pad = 2 ** int(math.ceil(math.log2(4 * len(t))))
    res = 1 / (n_pad * dt)
    fx = out["frequency_fft_hz"][0]
    check(abs(fx - f) <= res, "FFT dominant frequency %.4f Hz against 37 Hz (within the padded bin "
          "spacing %.4f Hz)" % (fx, res))
    check(abs(out["frequency_fft_hz"][1] - 80) <= res, "y: %.4f Hz against 80 Hz" % out["frequency_fft_hz"][1])
    fz = out["frequency_zero_crossing_hz"][0]
    check(rel(fz, f) <= 1e-4, "zero-crossing frequency %.6f Hz against 37 Hz (<= 1e-4 relative)" % fz)
    tt = np.linspace(0, T, 2000001)
    u_exact = -(A / 2) * (np.sin(w * tt) / w - (np.sin((w + W) * tt) / (w + W) + np.sin((w - W) * tt) / (w - W)) / 2)
    a_exact = -(A / 2) * (-w * np.sin(w * tt) + ((w + W) * np.sin((w + W) * tt) + (w - W) * np.sin((w - W) * tt)) / 2)
    um, am = np.abs(u_exact).max(), np.abs(a_exact).max()
    check(rel(out["peak_displacement_m"][0], um) <= 0.01, "peak displacement %.6g m against the "
          "closed form %.6g m (A/w = %.6g; <= 1%%): %.2e" % (out["peak_displacement_m"][0], um, A / w,
                                                           rel(out["peak_displacement_m"][0], um)))
    check(rel(out["peak_acceleration_m_s2"][0], am) <= 0.01, "peak acceleration %.6g m/s^2 against "
          "the closed form %.6g (A w = %.6g; <= 1%%): %.2e" % (out["peak_acceleration_m_s2"][0], am, A * w,
                                                              rel(out["peak_acceleration_m_s2"][0], am)))
    # A constant velocity offset c0 on top (a drifting record): the removed drift is c0 and the
    # peak displacement is still the oscillation's.
    c0 = 2e-4
    v2 = v.copy()
    v2[:, 0] += c0
    o2 = analysis.analyse(t, v2)
    check(rel(o2["removed_drift_velocity_m_s"][0], c0) <= 0.01, "drift of a 0.2 mm/s offset removed: "
          "%.6g m/s (<= 1%%)" % o2["removed_drift_velocity_m_s"][0])
    check(rel(o2["peak_displacement_m"][0], um) <= 0.01, "peak displacement with the offset %.6g m "
          "(<= 1%% of the closed form; without the removal %.3g m)" % (o2["peak_displacement_m"][0],
                                                                     o2["peak_displacement_raw_m"][0]))
    # The same FFT rule as the run's receivers.csv (an independent implementation here).
    check(fx == fft_peak(v[:, 0], dt), "FFT rule equals the receivers.csv rule re-implemented here")


def mode_fit():
    from report import fits
    from scipy import stats
    K, alpha, Q = 1.7, 1.62, 20.0
    R = np.geomspace(10, 150, 12)
    V = K * (Q ** (1 / 3) / R) ** alpha
    s = fits.fit_sadovsky(R, V, Q)
    check(rel(s["K_m_s"], K) <= 1e-9 and rel(s["alpha"], alpha) <= 1e-9 and abs(s["r2"] - 1) <= 1e-12,
          "noise-free Sadovsky: K %.12g (1.7), alpha %.12g (1.62), R^2 1 (<= 1e-9)" % (s["K_m_s"], s["alpha"]))
    q = fits.fit_square_root(R, V, Q)
    K2 = K * Q ** (alpha / 3 - alpha / 2)
    check(rel(q["beta"], alpha) <= 1e-9 and rel(q["K_m_s"], K2) <= 1e-9,
          "noise-free square-root law of the same data: beta = alpha, K = K Q^(alpha/3 - alpha/2) (<= 1e-9)")
    Rs = fits.safe_distance_sadovsky(K, alpha, Q, 0.025)
    check(rel(K * (Q ** (1 / 3) / Rs) ** alpha, 0.025) <= 1e-12, "Sadovsky safe distance %.6g m gives "
          "the limit back" % Rs)
    Rq = fits.safe_distance_square_root(q["K_m_s"], q["beta"], Q, 0.025)
    check(rel(Rq, Rs) <= 1e-9, "square-root safe distance equals it for one Q (%.6g m)" % Rq)
    # Seeded log-normal noise (sigma 0.25 in ln V): the true values inside the 95% intervals, the
    # standard errors equal scipy.stats.linregress's, and the intervals cover the truth 95% of the time.
    rng = np.random.default_rng(20240611)
    Vn = V * np.exp(rng.normal(0, 0.25, len(R)))
    s = fits.fit_sadovsky(R, Vn, Q)
    check(s["alpha_ci"][0] <= alpha <= s["alpha_ci"][1] and s["K_ci_m_s"][0] <= K <= s["K_ci_m_s"][1],
          "noisy: alpha %.4f in [%.4f, %.4f], K %.4f in [%.4f, %.4f]" %
          (s["alpha"], s["alpha_ci"][0], s["alpha_ci"][1], s["K_m_s"], s["K_ci_m_s"][0], s["K_ci_m_s"][1]))
    lr = stats.linregress(np.log(Q ** (1 / 3) / R), np.log(Vn))
    reg = s["regression"]
    check(rel(reg["se_slope"], lr.stderr) <= 1e-9 and rel(reg["se_intercept"], lr.intercept_stderr) <= 1e-9
          and rel(reg["r2"], lr.rvalue ** 2) <= 1e-9, "standard errors and R^2 equal scipy.stats.linregress (<= 1e-9)")
    trials, inside_a, inside_k = 2000, 0, 0
    for k in range(trials):
        Vk = V * np.exp(rng.normal(0, 0.25, len(R)))
        f = fits.fit_sadovsky(R, Vk, Q)
        inside_a += f["alpha_ci"][0] <= alpha <= f["alpha_ci"][1]
        inside_k += f["K_ci_m_s"][0] <= K <= f["K_ci_m_s"][1]
    ca, ck = inside_a / trials, inside_k / trials
    # binomial: sd sqrt(0.95 0.05 / 2000) = 0.0049; 3 sd = 0.015
    check(abs(ca - 0.95) <= 0.015 and abs(ck - 0.95) <= 0.015,
          "coverage over %d seeded trials: alpha %.3f, K %.3f (0.95 +- 0.015)" % (trials, ca, ck))


# Independent transcription of REFERENCES.md section 5.3 (not read from the report's files).
GB = {"adobe": [(0.15, 0.45), (0.45, 0.9), (0.9, 1.5)], "civil": [(1.5, 2.0), (2.0, 2.5), (2.5, 3.0)],
      "industrial": [(2.5, 3.5), (3.5, 4.5), (4.2, 5.0)], "historic": [(0.1, 0.2), (0.2, 0.3), (0.3, 0.5)],
      "control_room": [(0.5, 0.6), (0.6, 0.7), (0.7, 0.9)], "hydraulic_tunnel": [(7, 8), (8, 10), (10, 15)],
      "traffic_tunnel": [(10, 12), (12, 15), (15, 20)], "mine_roadway": [(15, 18), (18, 25), (20, 30)],
      "rock_slope": [(5, 9), (8, 12), (10, 15)], "concrete_0_3d": [(1.5, 2.0), (2.0, 2.5), (2.5, 3.0)],
      "concrete_3_7d": [(3.0, 4.0), (4.0, 5.0), (5.0, 7.0)], "concrete_7_28d": [(7.0, 8.0), (8.0, 10.0), (10.0, 12)]}
DIN = {"line1": {1: 20, 10: 20, 50: 40, 100: 50}, "line2": {1: 5, 10: 5, 50: 15, 100: 20},
       "line3": {1: 3, 10: 3, 50: 8, 100: 10}, "pipe_steel": {1: 100, 100: 100},
       "pipe_concrete": {1: 80, 100: 80}, "pipe_masonry": {1: 50, 100: 50}}
# USBM/OSM: (f Hz, in/s) on each segment of the curves, from the quoted displacements and velocities.
USBM = {"ri8507_plaster": [(1, 2 * math.pi * 0.03), (2.0, 2 * math.pi * 2 * 0.03), (5, 0.5), (9.9, 0.5),
                           (20, 2 * math.pi * 20 * 0.008), (39, 2 * math.pi * 39 * 0.008), (40, 2.0), (100, 2.0)],
        "ri8507_drywall": [(3.9, 2 * math.pi * 3.9 * 0.03), (10, 0.75), (14.9, 0.75), (20, 2 * math.pi * 20 * 0.008), (60, 2.0)],
        "osm_816_67": [(3, 2 * math.pi * 3 * 0.03), (4.1, 0.75), (11, 0.75), (20, 2 * math.pi * 20 * 0.0106), (30.1, 2.0), (200, 2.0)]}


def mode_verdicts():
    from report.standards import Standards, verdict
    S = Standards()
    n = 0

    def around(standard, cat, f, limit, what):
        nonlocal n
        lim, _ = S.limit(standard, cat, f)
        ok = rel(lim, limit) <= 1e-12
        # At the limit itself the table's own value (equal to the reference to 1e-12 above).
        for factor, expect in ((1 - 1e-9, "pass"), (1.0, "pass"), (1 + 1e-9, "exceeds")):
            kinds = [k for k, m in S.structures.items() if m[standard] == cat]
            if not kinds:
                ok = False
                continue
            v = verdict(S, standard, kinds[0], [(lim * factor, f), (0.0, f), (0.0, f)])
            ok &= v["verdict"] == expect
        n += 1
        if not ok:
            check(False, "%s %s at %g Hz: limit %.6g m/s (expected %.6g) %s" % (standard, cat, f, lim, limit, what))

    for cat, bands in GB.items():
        for f, k in ((0.5, 0), (5, 0), (10, 0), (10 + 1e-9, 1), (30, 1), (50, 1), (50 + 1e-9, 2), (200, 2)):
            around("gb6722", cat, f, bands[k][0] * 0.01, "(lower bound of band %d)" % k)
            lo, up = S.limit("gb6722", cat, f)
            if rel(up, bands[k][1] * 0.01) > 1e-12:
                check(False, "gb6722 %s upper bound at %g Hz" % (cat, f))
    for cat, pts in DIN.items():
        fs = sorted(pts)
        samples = [(0.5, pts[fs[0]]), (150, pts[fs[-1]])] + [(x, pts[x]) for x in fs]
        for a, b in zip(fs, fs[1:]):
            samples.append((0.5 * (a + b), 0.5 * (pts[a] + pts[b])))
            samples.append((a + 1e-6, pts[a] + (pts[b] - pts[a]) * 1e-6 / (b - a)))
        for f, val in samples:
            around("din4150", cat, f, val * 1e-3, "(DIN)")
    for cat, pts in USBM.items():
        for f, val in pts:
            around("usbm", cat, f, val * 0.0254, "(USBM/OSM curve)")
    check(not failures, "%d limits (just below, at and just above each; band edges 10 and 50 Hz "
          "included) equal an independent transcription of REFERENCES.md 5.3 to 1e-12" % n)
    # Continuity of the USBM curve at its corners (2 pi f d = v): no jump.
    c = S.tables["usbm"]["categories"]["ri8507_plaster"]
    f1 = c["v_mid"] / (2 * math.pi * c["d_low"])
    jumps = [abs(S.limit("usbm", "ri8507_plaster", f * (1 + 1e-9))[0] - S.limit("usbm", "ri8507_plaster", f * (1 - 1e-9))[0])
             for f in (f1, c["v_mid"] / (2 * math.pi * c["d_high"]), c["v_high"] / (2 * math.pi * c["d_high"]))]
    check(max(jumps) < 1e-9, "RI 8507 plaster curve continuous at its corners %.3f, %.3f, %.3f Hz" %
          (f1, c["v_mid"] / (2 * math.pi * c["d_high"]), c["v_high"] / (2 * math.pi * c["d_high"])))
    # The governing component: each at its own frequency.
    v = verdict(S, "gb6722", "house", [(0.014, 8.0), (0.019, 12.0), (0.024, 60.0)])
    check(v["component"] == "z" and v["verdict"] == "pass" and rel(v["ratio"], 0.024 / 0.025) <= 1e-12,
          "14, 19, 24 mm/s at 8, 12, 60 Hz (limits 15, 20, 25): z governs with %.4f, %s" % (v["ratio"], v["verdict"]))
    v = verdict(S, "gb6722", "house", [(0.014, 8.0), (0.021, 12.0), (0.024, 60.0)])
    check(v["component"] == "y" and v["verdict"] == "exceeds" and v.get("within_range"),
          "y at 12 Hz over 20 mm/s but under 25: 'exceeds (within range)'")
    v = verdict(S, "din4150", "dam", [(1.0, 8.0), (0, 0), (0, 0)])
    check(v["verdict"] == "not covered" and v["ratio"] is None, "a dam under DIN 4150-3: not covered")


def mode_numbers():
    d = fresh("numbers")
    synthetic_run(d)
    rc, out, err, _ = report([d, "--no-pdf", "--standard", "all"])
    check(rc == 0, "report on a synthetic run: exit %d %s" % (rc, err.strip()))
    tables = check_numbers(d)
    rep = json.load(open(os.path.join(d, "report.json")))
    kinds = [r["structure"] for r in rep["receivers"]]
    check(kinds == ["house", "industrial", "historic", "house"], "structure types from /structures, "
          "'' -> the --structure default house: %s" % kinds)
    cats = [r["verdicts"]["din4150"]["category"] for r in rep["receivers"]]
    check(cats == ["line2", "line1", "line3", "line2"], "DIN categories %s" % cats)
    verdicts = [c["attrs"].get("data-verdict") for r in tables["compliance_gb6722"] for c in r["cells"]
                if c["attrs"].get("data-verdict")]
    check(verdicts == [r["verdicts"]["gb6722"]["verdict"] for r in rep["receivers"]],
          "compliance table verdicts equal report.json: %s" % verdicts)
    # No /structures dataset (runs from before it): all receivers get the default.
    d2 = fresh("numbers_no_structures")
    synthetic_run(d2, with_structures=False)
    rc, out, err, _ = report([d2, "--no-pdf", "--structure", "industrial"])
    rep2 = json.load(open(os.path.join(d2, "report.json")))
    check(rc == 0 and all(r["structure"] == "industrial" for r in rep2["receivers"]),
          "without /structures every receiver takes --structure industrial")
    # The run's warnings and notes (summary.json `warnings`) reach the report's first screen,
    # escaped, in a warning box when one is a warning; none: no box.
    d3 = fresh("numbers_warnings")
    said = ["note: the joints damp <0.05>, the far field does not",
            "warning: 12 lp points broke on the joints of the blocks tied to the far field"]
    synthetic_run(d3, warnings=said)
    rc, out, err, _ = report([d3, "--no-pdf"])
    page = open(os.path.join(d3, "report.html")).read()
    box = page.find('<div class="warn">What the run warned about')
    check(rc == 0 and 0 < box < page.find("<h2>1. Receivers</h2>") and
          all(html.escape(w, quote=True) in page[box:] for w in said) and "<0.05>" not in page,
          "the run's warning and note are in a warning box before section 1, escaped")
    rep3 = json.load(open(os.path.join(d3, "report.json")))
    check(rep3["stamp"]["warnings"] == said, "report.json stamp.warnings = summary.json warnings")
    check("What the run" not in open(os.path.join(d, "report.html")).read(),
          "a run without warnings gets no warning box")
    fit = rep["attenuation"]["sadovsky"]
    check(fit["n"] == 4 and fit["alpha_ci"] is not None, "the synthetic run's Sadovsky fit: alpha %.4f "
          "(made with 1.6 and 10%% noise), K %.4f m/s" % (fit["alpha"], fit["K_m_s"]))


def screenshot(html_path, png, width=1200, height=1400, fragment=""):
    exe = shutil.which("chromium")
    if exe is None:
        check(False, "chromium is not installed: install it with 'apt-get install -y "
              "--no-install-recommends chromium' (./blastfield installs it)")
        return None
    prof = os.path.join(WORK, "report_chromium_profile")
    shutil.rmtree(prof, ignore_errors=True)
    subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    "--user-data-dir=" + prof, "--screenshot=" + png,
                    "--window-size=%d,%d" % (width, height), "file://" + html_path + fragment],
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=180)
    shutil.rmtree(prof, ignore_errors=True)
    return png if os.path.isfile(png) else None


def mode_render():
    d = fresh("render")
    synthetic_run(d)
    rc, out, err, wall = report([d, "--standard", "all"])
    check(rc == 0, "report with PDF: exit %d in %.1f s %s" % (rc, wall, err.strip()[-300:]))
    page = open(os.path.join(d, "report.html")).read()
    ext = [s for s in ("http://", "https://", "<script", "<link", "src=\"file", "@import") if s in page]
    srcs = page.count(" src=")
    check(not ext and srcs == page.count(' src="data:image/png;base64,'),
          "HTML self-contained: %d images, all data:image/png;base64; no external link or script" % srcs)
    tables = read_tables(os.path.join(d, "report.html"))
    check(len(tables.get("receivers", [])) == 5, "the HTML has the receivers table (header + 4 rows)")
    pdf = open(os.path.join(d, "report.pdf"), "rb").read()
    pages = pdf.count(b"/Type /Page") - pdf.count(b"/Type /Pages")
    check(pdf.startswith(b"%PDF-") and pages >= 3, "report.pdf is a PDF of %d pages (>= 3)" % pages)
    # The page rendered by real headless chromium (1200 x 1400 px window): the receivers table
    # comes right after the title and the summary box, so it is in the top 1000 px rows.
    import matplotlib.image
    png = screenshot(os.path.join(d, "report.html"), os.path.join(d, "screenshot.png"))
    if png is None:
        check(False, "chromium made no screenshot")
        return
    im = matplotlib.image.imread(png)[:, :, :3]
    grey = im.mean(axis=2)
    top = grey[:1000]
    nonwhite = float(np.mean(top < 0.9))
    # Horizontal rules: pixel rows where over 60% of the band x = 20..520 px is darker than 0.8
    # (the tables' 1-px #999 borders, the boxes' and headings' rules). The receivers table alone
    # has one per row plus the header's two.
    lines = int(np.sum(np.mean(top[:, 20:520] < 0.8, axis=1) > 0.6))
    n_rec = len(tables["receivers"]) - 1
    check(grey.var() > 1e-3, "screenshot %dx%d not blank (pixel variance %.4f > 1e-3)" %
          (im.shape[1], im.shape[0], grey.var()))
    check(nonwhite > 0.03, "%.1f%% of the top 1000 px are not white (> 3%%)" % (100 * nonwhite))
    check(lines >= n_rec + 2, "%d horizontal rule rows in the top 1000 px: the receivers table's "
          "borders are there (>= %d receivers + 2)" % (lines, n_rec))
    # The table header's background (#dde4ec, used for table headers only) in the first rows.
    header = np.all(np.abs(im[:1000] * 255 - np.array([221, 228, 236])) <= 3, axis=2)
    rows_h = np.nonzero(header.sum(axis=1) > 300)[0]
    check(header.sum() > 5000 and len(rows_h) > 0,
          "table header colour over %d px of the top 1000 rows (> 5000), first at row %s" %
          (header.sum(), rows_h[0] if len(rows_h) else "none"))


def read_sac(path):
    """A SAC reader written from the format's definition (IRIS SAC manual, 'SAC data format'),
    not from the report's writer: 70 float32, 40 int32, 192 bytes of text, then NPTS float32."""
    raw = open(path, "rb").read()
    fl = struct.unpack("<70f", raw[0:280])
    it = struct.unpack("<40i", raw[280:440])
    ch = raw[440:632]
    h = {"DELTA": fl[0], "DEPMIN": fl[1], "DEPMAX": fl[2], "B": fl[5], "E": fl[6], "O": fl[7],
         "STLA": fl[31], "STEL": fl[33], "USER0": fl[40], "USER1": fl[41], "USER2": fl[42],
         "USER3": fl[43], "DIST": fl[50], "CMPAZ": fl[57], "CMPINC": fl[58],
         "NVHDR": it[6], "NPTS": it[9], "IFTYPE": it[15], "IDEP": it[16], "IZTYPE": it[17],
         "LEVEN": it[35], "LCALDA": it[38],
         "KSTNM": ch[0:8].decode().strip(), "KEVNM": ch[8:24].decode().strip(),
         "KCMPNM": ch[160:168].decode().strip(), "KNETWK": ch[168:176].decode().strip()}
    data = np.frombuffer(raw, dtype="<f4", offset=632)
    return h, data, len(raw)


def mode_sac():
    d = fresh("sac")
    t, names, pos, vel = synthetic_run(d)
    rc, out, err, _ = report([d, "--no-pdf", "--sac"])
    check(rc == 0, "report --sac: exit %d %s" % (rc, err.strip()))
    ok_h, ok_d, n = True, True, 0
    for r, name in enumerate(names):
        for c, comp in enumerate("XYZ"):
            h, data, size = read_sac(os.path.join(d, "sac", "%s.%s.sac" % (name, comp)))
            n += 1
            exp = {"NVHDR": 6, "NPTS": len(t), "IFTYPE": 1, "IDEP": 7, "IZTYPE": 11, "LEVEN": 1,
                   "LCALDA": 0, "KSTNM": name, "KCMPNM": comp, "KNETWK": "BF", "KEVNM": "synthetic",
                   "DELTA": float(np.float32(t[1] - t[0])), "B": float(np.float32(t[0])),
                   "USER0": float(np.float32(pos[r, 0])), "USER1": float(np.float32(pos[r, 1])),
                   "USER2": float(np.float32(pos[r, 2])), "STEL": float(np.float32(pos[r, 2])),
                   "STLA": -12345.0, "O": 0.0, "CMPINC": 0.0 if comp == "Z" else 90.0}
            bad = {k: (h[k], v) for k, v in exp.items() if h[k] != v}
            if abs(h["E"] - (t[0] + (len(t) - 1) * (t[1] - t[0]))) > 1e-6 * t[-1]:
                bad["E"] = (h["E"], t[-1])
            R = np.linalg.norm(pos[r] - np.array([0, 0, -2.0]))
            if rel(h["DIST"], R / 1000) > 1e-6:
                bad["DIST"] = (h["DIST"], R / 1000)
            if size != 632 + 4 * len(t):
                bad["size"] = (size, 632 + 4 * len(t))
            if bad:
                ok_h = False
                print("  %s.%s: %s" % (name, comp, bad))
            ref = (vel[r, :, c] * 1e9).astype("<f4")
            ok_d &= np.array_equal(data, ref) and h["DEPMAX"] == ref.max() and h["DEPMIN"] == ref.min()
    check(ok_h, "%d SAC files: header fields (NVHDR 6, NPTS, DELTA, B, E, IFTYPE ITIME, IDEP IVEL, "
          "LEVEN, KSTNM, KCMPNM, USER0-2 = position, STEL, DIST) read back by an independent reader" % n)
    check(ok_d, "samples equal the receivers.h5 velocity in nm/s as float32, bit for bit")


def listing(d):
    out = []
    for root, dirs, files in os.walk(d):
        for x in dirs + files:
            out.append(os.path.relpath(os.path.join(root, x), d))
    return sorted(out)


def mode_bad_input():
    base = fresh("bad")
    cases = []
    d = os.path.join(base, "run")
    os.makedirs(d)
    synthetic_run(d)
    cases.append(("missing folder", [os.path.join(base, "nowhere")], ["not a folder"], None))
    empty = os.path.join(base, "empty")
    os.makedirs(empty)
    cases.append(("folder that is not a run", [empty], ["not a blastfield run", "summary.json"], empty))
    norec = os.path.join(base, "norec")
    os.makedirs(norec)
    json.dump({"scene": "x", "n_receivers": 0, "charges": []}, open(os.path.join(norec, "summary.json"), "w"))
    cases.append(("run without receivers", [norec], ["no receivers", "Stations file"], norec))
    cases.append(("unknown standard", [d, "--standard", "iso4866"], ["iso4866", "gb6722"], d))
    cases.append(("unknown --structure", [d, "--structure", "castle"], ["castle", "house"], d))
    cases.append(("unknown rock type", [d, "--rock-type", "granite"], ["granite", "hard"], d))
    cases.append(("unknown option", [d, "--colour"], ["--colour"], d))
    bad_s = os.path.join(base, "bad_structure")
    os.makedirs(bad_s)
    synthetic_run(bad_s, structures=("", "hospital"))
    cases.append(("unknown structure in /structures", [bad_s], ["hospital", "s20", "stations file"], bad_s))
    corrupt = os.path.join(base, "corrupt")
    os.makedirs(corrupt)
    synthetic_run(corrupt)
    raw = open(os.path.join(corrupt, "receivers.h5"), "rb").read()
    open(os.path.join(corrupt, "receivers.h5"), "wb").write(raw[:len(raw) // 3])
    cases.append(("truncated receivers.h5", [corrupt], ["receivers.h5"], corrupt))
    garbage = os.path.join(base, "garbage")
    os.makedirs(garbage)
    synthetic_run(garbage)
    open(os.path.join(garbage, "receivers.h5"), "wb").write(b"not hdf5 at all\n" * 100)
    cases.append(("receivers.h5 not HDF5", [garbage], ["receivers.h5", "HDF5"], garbage))
    novel = os.path.join(base, "novel")
    os.makedirs(novel)
    synthetic_run(novel)
    import h5py
    with h5py.File(os.path.join(novel, "receivers.h5"), "a") as f:
        del f["velocity"]
    cases.append(("receivers.h5 without /velocity", [novel], ["/velocity"], novel))
    badjson = os.path.join(base, "badjson")
    os.makedirs(badjson)
    synthetic_run(badjson)
    open(os.path.join(badjson, "summary.json"), "w").write('{"scene": "x", ')
    cases.append(("summary.json cut short", [badjson], ["summary.json", "JSON"], badjson))
    for what, args, words, folder in cases:
        before = listing(folder) if folder else None
        rc, out, err, _ = report(args)
        lines = err.strip().splitlines()
        ok = (rc == 2 and len(lines) == 1 and lines[0].startswith("error: ") and
              all(w in lines[0] for w in words) and "Traceback" not in err and out == "")
        left = listing(folder) if folder else None
        ok &= before == left
        check(ok, "%s: exit %d, %s%s" % (what, rc, lines[0] if lines else "(no message)",
                                          "" if before == left else "; files left: %s" % sorted(set(left) - set(before))))


def mode_end_to_end():
    d = os.path.join(WORK, "report_end_to_end")
    shutil.rmtree(d, ignore_errors=True)
    scene = os.path.join(SRC, "inputs", "paper", "cavity_pressure_unrefined.prm")
    t0 = time.time()
    p = subprocess.run([BIN, "run", scene, "--output", d, "--set", "End time=0.002",
                        "--set", "Output/Write snapshots=false", "--set", "Output/Progress interval=0"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=600)
    t_run = time.time() - t0
    check(p.returncode == 0, "short real run (cavity_pressure_unrefined, 2 ms): exit %d in %.1f s" % (p.returncode, t_run))
    if p.returncode:
        print(p.stdout.decode()[-2000:])
        return
    rc, out, err, wall = report([d, "--standard", "all", "--sac"])
    check(rc == 0, "report --standard all --sac on it: exit %d in %.1f s %s" % (rc, wall, err.strip()[-300:]))
    for f in ("report.html", "report.pdf", "report.json", "sac/r1.X.sac"):
        check(os.path.isfile(os.path.join(d, f)), "wrote %s" % f)
    check_numbers(d)
    rep = json.load(open(os.path.join(d, "report.json")))
    import csv
    rows = {r["name"]: r for r in csv.DictReader(open(os.path.join(d, "receivers.csv")))}
    worst = 0.0
    for r in rep["receivers"]:
        c = rows[r["name"]]
        pairs = [(r["ppv_m_s"][k], float(c["ppv_%s_m_s" % "xyz"[k]])) for k in range(3)]
        pairs += [(r["ppv_vector_m_s"], float(c["ppv_vector_m_s"])), (r["distance_m"], float(c["distance_to_charge_m"])),
                  (r["dominant_frequency_hz"], float(c["dominant_frequency_hz"]))]
        worst = max(worst, max(rel(a, b) for a, b in pairs))
    # receivers.csv prints 9 significant digits: 5e-9 relative at most.
    check(worst <= 1e-8, "report.json equals the run's receivers.csv (PPV, distance, dominant "
          "frequency; largest relative difference %.1e <= 1e-8)" % worst)
    check(t_run + wall < 120, "run + report in %.1f s" % (t_run + wall))


MODES = {"analysis": mode_analysis, "fit": mode_fit, "verdicts": mode_verdicts, "numbers": mode_numbers,
         "render": mode_render, "sac": mode_sac, "bad_input": mode_bad_input, "end_to_end": mode_end_to_end}
MODES[MODE]()
if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
print("all checks passed")
