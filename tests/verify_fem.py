#!/usr/bin/python3
"""Far-field (FEM) verification through the standalone driver blastfield-fem-check, against the
references coded in fem/tools/fem_verify.py (Sharpe closed form, plane-wave dashpot, Pekeris).
usage: verify_fem.py FEM_CHECK SOURCE_DIR WORK_DIR
       {selfcheck|sharpe|absorbing|cfl|lamb|mpi|newmark|geostatic|convergence|lysmer|oblique|
        layered|rayleigh|gmsh}
  sharpe:    radial velocity at 5a and 10a, peak within 3%, normalised L2 misfit below 5% (p = 2)
  absorbing: plane P wave at normal incidence reflects below 2% of its energy
  cfl:       stable at 0.9 x the computed critical step; at 1.1 x detected unstable (exit code 3)
  lamb:      vertical surface velocity, correlation >= 0.99 with Pekeris (p = 3, 2 ranks; slow)
  mpi:       np 2 receivers equal np 1 to 1e-10 relative (Sharpe scene)
  newmark:   implicit Newmark at 10 x the explicit critical step: stable, ledger balanced to 1e-6,
             bounded; 10 ms pulse within 5 % L2 of the exact plane wave (also reports the 2 ms pulse)
  geostatic: static gravity solve of a layered column: sigma_zz at every Gauss point within 1e-6
             of -g int rho dz (relative to the largest); the explicit run from it stays at rest
  convergence: plane pulse vs d'Alembert, L2 error of u under h/2 refinement (4 levels) for p = 1
             (observed order of the last pair in [1.8, 2.3]) and p = 2 (last two pairs >= 2.8)
  lysmer:    the REFERENCES 3.1 closed form reproduces its table (nu = 0.25)
  oblique:   plane P packets at 0, 30, 45, 60 degrees on a dashpot face: reflected energy within
             max(10 %, 1e-4) of REFERENCES 3.1 (E_PP + E_PS averaged over the packet's spectrum)
  layered:   plane P pulse through a layer interface at normal incidence: particle-velocity
             reflection R = (Z1 - Z2)/(Z1 + Z2) and transmission T = 2 Z1/(Z1 + Z2) (Z = rho c_p)
             within 2 %, arrival times in layer 2 within 1 % of the travel time, c_p2 within 1 %
  rayleigh:  Rayleigh damping xi = 0.05 at [125, 500] Hz: alpha, beta are the standard pair; the
             energy of plane P packets at 125, 250, 500 Hz decays as exp(-2 xi(omega) omega t)
             (xi within 5 % of the spectrum-averaged and of the narrow-band value); ledger 1e-10;
             with Damping/Stiffness part = mu only, the 250 Hz packet decays with beta scaled by
             2 mu / (lambda + 2 mu), the same 5 %
  gmsh:      a .msh box (fem_gmsh_mesh.py) against Mesh = box of the same geometry: receivers
             agree to 1e-8 relative (free sides, fixed sides by id, material by physical volume);
             the free-sided run against the exact plane wave (L2 misfit below 5 %)
"""
import json, math, os, subprocess, sys

tool, source, work, kind = sys.argv[1:5]
verify = [sys.executable, os.path.join(source, "fem/tools/fem_verify.py")]
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1")
mpirun = ["mpirun", "-np", "2", "--bind-to", "none"]


def run(scene, out, *extra, ranks=1):
    cmd = ([] if ranks == 1 else mpirun) + [tool, os.path.join(source, scene)] + list(extra)
    with open(out, "w") as f:
        return subprocess.run(cmd, stdout=f, env=env).returncode


if kind == "selfcheck":
    sys.exit(subprocess.run(verify + ["selfcheck"]).returncode)
if kind == "sharpe":
    out = os.path.join(work, "fem_sharpe.json")
    assert run("inputs/verification/fem_sharpe.prm", out) == 0
    sys.exit(subprocess.run(verify + ["sharpe", out]).returncode)
if kind == "absorbing":
    out = os.path.join(work, "fem_absorbing.json")
    assert run("inputs/verification/fem_absorbing.prm", out) == 0
    sys.exit(subprocess.run(verify + ["absorbing", out, "--split_z30", "0.012"]).returncode)
if kind == "cfl":
    scene = "inputs/verification/fem_absorbing.prm"
    out = os.path.join(work, "fem_cfl.json")
    stable = run(scene, out, "--dt-factor", "0.9", "--quiet-traces", "--set", "End time=0.1")
    unstable = run(scene, out, "--dt-factor", "1.1", "--quiet-traces", "--set", "End time=0.1")
    print("exit codes: 0.9 x critical -> %d (want 0), 1.1 x critical -> %d (want 3)"
          % (stable, unstable))
    sys.exit(0 if stable == 0 and unstable == 3 else 1)
if kind == "lamb":
    out = os.path.join(work, "fem_lamb.json")
    assert run("inputs/verification/fem_lamb.prm", out, ranks=2) == 0
    sys.exit(subprocess.run(verify + ["lamb", out]).returncode)
if kind == "mpi":
    def on_1_and_2_ranks(scene, tag, *extra):
        """The driver's JSON of the scene on 1 and on 2 ranks, and the largest receiver
        difference relative to each receiver's peak."""
        outs = [os.path.join(work, "fem_%s_np%d.json" % (tag, n)) for n in (1, 2)]
        for out, n in zip(outs, (1, 2)):
            assert run(scene, out, *extra, ranks=n) == 0
        r1, r2 = (json.load(open(o)) for o in outs)
        worst = 0.0
        for x, y in zip(r1["receivers"], r2["receivers"]):
            scale = max(abs(v) for c in ("vx", "vy", "vz") for v in x[c]) or 1.0
            for c in ("vx", "vy", "vz"):
                worst = max(worst, max(abs(p - q) for p, q in zip(x[c], y[c])) / scale)
        return r1, r2, worst
    # The ledger is summed exactly (io/exact_sum.h): the same energies on 2 ranks, also with
    # Rayleigh damping (its work kept per dof), to the 10 digits the JSON prints; and a mesh read
    # from gmsh (fem_gmsh.msh, 1 m hexahedra) gives the same receivers and ledger too.
    cases = [("Sharpe scene", "inputs/verification/fem_sharpe.prm", "sharpe", []),
             ("with Rayleigh damping", "inputs/verification/fem_sharpe.prm", "damped",
              ["--set", "Far field/Damping/Damping ratio=0.05"]),
             ("gmsh mesh", "inputs/verification/fem_gmsh.prm", "gmsh",
              ["--p-mode", "0,8,1,-7", "--set", "Far field/Time step/Time step=4.5e-5"])]
    ok = True
    for label, scene, tag, extra in cases:
        r1, r2, worst = on_1_and_2_ranks(scene, tag, *extra)
        same = r1["energy"] == r2["energy"]
        good = worst <= 1e-10 and same and (tag != "damped" or r1["energy"]["damping"] > 0)
        print("%s: max |v(np=2) - v(np=1)| / PPV = %.3e; energy (damping %.6g J) %s"
              % (label, worst, r1["energy"]["damping"], "the same" if same else "DIFFERS"))
        ok &= good
    sys.exit(0 if ok else 1)
if kind == "lysmer":
    sys.exit(subprocess.run(verify + ["lysmer"]).returncode)
if kind == "newmark":
    rc = 0
    for label, scene, T, tol in (("10 ms pulse", "inputs/verification/fem_newmark.prm", 0.01, 0.05),
                                 ("2 ms pulse", "inputs/verification/fem_absorbing.prm", 0.002, 0)):
        nm = os.path.join(work, "fem_newmark_%g.json" % T)
        ex = os.path.join(work, "fem_newmark_explicit_%g.json" % T)
        common = ["--set", "Far field/Face load/Duration=%g" % T, "--set", "End time=0.03"]
        assert run(scene, nm, *common, "--set", "Far field/Time step/Integrator=newmark",
                   "--set", "Far field/Time step/Implicit step factor=10") == 0
        assert run(scene, ex, *common, "--set", "Far field/Time step/Integrator=explicit") == 0
        print(label)
        sys.stdout.flush()
        rc |= subprocess.run(verify + ["newmark", nm, ex, "--duration", str(T), "--tol-l2", str(tol)]).returncode
    sys.exit(rc)
if kind == "geostatic":
    out = os.path.join(work, "fem_geostatic.json")
    code = run("inputs/verification/fem_geostatic.prm", out, "--quiet-traces")
    r = json.load(open(out))
    g = r["geostatic"]
    # at rest: |u - u0| against the static settlement scale rho g H^2 / E
    scale = 2600 * 9.81 * 40 ** 2 / 54.1666667e9
    res = {"szz_max_error_over_max": g["szz_max_error_over_max"],
           "szz_max_pointwise_rel_error": g["szz_max_pointwise_rel_error"],
           "mean_sxx_over_szz": g["mean_sxx_over_szz"], "k0": g["k0_nu_over_1_minus_nu"],
           "cg_iterations": g["cg_iterations"], "run_exit_code": code,
           "max_velocity_m_s": r["max_velocity"],
           "max_perturbation_over_settlement_scale": r["max_perturbation"] / scale}
    ok = (code == 0 and g["szz_max_error_over_max"] <= 1e-6 and
          abs(g["mean_sxx_over_szz"] - g["k0_nu_over_1_minus_nu"]) <= 1e-6 and
          res["max_perturbation_over_settlement_scale"] <= 1e-9)
    res["ok"] = ok
    print(json.dumps(res, indent=1))
    sys.exit(0 if ok else 1)
if kind == "convergence":
    res = {"reference": "d'Alembert plane pulse, ||u_h - u||_L2 / ||u||_L2 after 40 m of travel"}
    ok = True
    for p, nz0 in ((1, 60), (2, 30)):
        errs, hs = [], []
        for lvl in range(4):
            nz = nz0 * 2 ** lvl
            out = os.path.join(work, "fem_convergence_p%d_%d.json" % (p, nz))
            assert run("inputs/verification/fem_convergence.prm", out, "--set", "Far field/Degree=%d" % p,
                       "--set", "Far field/Subdivisions=1,1,%d" % nz, "--p-mode", "0,20,1,-30",
                       "--l2-error", "--quiet-traces") == 0
            errs.append(json.load(open(out))["l2_relative_error"])
            hs.append(120.0 / nz)
        orders = [math.log(errs[i] / errs[i + 1], 2) for i in range(3)]
        res["p%d" % p] = {"h_m": hs, "l2_relative_error": errs, "observed_orders": orders}
        if p == 1:
            ok &= 1.8 <= orders[-1] <= 2.3
        else:
            ok &= min(orders[-2:]) >= 2.8
    res["ok"] = bool(ok)
    print(json.dumps(res, indent=1))
    sys.exit(0 if ok else 1)
if kind == "oblique":
    # Geometry per angle: box width pi/k_x (rollers are symmetry planes of the +-theta pair);
    # the packet's envelope half-length hw (amplitude 1e-3) sets the start height; t1: the
    # incident packet has gone through the bottom (+10 %); the box height keeps the reflected
    # P packet (the fastest) inside until t2 = 1.3 t1 nominally.
    rc = 0
    lam, relbw, c = 10.0, 0.2, 5000.0
    for deg in (0, 30, 45, 60):
        th = math.radians(deg)
        k0 = 2 * math.pi / lam
        kx, kz0 = k0 * math.sin(th), k0 * math.cos(th)
        hw = 2 * 2.63 / (relbw * kz0)
        hc = hw + 5
        W = math.pi / kx if kx > 0 else 2.0
        nx = max(1, round(W))
        t1 = 1.1 * (hc + hw) / (c * math.cos(th))
        cf = kz0 * (1 + relbw) / math.hypot(kx, kz0 * (1 + relbw))
        H = math.ceil(1.3 * t1 * c * cf - (hc - hw))
        t2 = (H - (hc - hw) - 2) / (c * cf)
        out = os.path.join(work, "fem_oblique_%d.json" % deg)
        code = run("inputs/verification/fem_oblique.prm", out, "--set", "Far field/Domain min=0,0,%d" % -H,
                   "--set", "Far field/Domain max=%.15g,1,0" % W, "--set", "Far field/Subdivisions=%d,1,%d" % (nx, H),
                   "--set", "End time=%.6g" % (1.02 * t2), "--p-mode", "%g,%g,%g,%.10g" % (deg, lam, relbw, -H + hc),
                   "--energy-every", "5", "--quiet-traces")
        assert code == 0
        sys.stdout.flush()
        rc |= subprocess.run(verify + ["oblique", out, "--t1", str(t1), "--t2", str(t2),
                                       "--tol-rel", "0.1", "--tol-abs", "1e-4"]).returncode
    sys.exit(rc)


def hann(s, P, T):
    return [P * 0.5 * (1 - math.cos(2 * math.pi * x / T)) if 0 < x < T else 0.0 for x in s]


if kind == "layered":
    # Normal incidence from layer 1 (base rock) on layer 2 (Layer 1 of the scene), velocity
    # (and displacement) along +z, both waves in the same fixed axis: incident v_z = -p(t - d/c1)
    # /Z1 (p the Hann pressure on the top), reflected R x, transmitted T x the incident shape.
    # R, T and the arrival times are least-squares amplitudes of the trace against those shapes
    # in each window and the |v|^2-weighted centroid (minus the Hann half-duration).
    import numpy as np
    out = os.path.join(work, "fem_layered.json")
    assert run("inputs/verification/fem_layered.prm", out) == 0
    r = json.load(open(out))
    rho1, E1, rho2, E2, nu, H1, P, Tp = 2600.0, 54.1666667e9, 2000.0, 15e9, 0.25, 30.0, 1e6, 4e-3
    cp = lambda rho, E: math.sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu) * rho))
    c1, c2 = cp(rho1, E1), cp(rho2, E2)
    Z1, Z2 = rho1 * c1, rho2 * c2
    R, T = (Z1 - Z2) / (Z1 + Z2), 2 * Z1 / (Z1 + Z2)
    t = np.array(r["time"]) - 0.5 * r["dt_fem_s"]
    shape = lambda t0: -np.array(hann(t - t0, P, Tp)) / Z1
    rec = {x["name"]: (np.array(x["vz"]), -x["position"][2]) for x in r["receivers"]}
    fit = lambda v, s, w: float(np.sum(v[w] * s[w]) / np.sum(s[w] ** 2))
    centroid = lambda v, w: float(np.sum(t[w] * v[w] ** 2) / np.sum(v[w] ** 2) - Tp / 2)
    res = {"reference": "normal incidence, particle velocity: R = (Z1-Z2)/(Z1+Z2), T = 2 Z1/(Z1+Z2)",
           "Z1": Z1, "Z2": Z2, "c_p1": c1, "c_p2": c2, "R_ref": R, "T_ref": T,
           "steps": r["steps"], "energy_balance_error": r["energy_balance_error"]}
    v, d = rec["top12"]
    t_inc, t_ref, t_mult = d / c1, (2 * H1 - d) / c1, (2 * H1 + d) / c1
    w_inc = t < t_ref - 0.5e-3
    w_ref = (t >= t_ref - 0.5e-3) & (t < t_mult - 0.2e-3)
    a_inc, a_ref = fit(v, shape(t_inc), w_inc), fit(v, shape(t_ref), w_ref)
    res["incident_amplitude_over_exact"] = a_inc
    res["R_measured"] = a_ref / a_inc
    res["R_measured_peak_ratio"] = float(v[w_ref][np.argmax(np.abs(v[w_ref]))] / v[w_inc][np.argmax(np.abs(v[w_inc]))])
    res["reflection_arrival_s"] = [centroid(v, w_ref), t_ref]
    ok = abs(res["R_measured"] / R - 1) <= 0.02 and abs(a_inc - 1) <= 0.02
    arr = {}
    for name in ("low40", "low60"):
        v, d = rec[name]
        ta = H1 / c1 + (d - H1) / c2
        w = t < ta + Tp + 2e-3
        a = fit(v, shape(ta), w) / a_inc
        tc = centroid(v, w)
        arr[name] = tc
        res[name] = {"T_measured": a, "arrival_s": tc, "arrival_ref_s": ta,
                     "arrival_error_over_travel_time": (tc - ta) / ta}
        ok &= abs(a / T - 1) <= 0.02 and abs(tc - ta) <= 0.01 * ta
    c2m = (rec["low60"][1] - rec["low40"][1]) / (arr["low60"] - arr["low40"])
    res["c_p2_measured"] = c2m
    ok &= abs(c2m / c2 - 1) <= 0.01
    res["tolerance"] = {"R, T, incident amplitude": 0.02, "arrival": "1 % of the travel time",
                        "c_p2": 0.01}
    res["ok"] = bool(ok)
    print(json.dumps(res, indent=1))
    sys.exit(0 if ok else 1)
if kind == "rayleigh":
    # FemConfig::rayleigh_alpha/beta (fem/fem_parameters.cc) against the standard pair, then
    # the energy of --p-mode packets: per plane-wave component E_k exp(-(alpha + beta w_k^2) t)
    # = exp(-2 xi(w_k) w_k t), E_k ~ A_k^2 k^4 (the tool prints k and A_k).
    import numpy as np
    xi0, f1, f2, rho, E, nu = 0.05, 125.0, 500.0, 2600.0, 54.1666667e9, 0.25
    c = math.sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu) * rho))
    w1, w2 = 2 * math.pi * f1, 2 * math.pi * f2
    alpha, beta = 2 * xi0 * w1 * w2 / (w1 + w2), 2 * xi0 / (w1 + w2)
    xi = lambda w: alpha / (2 * w) + beta * w / 2
    res = {"reference": "alpha = 2 xi w1 w2/(w1+w2), beta = 2 xi/(w1+w2); E(t) = sum_k E_k exp(-2 xi(w_k) w_k t)",
           "alpha_1_over_s": alpha, "beta_s": beta, "xi_at_f1_f2": [xi(w1), xi(w2)], "packets": []}
    ok = abs(xi(w1) - xi0) < 1e-12 and abs(xi(w2) - xi0) < 1e-12
    def packet(lam, out, share=1.0, *sets):
        """A P packet of wavelength lam: the run, its energy history e(t), the reference decay of
        its spectrum with beta scaled by `share`, and both effective ratios at its centre."""
        assert run("inputs/verification/fem_rayleigh.prm", out, "--p-mode", "0,%g,0.2,-170" % lam,
                   "--energy-every", "5", "--quiet-traces", *sets) == 0
        r = json.load(open(out))
        k, A = np.array(r["p_mode"]["k"]), np.array(r["p_mode"]["w"])
        Ek = A ** 2 * k ** 4
        h = r["energy_history"]
        t = np.array(h["time"])
        e = np.array(h["mechanical"]) / r["initial_energy"]
        wk = c * np.abs(k)
        ref = np.array([np.sum(Ek * np.exp(-(alpha + share * beta * wk ** 2) * s)) / np.sum(Ek)
                        for s in t])
        w0 = 2 * math.pi * c / lam
        # effective ratio at the packet's centre frequency: slope of ln E over the run
        xi_meas = -np.polyfit(t, np.log(e), 1)[0] / (2 * w0)
        xi_ref = -np.polyfit(t, np.log(ref), 1)[0] / (2 * w0)
        return r, e, ref, w0, xi_meas, xi_ref

    for lam in (40.0, 20.0, 10.0):
        r, e, ref, w0, xi_meas, xi_ref = packet(lam, os.path.join(work, "fem_rayleigh_%g.json" % lam))
        good = abs(xi_meas / xi_ref - 1) <= 0.05 and abs(xi_meas / xi(w0) - 1) <= 0.05 and \
            r["energy_balance_error"] <= 1e-10
        ok &= good
        res["packets"].append({"f0_Hz": c / lam, "xi_curve_at_f0": xi(w0), "xi_ref_spectrum": float(xi_ref),
                               "xi_measured": float(xi_meas), "rel_error_vs_spectrum": float(xi_meas / xi_ref - 1),
                               "rel_error_vs_narrow_band": float(xi_meas / xi(w0) - 1),
                               "energy_end_over_initial": [float(e[-1]), float(ref[-1])],
                               "energy_balance_error": r["energy_balance_error"], "steps": r["steps"],
                               "ok": bool(good)})
    # Stiffness part = mu only: beta K_mu damps a P wave by 2 mu / (lambda + 2 mu) of beta K.
    lam_, mu_ = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    share = 2 * mu_ / (lam_ + 2 * mu_)
    r, e, ref, w0, xi_meas, xi_ref = packet(20.0, os.path.join(work, "fem_rayleigh_mu_only.json"),
                                            share, "--set", "Far field/Damping/Stiffness part=mu only")
    xi_mu = alpha / (2 * w0) + share * beta * w0 / 2
    good = abs(xi_meas / xi_ref - 1) <= 0.05 and abs(xi_meas / xi_mu - 1) <= 0.05 and \
        r["energy_balance_error"] <= 1e-10
    ok &= good
    res["mu_only"] = {"f0_Hz": c / 20.0, "share_of_beta": share, "xi_curve_at_f0": xi_mu,
                      "xi_ref_spectrum": float(xi_ref), "xi_measured": float(xi_meas),
                      "rel_error_vs_spectrum": float(xi_meas / xi_ref - 1),
                      "energy_balance_error": r["energy_balance_error"], "ok": bool(good)}
    res["tolerance"] = {"xi": 0.05, "energy_balance": 1e-10}
    res["ok"] = bool(ok)
    print(json.dumps(res, indent=1))
    sys.exit(0 if ok else 1)
if kind == "gmsh":
    # fem_gmsh.msh (inputs/verification/fem_gmsh_mesh.py) read with Mesh = gmsh, against the
    # same box from Mesh = box; one fixed step so that both runs step alike (the computed
    # critical step depends on the dof numbering at 1e-10).
    import numpy as np
    scene = "inputs/verification/fem_gmsh.prm"
    common = ["--p-mode", "0,8,1,-7", "--set", "Far field/Time step/Time step=4.5e-5"]
    box = ["--set", "Far field/Mesh=box", "--set", "Far field/Domain min=0,0,-20",
           "--set", "Far field/Domain max=4,4,0", "--set", "Far field/Subdivisions=4,4,20",
           "--set", "Far field/Boundaries/zmin=absorbing", "--set", "Far field/Boundaries/zmax=free"]
    sides = lambda bt: sum((["--set", "Far field/Boundaries/%s=%s" % (s, bt)] for s in ("xmin", "xmax", "ymin", "ymax")), [])
    layer = ["--set", "Far field/Layer 1/Enabled=true", "--set", "Far field/Layer 1/Density=2000",
             "--set", "Far field/Layer 1/Young's modulus=18e9"]
    cases = {"free sides": ([], box + sides("free")),
             "fixed sides (Fixed ids = 2)": (["--set", "Far field/Boundaries/Fixed ids=2"], box + sides("fixed")),
             "zoned: Layer 1 on material id 2 vs z in [-20, -10)":
                 (layer + ["--set", "Far field/Layer 1/Material id=2"],
                  box + sides("free") + layer + ["--set", "Far field/Layer 1/Bottom=-20", "--set", "Far field/Layer 1/Top=-10"])}
    res = {"cases": {}}
    ok = True
    runs = {}
    for i, (label, (g_args, b_args)) in enumerate(cases.items()):
        outs = [os.path.join(work, "fem_gmsh_%d_%s.json" % (i, m)) for m in ("gmsh", "box")]
        assert run(scene, outs[0], *common, *g_args) == 0
        assert run(scene, outs[1], *common, *b_args) == 0
        a, b = (json.load(open(o)) for o in outs)
        runs[label] = a
        worst = 0.0
        for x, y in zip(a["receivers"], b["receivers"]):
            scale = max(abs(v) for c in ("vx", "vy", "vz") for v in y[c]) or 1.0
            for c in ("vx", "vy", "vz"):
                worst = max(worst, max(abs(p - q) for p, q in zip(x[c], y[c])) / scale)
        good = worst <= 1e-8 and a["n_fem_dofs"] == b["n_fem_dofs"] and a["steps"] == b["steps"]
        # the ids and the zone must act: these runs differ from the free-sided one
        change = 0.0
        if runs.get("free sides") is not None and label != "free sides":
            f = runs["free sides"]
            change = max(max(abs(p - q) for p, q in zip(x["vz"], y["vz"])) /
                         max(abs(v) for v in y["vz"]) for x, y in zip(a["receivers"], f["receivers"]))
            good &= change >= 1e-2
        ok &= good
        res["cases"][label] = {"n_fem_dofs": [a["n_fem_dofs"], b["n_fem_dofs"]],
                               "max_trace_difference_over_peak": worst,
                               "max_vz_change_from_free_sides_over_peak": change, "ok": bool(good)}
    # The free-sided run (Poisson's ratio 0) against the exact plane packet at the receivers.
    a = runs["free sides"]
    c = 5000.0
    k, A = np.array(a["p_mode"]["k"]), np.array(a["p_mode"]["w"])
    t = np.array(a["time"]) - 0.5 * a["dt_fem_s"]
    for rcv in a["receivers"]:
        z = rcv["position"][2]
        vz = np.array(rcv["vz"])
        ph = np.outer(t, c * k) + (z + 7.0) * k
        vref = np.cos(ph) @ (-A * k * c * k)
        l2 = float(np.sqrt(np.sum((vz - vref) ** 2) / np.sum(vref ** 2)))
        lateral = float(max(np.max(np.abs(rcv["vx"])), np.max(np.abs(rcv["vy"]))) / np.max(np.abs(vref)))
        res["plane_wave_" + rcv["name"]] = {"l2_misfit_vs_exact": l2, "peak_ratio": float(np.max(np.abs(vz)) / np.max(np.abs(vref))),
                                            "max_lateral_over_peak": lateral}
        ok &= l2 <= 0.05 and lateral <= 1e-10
    res["tolerance"] = {"gmsh vs box traces": 1e-8, "plane wave L2": 0.05}
    res["ok"] = bool(ok)
    print(json.dumps(res, indent=1))
    sys.exit(0 if ok else 1)
sys.exit("unknown kind " + kind)
