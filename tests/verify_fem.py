#!/usr/bin/python3
"""Far-field (FEM) verification through the standalone driver blastfield-fem-check, against the
references coded in fem/tools/fem_verify.py (Sharpe closed form, plane-wave dashpot, Pekeris).
usage: verify_fem.py FEM_CHECK SOURCE_DIR WORK_DIR
       {selfcheck|sharpe|absorbing|cfl|lamb|mpi|newmark|geostatic|convergence|lysmer|oblique}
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
    a, b = os.path.join(work, "fem_np1.json"), os.path.join(work, "fem_np2.json")
    assert run("inputs/verification/fem_sharpe.prm", a) == 0
    assert run("inputs/verification/fem_sharpe.prm", b, ranks=2) == 0
    ra, rb = json.load(open(a)), json.load(open(b))
    worst = 0.0
    for x, y in zip(ra["receivers"], rb["receivers"]):
        scale = max(abs(v) for c in ("vx", "vy", "vz") for v in x[c]) or 1.0
        for c in ("vx", "vy", "vz"):
            worst = max(worst, max(abs(p - q) for p, q in zip(x[c], y[c])) / scale)
    print("max |v(np=2) - v(np=1)| / PPV = %.3e" % worst)
    sys.exit(0 if worst <= 1e-10 else 1)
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
sys.exit("unknown kind " + kind)
