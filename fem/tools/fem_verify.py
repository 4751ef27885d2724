#!/usr/bin/python3
"""Far-field verification figures from blastfield-fem-check JSON output.

  fem_verify.py selfcheck                  reference ODE vs REFERENCES 1.2/1.3 closed forms (table A)
  fem_verify.py sharpe  run.json [--tol-peak 0.03 --tol-l2 0.05]
  fem_verify.py absorbing run.json [--tol 0.02]
  fem_verify.py lamb run.json [--tol-corr 0.99]
  fem_verify.py lysmer                     closed form of REFERENCES 3.1 vs its table (nu = 0.25)
  fem_verify.py oblique run.json --t1 T1 --t2 T2 [--tol-rel 0.25 --tol-abs 5e-4]
  fem_verify.py newmark nm.json ex.json --duration T [--tol-l2 0.05]

Exit code 0 if every figure is within its tolerance, 1 otherwise. Prints one JSON object.
The receivers' velocities are v(n+1/2): their times are shifted by -dt/2.
"""
import json
import math
import sys

import numpy as np
from scipy.integrate import solve_ivp


def pressure(kind, t, P0, T=0.0, eta1=0.0, eta2=0.0):
    t = np.asarray(t, dtype=float)
    if kind == "step":
        return np.where(t >= 0, P0, 0.0)
    if kind == "exponential":
        return np.where(t >= 0, P0 * np.exp(-eta1 * t), 0.0)
    if kind == "duvall":
        return np.where(t >= 0, P0 * (np.exp(-eta1 * t) - np.exp(-eta2 * t)), 0.0)
    if kind == "hann":
        return np.where((t >= 0) & (t < T), P0 * 0.5 * (1 - np.cos(2 * np.pi * t / T)), 0.0)
    raise ValueError(kind)


class Sharpe:
    """Radial velocity of the pressurised cavity (REFERENCES 1.1) by integrating the cavity
    oscillator f'' + 2 alpha f' + omega0^2 f = -(a/rho) p(tau) to 1e-11 relative."""

    def __init__(self, a, rho, cp, nu, pfun, t_end, breaks=()):
        cs = cp * math.sqrt((1 - 2 * nu) / (2 * (1 - nu)))
        self.a, self.rho, self.cp = a, rho, cp
        self.alpha = 2 * cs * cs / (a * cp)
        self.w0 = 2 * cs / a
        self.p = pfun
        rhs = lambda t, y: [y[1], -(a / rho) * float(pfun(t)) - 2 * self.alpha * y[1] - self.w0 ** 2 * y[0]]
        # integrate piecewise between the pressure's kinks
        pts = sorted(set([0.0] + [b for b in breaks if 0 < b < t_end] + [t_end]))
        self.segments = []
        y0 = [0.0, 0.0]
        for t0, t1 in zip(pts[:-1], pts[1:]):
            s = solve_ivp(rhs, (t0, t1), y0, method="DOP853", rtol=1e-11, atol=1e-30,
                          dense_output=True, max_step=(t1 - t0) / 50)
            self.segments.append((t0, t1, s.sol))
            y0 = s.y[:, -1]

    def f(self, tau):
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        F = np.zeros_like(tau)
        dF = np.zeros_like(tau)
        for t0, t1, sol in self.segments:
            m = (tau >= t0) & (tau <= t1)
            if m.any():
                y = sol(tau[m])
                F[m], dF[m] = y[0], y[1]
        ddF = -(self.a / self.rho) * self.p(tau) - 2 * self.alpha * dF - self.w0 ** 2 * F
        pos = tau > 0
        return F * pos, dF * pos, ddF * pos

    def velocity(self, r, t):
        tau = np.asarray(t) - (r - self.a) / self.cp
        F, dF, ddF = self.f(tau)
        return -ddF / (self.cp * r) - dF / r ** 2

    def displacement(self, r, t):
        tau = np.asarray(t) - (r - self.a) / self.cp
        F, dF, _ = self.f(tau)
        return -dF / (self.cp * r) - F / r ** 2


def selfcheck():
    # REFERENCES 1.4 table A: nu 0.25, c_p 5000, rho 2600, a 0.05, P0 100 MPa, r 0.5 m.
    a, rho, cp, nu, P0, r = 0.05, 2600.0, 5000.0, 0.25, 100e6, 0.5
    table = [(5, 2.730827e-06, 3.406146e-01, 2.581692e-06, 2.889808e-01),
             (10, 3.623145e-06, 3.994703e-02, 3.173250e-06, -2.351797e-02),
             (20, 2.566731e-06, -1.786677e-01, 1.608535e-06, -2.108384e-01),
             (40, 2.921851e-07, -2.428236e-02, -6.992647e-07, -1.029707e-02),
             (80, 6.116897e-07, -9.864552e-04, -1.002311e-07, 1.018167e-03),
             (160, 5.770394e-07, -2.084948e-05, -2.823083e-08, 5.437672e-04)]
    step = Sharpe(a, rho, cp, nu, lambda t: pressure("step", t, P0), 2e-4)
    expo = Sharpe(a, rho, cp, nu, lambda t: pressure("exponential", t, P0, eta1=2e4), 2e-4)
    worst = 0.0
    t0 = (r - a) / cp
    for row in table:
        t = t0 + row[0] * 1e-6
        got = [step.displacement(r, t)[0], step.velocity(r, t)[0], expo.displacement(r, t)[0],
               expo.velocity(r, t)[0]]
        for g, e in zip(got, row[1:]):
            worst = max(worst, abs(g - e) / max(abs(e), 1e-3 * abs(row[2])))
    ok = worst < 1e-5
    print(json.dumps({"check": "sharpe reference vs REFERENCES table A", "max_rel_error": worst,
                      "ok": bool(ok)}))
    return ok


def sharpe(run, tol_peak, tol_l2, prm):
    a, rho, cp, nu = prm["a"], prm["rho"], prm["cp"], prm["nu"]
    T, P0 = prm["T"], prm["P0"]
    t = np.array(run["time"]) - 0.5 * run["dt_fem_s"]
    ref = Sharpe(a, rho, cp, nu, lambda s: pressure("hann", s, P0, T=T), t[-1] + 1e-9, breaks=[T])
    out = {"check": "sharpe", "degree": run["degree"], "n_fem_dofs": run["n_fem_dofs"],
           "receivers": []}
    ok = True
    by_radius = {}
    for rec in run["receivers"]:
        x = np.array(rec["position"])
        r = float(np.linalg.norm(x))
        v = np.stack([rec["vx"], rec["vy"], rec["vz"]], axis=1)
        vr = v @ (x / r)
        vref = ref.velocity(r, t)
        peak_err = (np.max(np.abs(vr)) - np.max(np.abs(vref))) / np.max(np.abs(vref))
        l2 = float(np.sqrt(np.sum((vr - vref) ** 2) / np.sum(vref ** 2)))
        tangential = float(np.max(np.linalg.norm(v - np.outer(vr, x / r), axis=1)) / np.max(np.abs(vref)))
        good = abs(peak_err) <= tol_peak and l2 <= tol_l2
        ok &= good
        out["receivers"].append({"name": rec["name"], "r_over_a": r / a, "peak_ref": float(np.max(np.abs(vref))),
                                 "peak_fem": float(np.max(np.abs(vr))), "peak_rel_error": float(peak_err),
                                 "l2_misfit": l2, "max_tangential_over_peak": tangential, "ok": bool(good)})
    out["ok"] = bool(ok)
    out["tolerances"] = {"peak": tol_peak, "l2": tol_l2}
    print(json.dumps(out, indent=1))
    return ok


def absorbing(run, tol, prm):
    """A plane P pulse travelling down a column toward an absorbing bottom: the energy left in
    the model after the pulse has reached the bottom, relative to the energy put in, is the
    reflected fraction (plus the column's numerical dispersion tail)."""
    e = run["energy"]
    W = e["external"]
    left = e["kinetic"] + e["elastic"]
    frac = left / W
    # receiver based: reflected amplitude at the upper receiver, relative to the incident peak
    out = {"check": "absorbing", "degree": run["degree"], "work_in_J": W, "energy_left_J": left,
           "absorbed_J": e["boundary"], "reflected_energy_fraction": frac}
    t = np.array(run["time"]) - 0.5 * run["dt_fem_s"]
    for rec in run["receivers"]:
        vz = np.array(rec["vz"])
        tsplit = prm.get("split_" + rec["name"])
        if tsplit is not None:
            inc = np.max(np.abs(vz[t < tsplit]))
            refl = np.max(np.abs(vz[t >= tsplit]))
            out["amplitude_ratio_" + rec["name"]] = float(refl / inc)
    ok = frac <= tol
    out["ok"] = bool(ok)
    out["tolerance"] = tol
    print(json.dumps(out, indent=1))
    return ok


def pekeris_W(tau):
    """Lamb's problem, nu = 1/4, vertical step load: w = P/(mu r) W(tau), tau = c_s t / r
    (REFERENCES 2.1, Pekeris form), positive in the direction of the load."""
    tau = np.asarray(tau, dtype=float)
    gR2 = (3 + math.sqrt(3)) / 4
    W = np.zeros_like(tau)
    m1 = (tau > 1 / math.sqrt(3)) & (tau < 1)
    t = tau[m1]
    W[m1] = (6 - math.sqrt(3) / np.sqrt(t * t - 0.25) - math.sqrt(3 * math.sqrt(3) + 5) / np.sqrt(gR2 - t * t)
             + math.sqrt(3 * math.sqrt(3) - 5) / np.sqrt(t * t - (3 - math.sqrt(3)) / 4)) / (32 * math.pi)
    m2 = (tau >= 1) & (tau < math.sqrt(gR2))
    t = tau[m2]
    W[m2] = (6 - math.sqrt(3 * math.sqrt(3) + 5) / np.sqrt(gR2 - t * t)) / (16 * math.pi)
    W[tau >= math.sqrt(gR2)] = 3 / (8 * math.pi)
    return W


def lamb(run, tol_corr, prm):
    rho, cs, T, A = prm["rho"], prm["cs"], prm["T"], prm["A"]
    mu = rho * cs * cs
    src = np.array([prm["x0"], prm["y0"], 0.0])
    t_fem = np.array(run["time"]) - 0.5 * run["dt_fem_s"]
    t_end = t_fem[-1]
    out = {"check": "lamb", "degree": run["degree"], "n_fem_dofs": run["n_fem_dofs"], "receivers": []}
    ok = True
    for rec in run["receivers"]:
        r = float(np.linalg.norm(np.array(rec["position"]) - src))
        # G(t) = integral of the step response (per unit force), on a fine grid; then
        # w = G * F'' (F'' of the Hann force), v = dw/dt.
        h = 2e-8
        tk = np.arange(0, t_end + h, h)
        K = pekeris_W(cs * tk / r) / (mu * r)
        G = np.concatenate([[0.0], np.cumsum(0.5 * (K[1:] + K[:-1]) * h)])
        dt = 1e-6
        tg = np.arange(0, t_end + dt, dt)
        Gg = np.interp(tg, tk, G)
        F2 = np.where(tg < T, A * 2 * math.pi ** 2 / T ** 2 * np.cos(2 * math.pi * tg / T), 0.0)
        w = np.convolve(Gg, F2)[: len(tg)] * dt
        v = np.gradient(w, dt)
        vref = np.interp(t_fem, tg, v)
        vfem = -np.array(rec["vz"])  # the load points down (-z); w is positive along the load
        corr = float(np.corrcoef(vfem, vref)[0, 1])
        peak = float(np.max(np.abs(vfem)) / np.max(np.abs(vref)) - 1)
        l2 = float(np.sqrt(np.sum((vfem - vref) ** 2) / np.sum(vref ** 2)))
        good = corr >= tol_corr
        ok &= good
        out["receivers"].append({"name": rec["name"], "r": r, "correlation": corr, "peak_rel_error": peak,
                                 "l2_misfit": l2, "ok": bool(good)})
    out["ok"] = bool(ok)
    out["tolerance_correlation"] = tol_corr
    print(json.dumps(out, indent=1))
    return ok


def lysmer_energy(theta, nu, a=1.0, b=1.0):
    """REFERENCES 3.1: reflected energy fractions (E_PP, E_PS) of a plane P wave at angle theta
    (rad, from the normal) on a Lysmer dashpot face."""
    kappa = math.sqrt((1 - 2 * nu) / (2 * (1 - nu)))  # c_s / c_p
    if theta == 0:
        return ((1 - a) / (1 + a)) ** 2, 0.0
    g = math.asin(kappa * math.sin(theta))
    Q = math.cos(2 * g)
    ct, st, cg, sg = math.cos(theta), math.sin(theta), math.cos(g), math.sin(g)
    s2t, s2g = math.sin(2 * theta), math.sin(2 * g)
    D = -(Q + a * ct) * (Q + b * cg) - (s2g + a * st) * (kappa ** 2 * s2t + b * sg)
    Rpp = ((Q - a * ct) * (Q + b * cg) - (s2g + a * st) * (kappa ** 2 * s2t - b * sg)) / D
    Rps = (-(Q + a * ct) * (kappa ** 2 * s2t - b * sg) - (kappa ** 2 * s2t + b * sg) * (Q - a * ct)) / D
    return Rpp ** 2, Rps ** 2 * math.tan(theta) / math.tan(g)


LYSMER_TABLE = {0: (0, 0), 10: (0.0000, 0.0001), 20: (0.0001, 0.0001), 30: (0.0003, 0.0001),
                40: (0.0000, 0.0016), 45: (0.0002, 0.0037), 50: (0.0017, 0.0072),
                60: (0.0179, 0.0179), 70: (0.0878, 0.0294), 80: (0.3155, 0.0301),
                89: (0.8928, 0.0052)}


def lysmer_selfcheck():
    worst = 0.0
    for deg, (epp, eps) in LYSMER_TABLE.items():
        a, b = lysmer_energy(math.radians(deg), 0.25)
        worst = max(worst, abs(a - epp), abs(b - eps))
    ok = worst <= 0.6e-4  # the table has 4 decimals
    print(json.dumps({"check": "lysmer closed form vs REFERENCES 3.1 table", "max_abs_diff": worst,
                      "ok": bool(ok)}))
    return ok


def oblique(run, t1, t2, tol_rel, tol_abs, nu=0.25):
    """Reflected energy of the --p-mode packet: E(t) (kinetic + elastic in the box) over the
    initial energy in the window [t1, t2] after the incident packet has left and before the
    reflected packets reach the top. Reference: REFERENCES 3.1 E_PP + E_PS averaged over the
    packet's plane-wave components k_z (angle atan(k_x/k_z)) with weights A(k)^2 omega(k)^4
    (the energy of each component)."""
    m = run["p_mode"]
    kx = m["kx"]
    k = np.array(m["k"])
    w = np.array(m["w"]) ** 2 * (k ** 2 + kx ** 2) ** 2
    th = np.arctan2(kx, np.abs(k))
    E = np.array([sum(lysmer_energy(x, nu)) for x in th])
    ref = float(np.sum(w * E) / np.sum(w))
    theta = math.radians(m["theta_deg"])
    epp, eps = lysmer_energy(theta, nu)
    h = run["energy_history"]
    t = np.array(h["time"])
    e = np.array(h["mechanical"]) / run["initial_energy"]
    win = (t >= t1) & (t <= t2)
    meas = float(e[win][0])
    out = {"check": "oblique", "theta_deg": m["theta_deg"], "n_fem_dofs": run["n_fem_dofs"],
           "steps": run["steps"], "box_width_times_kx_over_pi": m["box_width_times_kx_over_pi"],
           "table_E_PP": LYSMER_TABLE.get(int(round(m["theta_deg"])), (None, None))[0],
           "table_E_PS": LYSMER_TABLE.get(int(round(m["theta_deg"])), (None, None))[1],
           "closed_form_E_PP_plus_E_PS_at_theta": epp + eps,
           "reference_spectrum_averaged": ref,
           "angle_range_deg_1_over_e2": [math.degrees(math.atan2(kx, k[np.argmax(w)] * 1.2)),
                                         math.degrees(math.atan2(kx, k[np.argmax(w)] * 0.8))],
           "measured_reflected_fraction_at_t1": meas,
           "measured_window_min_max": [float(e[win].min()), float(e[win].max())],
           "window_s": [t1, t2], "energy_balance_error": run["energy_balance_error"]}
    ok = abs(meas - ref) <= max(tol_rel * ref, tol_abs)
    out["tolerance"] = "|measured - reference| <= max(%g reference, %g)" % (tol_rel, tol_abs)
    out["ok"] = bool(ok)
    print(json.dumps(out, indent=1))
    return ok


def newmark(nm, ex, T, tol_l2, rho=2600.0, c=5000.0, depth=30.0, P=1e6):
    """Newmark against the explicit run and the exact incident plane wave v_z = -p(t - d/c)/(rho c)
    at the receiver (before any reflection from the bottom could return)."""
    out = {"check": "newmark", "pulse_duration_s": T}
    ok = True
    def trace(r):
        return np.array(r["time"]) - 0.5 * r["dt_fem_s"], np.array(r["receivers"][0]["vz"])
    te, ve = trace(ex)
    for name, r in (("explicit", ex), ("newmark", nm)):
        t, v = trace(r)
        s = t - depth / c
        p = np.where((s > 0) & (s < T), P * 0.5 * (1 - np.cos(2 * np.pi * s / T)), 0.0)
        vref = -p / (rho * c)
        mask = t < 3 * depth / c
        l2 = float(np.sqrt(np.sum((v[mask] - vref[mask]) ** 2) / np.sum(vref[mask] ** 2)))
        vx = np.interp(t, te, ve)
        l2x = float(np.sqrt(np.sum((v[mask] - vx[mask]) ** 2) / np.sum(vx[mask] ** 2)))
        e = r["energy"]
        d = {"dt_s": r["dt_fem_s"], "dt_over_critical": r["dt_fem_s"] / r["dt_critical_s"],
             "steps": r["steps"], "wall_seconds": r["wall_seconds"], "stable": r["stable"],
             "peak_rel_error": float(v.min() / vref.min() - 1), "l2_vs_exact": l2,
             "l2_vs_explicit": l2x, "energy_balance_error": r["energy_balance_error"],
             "energy_left_over_work": (e["kinetic"] + e["elastic"]) / e["external"],
             "max_mechanical_over_work": None}
        if "solver_iterations_total" in r:
            d["cg_iterations_per_step"] = r["solver_iterations_total"] / r["steps"]
        out[name] = d
    n = out["newmark"]
    ok = nm["stable"] and n["energy_balance_error"] < 1e-6 and n["energy_left_over_work"] < 1 and \
        (tol_l2 <= 0 or n["l2_vs_exact"] <= tol_l2)
    out["tolerance"] = {"energy_balance": 1e-6, "l2_vs_exact": tol_l2 if tol_l2 > 0 else None}
    out["ok"] = bool(ok)
    print(json.dumps(out, indent=1))
    return ok


def main(argv):
    if len(argv) < 2:
        print(__doc__)
        return 2
    mode = argv[1]
    if mode == "newmark":
        opts = {}
        i = 4
        while i < len(argv):
            opts[argv[i].lstrip("-")] = float(argv[i + 1])
            i += 2
        nm, ex = json.load(open(argv[2])), json.load(open(argv[3]))
        return 0 if newmark(nm, ex, opts["duration"], opts.get("tol-l2", 0.05)) else 1
    opts = {}
    i = 3
    while i < len(argv):
        opts[argv[i].lstrip("-")] = float(argv[i + 1])
        i += 2
    if mode == "selfcheck":
        return 0 if selfcheck() else 1
    if mode == "lysmer":
        return 0 if lysmer_selfcheck() else 1
    run = json.load(open(argv[2]))
    if mode == "sharpe":
        prm = dict(a=1.0, rho=2600.0, cp=5000.0, nu=0.25, T=1e-3, P0=1e6)
        prm.update({k: v for k, v in opts.items() if k in prm})
        return 0 if sharpe(run, opts.get("tol-peak", 0.03), opts.get("tol-l2", 0.05), prm) else 1
    if mode == "absorbing":
        prm = {k: v for k, v in opts.items() if k.startswith("split_")}
        return 0 if absorbing(run, opts.get("tol", 0.02), prm) else 1
    if mode == "oblique":
        return 0 if oblique(run, opts["t1"], opts["t2"], opts.get("tol-rel", 0.25),
                            opts.get("tol-abs", 5e-4)) else 1
    if mode == "lamb":
        prm = dict(rho=2600.0, cs=5000 / math.sqrt(3), T=4e-3, A=1e6, x0=50.0, y0=50.0)
        prm.update({k: v for k, v in opts.items() if k in prm})
        return 0 if lamb(run, opts.get("tol-corr", 0.99), prm) else 1
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
