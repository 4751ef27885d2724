#!/usr/bin/python3
"""Verification of the coupled DEM - far-field scheme (issue 9), through the real command line.

usage: verify_coupled.py BIN SOURCE WORK MODE
  p_wave     inputs/verification/coupled_p_wave.prm: a plane P pulse (15 m wavelength, 15 coarse
             blocks) crosses the interface from the blocks into the far field, at m = 1 (the
             automatic steps) and at m = 10 DEM substeps per far-field step. Reference: the exact
             plane wave v_z = -p(t - |z|/c_p)/(rho c_p). Checks: energy reflected back into the
             blocks (receiver dem20: the reflected pulse against the incident one, both in the
             blocks) < 1%; the transmitted peak at 20 m below the interface within 2% and its
             arrival within 2% of the travel time; the ledger to 1e-12 at m = 1 (one leapfrog
             of the whole system) and at m = 10, where the subcycling term (what the multi-rate
             scheme removed, O(dt^2)) is booked and below 2e-3 of the work put in.
             The tie's stiffness (block centre to face, 2 x a joint's) is the choice that lets
             the pulse cross: half of it (a joint's) and twice it reflect more.
  rest       the default scene without its charge, under gravity, 100 far-field steps, without
             and with its refinement: the geostatic state is the same on both sides of the
             interface, and blocks next to a level change are in equilibrium too (their lp
             points carry each face's resultant and moment of the linear stress), so every
             receiver (in the blocks and in the far field) stays below 1e-9 m/s.
  stability  coupled_p_wave with the far-field step at 0.9 and 1.1 x its critical step with the
             ties (Lanczos on K + 2 G^T k G): 0.9 completes (exit 0), 1.1 stops unstable (exit 3,
             the message names the parameter to change); check warns at 1.1.
  energy     coupled_p_wave without damping for 10^4 far-field steps (0.92 s: the pulse crosses
             the interface, is absorbed at the bottom, the rest rings in the blocks), at m = 1
             and at m = 10 (10^5 DEM substeps), against the pure DEM on the same load (the
             column continued in blocks to the same bottom): the ledger's error at m = 1 and
             m = 10 round-off like the pure DEM's (< 1e-12), not growing; at m = 10 the
             subcycling term below 2e-3 and constant over the last 9000 steps (made where the
             pulse crosses, O(dt^2), not accumulated).
  energy_long  the same at m = 1 and m = 10 for 10^5 far-field steps (slow tier): no growth.
  breaking   inputs/verification/coupled_breaking.prm (2 kg of the paper's explosive at 4 m depth,
             the paper's rock with a 1 MPa tensile strength), coupled against the pure DEM of the
             same scene in a 48 x 48 x 24 m box of blocks: the same breakage (broken lp points and
             breakage energy within 5%: it all lies inside the DEM box, out to 4.3 m), PPV
             within 10% along the block axis x at 6.5 m (in the coupled scene's blocks), 8.5 m
             (just beyond its interface), 10.5, 14.5 and 18.5 m (its far field), at the centres
             of the pure DEM's blocks, both low-passed alike at 500 Hz; unfiltered reported.
  breaking_isotropic  the same two runs in the isotropic rock (Rock/Elasticity = isotropic), so
             that the blocks and the far field are the same continuum, with the far field damped
             as the joints damp (Rayleigh beta = 2 xi L / c_s, the long-wave viscosity of the
             joints' dashpots): breakage within 5%, PPV at all five receivers (6 to 18 m) within
             10% after both are low-passed alike at 500 Hz; unfiltered reported.
  split      the breaking scene with self-splitting (level 3) for 1.2 ms: blocks split, the DEM's
             step falls, m is chosen again (more substeps than the 7 at the start), every window
             still ends on the far field's clock (simulated time = far-field steps x dt_F, to the
             10 digits of summary.json), the splits keep off the tied blocks (the run completes),
             the ledger stays below 2e-3.
  equivalence  elastic equivalence (issue 9, test 4): the Sharpe scene (its sphere of 4032
             blocks, the 100 MPa Hann pressure, unbreakable joints, nu = 0) run three ways: coupled
             (coupled_sharpe.prm), as the far field alone (fem_sphere_cavity.prm: the sphere of
             the cavity's volume as the hole of a shell mesh) and as the pure DEM (the whole 36 m
             domain in blocks, viscous sides). PPV (peak radial velocity, low-passed at 500 Hz as
             in `sharpe`) along the block axis at 12, 25 and 50 cavity radii within 5% of each
             other, compared where the pure DEM samples them: at the centres of its 1 m blocks
             (a block records its rigid motion; coupled_equivalence.stations). The Sharpe
             scene's own receivers, the diagonals and the unfiltered PPV are reported; the
             runs last 10^4 DEM steps (issue 9 test 3): the coupled ledger, at m = 19 and at m = 1
             (the far field at the DEM's step), against the pure DEM's at the same DEM step and
             the same instants: the same to 1% of its largest imbalance for the first 0.5 ms (the
             wave has not reached the interface), and its largest imbalance no more than 1.01 x
             the pure DEM's (slow).
  sharpe     inputs/verification/coupled_sharpe.prm (issue 9, test 2): a 100 MPa Hann pressure of
             3.3 ms on a cavity of 4032 blocks of 1/32 m (9.9 per radius) in unbreakable rock at
             nu = 0 (where the lattice is the isotropic solid); receivers in the far field at 12,
             25 and 50 radii along the block axis and the diagonals. Reference: Sharpe's closed
             form for the sphere of the cavity's volume, both low-passed alike at 500 Hz (the band
             the 1 m blocks and 2 m cells carry: tools/sharpe_compare.py). Axis: peak within 5%,
             correlation >= 0.99; the diagonals and the unfiltered figures are reported. Issue 9
             test 3 on this scene (m = 19, no damping): the ledger below 1e-9 (the DEM's turning
             blocks; the pure DEM's on the same load is in `equivalence`), the subcycling term
             below 2e-3 of the most work the pressure put in.
  sharpe_convergence  the same scene with the cavity built from blocks of 1/4 (the 0.5 m cube of
             8 blocks), 1/8, 1/16 and 1/32 m: the cavity of blocks drives the far field harder
             than Sharpe's sphere by about h / (2a) (h the wall blocks, a the sphere's radius), so
             the error at 50 radii on the axis falls with h and stays within 5 points of h / (2a).
             The 1/32 m cavity in a box of 0.5 m blocks: every receiver (axis and diagonals)
             within 5% of Sharpe, correlation >= 0.99. nu = 0.25 with the lattice and with
             Rock/Elasticity = isotropic is reported (slow).
  mpi        issue 9 test 7. coupled_p_wave and the Sharpe scene on 2 ranks: the receivers of
             1 rank to 1e-10 relative (the DEM's and the far field's partitions differ; the
             exchange gathers every tie point). The breaking scene: the same breakage (lp points,
             energy to 1e-10), PPV and waveforms to 1e-10 (the joints' thresholds amplify any
             last-bit difference: both parts are bitwise rank-invariant, the far field through
             exact sums). The default scene's first 30 ms (46.9 kg, 1.4 M DoFs, breakage up to the
             interface): bitwise the same receivers and broken lp points. Its graded mesh used to
             give cells of one size Jacobians a few ulps apart, which MatrixFree merged into
             the geometry of whichever cell it met first: its receivers parted from 13 ms.
"""
import json, math, os, re, subprocess, sys

import h5py
import numpy as np

os.environ.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
                  OMPI_MCA_rmaps_base_oversubscribe="1")
binary, source, work, mode = sys.argv[1:5]
P_WAVE = os.path.join(source, "inputs/verification/coupled_p_wave.prm")
SHARPE = os.path.join(source, "inputs/verification/coupled_sharpe.prm")
ok = True


def run(scene, out, *sets, ranks=1, expect=0):
    cmd = [binary, "run", scene, "--output", out, "--set", "Output/Progress interval=0"]
    for s in sets:
        cmd += ["--set", s]
    if ranks > 1:
        cmd = ["mpirun", "-np", str(ranks), "--bind-to", "none"] + cmd
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if p.returncode != expect:
        print(p.stdout[-3000:])
        raise SystemExit("%s exited with %d, expected %d" % (scene, p.returncode, expect))
    return p.stdout


def receivers(out):
    with h5py.File(os.path.join(out, "receivers.h5")) as f:
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["/names"][:]]
        return f["/time"][:], names, f["/positions"][:], f["/velocity"][:]


def peak_speeds(outs, hz):
    """{(out, receiver): peak |v|}, each component low-passed at hz first (None: unfiltered)."""
    sys.path.insert(0, os.path.join(source, "tools"))
    from sharpe_compare import low_pass
    peak = {}
    for x in outs:
        t, names, _, v = receivers(x)
        for k, n in enumerate(names):
            vk = (np.stack([low_pass(v[k][:, i], t[1] - t[0], hz) for i in range(3)], axis=1)
                  if hz else v[k])
            peak[x, n] = float(np.max(np.linalg.norm(vk, axis=1)))
    return peak


# The breaking scene as a pure DEM: a 48 x 48 x 24 m box of 1 m blocks around the charge.
PURE_DEM_BOX = ["Model=dem", "Blocks/Domain min=-24,-24,-24", "Blocks/Domain max=24,24,0",
                "Blocks/Subdivisions=48,48,24"]


def compare_breaking(c, d):
    """The breaking scene coupled (c) against the pure DEM (d): breakage within 5%, PPV at the
    five receivers within 10% after both are low-passed alike at 500 Hz (the band the 1 m blocks
    carry, as in `sharpe`; the unfiltered figures reported). Returns the coupled summary."""
    sc, sd = (json.load(open(os.path.join(x, "summary.json"))) for x in (c, d))
    rel = sc["n_broken_lp_points"] / sd["n_broken_lp_points"] - 1
    check("breakage: n_broken_lp_points, coupled / pure DEM - 1", rel, "|.| < 5%", abs(rel) < 0.05)
    rel = sc["energy"]["breakage_J"] / sd["energy"]["breakage_J"] - 1
    check("breakage energy, coupled / pure DEM - 1", rel, "|.| < 5%", abs(rel) < 0.05)
    for hz in (500, None):
        peak = peak_speeds((c, d), hz)
        for n in ("x6.5", "x8.5", "x10.5", "x14.5", "x18.5"):
            rel = peak[c, n] / peak[d, n] - 1
            check("PPV at %s, %s, coupled / pure DEM - 1" % (n, "500 Hz" if hz else "unfiltered (reported)"),
                  rel, "|.| < 10%" if hz else "-", abs(rel) < 0.10 or not hz)
    print("wall seconds: coupled %.1f (%d blocks, %d DoFs), pure DEM %.1f (%d blocks)"
          % (sc["wall_seconds"], sc["n_blocks"], sc["n_fem_dofs"], sd["wall_seconds"], sd["n_blocks"]))
    return sc


def check(name, value, limit, good):
    global ok
    ok &= bool(good)
    print("%-58s %-12.4g (%s) %s" % (name, value, limit, "ok" if good else "FAILED"))


def reflected(out, d=20.5, cp=3000.0):
    # dem20 at 20.5 m depth: the incident pulse passes by 8.5 ms; what comes back from the
    # interface (at 40 m) arrives from 19.8 ms, before the free top sends the pulse back.
    t, names, pos, v = receivers(out)
    vz = v[names.index("dem20"), :, 2]
    inc = t < (d + 15 + 3) / cp
    ref = (t > (2 * 40 - d - 3) / cp) & (t < (2 * 40 - d + 15 + 3) / cp)
    return np.sum(vz[ref] ** 2) / np.sum(vz[inc] ** 2)


def ledger_columns(out, *names):
    lines = open(os.path.join(out, "energy.csv")).read().splitlines()
    head = next(l for l in lines if l.startswith("time_s")).split(",")
    rows = np.array([[float(x) for x in l.split(",")] for l in lines if l[:1].isdigit()])
    return tuple(rows[:, head.index(n)] for n in names)


def check_subcycling(label, s, out):
    """The multi-rate scheme's own term of the ledger, as a fraction of the most work the loads
    had put in: 0 to round-off at m = 1 (one leapfrog), below 2e-3 at m > 1 (positive: it
    removed energy)."""
    sub, ext = ledger_columns(out, "subcycling_J", "external_J")
    f = sub[-1] / np.max(np.abs(ext))
    if s["dem_substeps_per_fem_step"] == 1:
        check("%s: subcycling / energy put in" % label, f, "|.| < 1e-12", abs(f) < 1e-12)
    else:
        check("%s: subcycling / energy put in" % label, f, "|.| < 2e-3", abs(f) < 2e-3)
    return f


if mode == "p_wave":
    rho, cp, P, T = 2400.0, 3000.0, 1e6, 0.005
    for label, sets in [("m = 1", []), ("m = 10", ["Time step/Time step=9.3e-6"])]:
        out = os.path.join(work, "coupled_p_wave_" + label.replace(" = ", ""))
        run(P_WAVE, out, *sets)
        s = json.load(open(os.path.join(out, "summary.json")))
        t, names, pos, v = receivers(out)
        vz = {n: v[i, :, 2] for i, n in enumerate(names)}
        r = reflected(out)
        check("%s: energy reflected at the interface" % label, r, "< 1%", r < 0.01)
        if label == "m = 1":
            r1 = r
        z = -60.0
        exact = -np.where((t + z / cp > 0) & (t + z / cp < T),
                          P * 0.5 * (1 - np.cos(2 * np.pi * (t + z / cp) / T)), 0) / (rho * cp)
        k, ke = np.argmax(np.abs(vz["fem60"])), np.argmax(np.abs(exact))
        peak = vz["fem60"][k] / exact[ke] - 1
        check("%s: transmitted peak at 20 m below the interface" % label, peak, "|.| < 2%",
              abs(peak) < 0.02)
        arrival = (t[k] - t[ke]) / t[ke]
        check("%s: its arrival against the travel time" % label, arrival, "|.| < 2%", abs(arrival) < 0.02)
        check("%s: substeps (%d) and energy ledger error" % (label, s["dem_substeps_per_fem_step"]),
              s["energy_balance_error"], "< 1e-12", s["energy_balance_error"] < 1e-12)
        check_subcycling(label, s, out)
    for factor in (0.5, 2):
        out = os.path.join(work, "coupled_p_wave_tie%g" % factor)
        run(P_WAVE, out, "Interface/Stiffness factor=%g" % factor)
        r = reflected(out)
        check("tie stiffness x %g: reflected energy, more than x 1 (%.2g)" % (factor, r1), r,
              "> 5 x", r > 5 * r1)

elif mode == "rest":
    out = os.path.join(work, "coupled_rest")
    stations = os.path.join(work, "coupled_rest.stations")
    with open(stations, "w") as f:
        f.write("in_blocks 0.6 0.6 -7.5\nnear_interface -7.9 0.3 -5\nbelow 0.3 0.3 -10.2\n"
                "side 9 0.2 -5\nsurface 30 0 0\n")
    run(os.path.join(source, "inputs/default.prm"), out, "Charge/Enabled=false",
        "Refinement/Shape=none",
        "End time=0.009", "Output/Stations file=" + stations, "Output/Write snapshots=false",
        "Far field/Domain min=-24,-24,-24", "Far field/Domain max=40,24,0")
    t, names, pos, v = receivers(out)
    vmax = float(np.max(np.linalg.norm(v, axis=2)))
    check("coupled scene at rest under gravity: max |v| at 5 receivers", vmax, "< 1e-9 m/s", vmax < 1e-9)
    # The same with the default scene's refinement (two levels around the column): blocks at
    # the level changes are in equilibrium too (the geostatic lp forces carry each face's moment).
    out = os.path.join(work, "coupled_rest_refined")
    run(os.path.join(source, "inputs/default.prm"), out, "Charge/Enabled=false",
        "End time=0.009", "Output/Stations file=" + stations, "Output/Write snapshots=false",
        "Far field/Domain min=-24,-24,-24", "Far field/Domain max=40,24,0")
    t, names, pos, v = receivers(out)
    vmax = float(np.max(np.linalg.norm(v, axis=2)))
    check("refined coupled scene at rest under gravity: max |v| at 5 receivers", vmax, "< 1e-9 m/s",
          vmax < 1e-9)

elif mode == "stability":
    probe = run(P_WAVE, os.path.join(work, "coupled_stability_probe"), "End time=1e-4")
    s = json.load(open(os.path.join(work, "coupled_stability_probe", "summary.json")))
    crit = s["dt_fem_critical_s"]
    run(P_WAVE, os.path.join(work, "coupled_stable"), "Far field/Time step/Time step=%.9g" % (0.9 * crit))
    print("0.9 x critical (%.4g s): completed" % (0.9 * crit))
    msg = run(P_WAVE, os.path.join(work, "coupled_unstable"),
              "Far field/Time step/Time step=%.9g" % (1.1 * crit), "End time=0.1", expect=3)
    named = "Far field/Time step" in msg
    check("1.1 x critical: exit 3, the message names 'Far field/Time step'", 1.1, "x critical", named)
    c = subprocess.run([binary, "check", P_WAVE, "--set", "Far field/Time step/Time step=%.9g" % (1.1 * crit)],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    check("check warns at 1.1 x critical", c.returncode, "exit 0 and a warning",
          c.returncode == 0 and "warning" in c.stdout and "critical" in c.stdout)

elif mode in ("energy", "energy_long"):
    def ledger(out):
        return ledger_columns(out, "time_s", "balance_error", "subcycling_J")
    steps = 100000 if mode == "energy_long" else 10000
    end = "End time=%.9g" % (steps * 9.2058369e-05)
    cases = [("m = 1", [])] + ([] if mode == "energy_long" else
                               [("m = 10", ["Time step/Time step=9.3e-6"])])
    if mode == "energy_long":  # 10^6 DEM substeps
        cases.append(("m = 10", ["Time step/Time step=9.3e-6"]))
    for label, sets in cases:
        out = os.path.join(work, "coupled_energy_%s_%d" % (label.replace(" = ", ""), steps))
        run(P_WAVE, out, end, "Output/Energy interval=0.005", *sets)
        t, err, sub = ledger(out)
        late = err[t > 0.1 * t[-1]]
        growth = late.max() - late[0]
        check("%s, %d far-field steps: ledger error" % (label, steps), err.max(), "< 1e-12",
              err.max() < 1e-12)
        # No growth beyond round-off, which walks as eps sqrt(steps): 3e-14 after 10^5 steps.
        check("%s: its growth over the last 90%% of the run" % label, growth,
              "<= 1e-3 x its size + 1e-13", growth <= 1e-3 * late[0] + 1e-13)
        s = json.load(open(os.path.join(out, "summary.json")))
        f = check_subcycling(label, s, out)
        # What the scheme removes is made while the pulse crosses (O(dt^2)), not accumulated.
        late_sub = sub[t > 0.1 * t[-1]]
        grown = (late_sub.max() - late_sub.min()) / abs(s["energy"]["external_J"])
        check("%s: the subcycling term's change over the last 90%%" % label, grown,
              "<= 1e-3 x its size + 1e-13", grown <= 1e-3 * abs(f) + 1e-13)
    if mode == "energy":
        out = os.path.join(work, "coupled_energy_pure_dem")
        run(P_WAVE, out, end, "Output/Energy interval=0.005", "Model=dem",
            "Blocks/Domain min=0,0,-150", "Blocks/Subdivisions=1,1,150", "Boundaries/zmin=viscous",
            "Output/Stations file=")
        t, err, _ = ledger(out)
        check("pure DEM on the same load, 10^4 steps: ledger error", err.max(), "(reference)", True)

elif mode == "breaking":
    scene = os.path.join(source, "inputs/verification/coupled_breaking.prm")
    c, d = os.path.join(work, "coupled_breaking"), os.path.join(work, "coupled_breaking_pure_dem")
    run(scene, c)
    run(scene, d, *PURE_DEM_BOX)
    sc = compare_breaking(c, d)
    # What the far field carries (summary.json): c_s p / (5 h) in its 2 m and its 1 m cells.
    cs = math.sqrt(18e9 / (2 * 1.25) / 2400.0)
    for k, h in ((0, 2.0), (1, 1.0)):
        rel = sc["fem_carried_frequency_hz"][k] / (cs * 2 / (5 * h)) - 1
        check("carried frequency in the %g m cells / c_s p / (5 h) - 1" % h, rel, "|.| < 1%",
              abs(rel) < 0.01)

elif mode == "breaking_isotropic":
    # The same scene in the isotropic rock (Rock/Elasticity = isotropic), where the blocks and
    # the far field are the same continuum, so that what is compared beyond the interface is the
    # coupling and not the lattice's directivity. The far field is damped as the joints damp:
    # a joint's dashpots c = 2 xi sqrt(k_n m_eff) act alike on its normal and shear motion, which
    # at long waves is the viscous stress 2 mu_v deps/dt with mu_v = 2 c L / A (docs/theory/
    # coupling.md); with k_n = 2 mu A / (4 L) and m_eff = rho L^3 / 2 that is mu_v = beta mu with
    # beta = 2 xi L / c_s. The far field's Rayleigh damping takes that beta (its alpha ~ 0).
    scene = os.path.join(source, "inputs/verification/coupled_breaking.prm")
    c = os.path.join(work, "coupled_breaking_isotropic")
    d = os.path.join(work, "coupled_breaking_isotropic_pure_dem")
    rho, E, nu, xi, L = 2400.0, 18e9, 0.25, 0.05, 1.0  # coupled_breaking.prm: 1 m coarse blocks
    beta = 2 * xi * L / math.sqrt(E / (2 * (1 + nu)) / rho)
    f1 = 1e-6
    f2 = 2 * xi / beta / (2 * math.pi) - f1  # Rayleigh: beta = 2 xi / (w1 + w2)
    iso = ["Rock/Elasticity=isotropic"]
    # `check` notes the undamped far field and proposes this beta: the same figure.
    cmd = [binary, "check", scene, "--set", iso[0]]
    text = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True).stdout
    m = re.search(r"joints damp.*beta = ([0-9.eE+-]+) s", text)
    noted = float(m.group(1)) if m else float("nan")
    check("check's note: the joints' beta / 2 xi L / c_s - 1", noted / beta - 1, "|.| < 1e-3",
          abs(noted / beta - 1) < 1e-3)
    run(scene, c, *iso, "Far field/Damping/Damping ratio=%g" % xi,
        "Far field/Damping/Frequency 1=%g" % f1, "Far field/Damping/Frequency 2=%.6g" % f2)
    run(scene, d, *iso, *PURE_DEM_BOX)
    print("far-field damping: beta = 2 xi L / c_s = %.4g s (Frequency 2 = %.4g Hz)" % (beta, f2))
    compare_breaking(c, d)

elif mode == "split":
    out = os.path.join(work, "coupled_split")
    run(os.path.join(source, "inputs/verification/coupled_breaking.prm"), out,
        # refined to 0.25 m only, so that splitting to level 3 lowers the DEM's step
        "Refinement/Radii=2,1", "Self splitting/Enabled=true", "Self splitting/Maximum level=3",
        "End time=0.0012")
    s = json.load(open(os.path.join(out, "summary.json")))
    check("blocks split (%d splits, %d blocks)" % (s["n_block_splits"], s["n_blocks"]),
          s["n_block_splits"], "> 0", s["n_block_splits"] > 0 and s["status"] == "completed")
    check("substeps chosen again (from 7)", s["dem_substeps_per_fem_step"], "> 7",
          s["dem_substeps_per_fem_step"] > 7)
    clock = abs(s["simulated_time_s"] - s["steps"] * s["dt_fem_s"]) / s["simulated_time_s"]
    # (summary.json holds 10 digits)
    check("windows on the far field's clock", clock, "< 1e-9", clock < 1e-9)
    check("ledger", s["energy_balance_error"], "< 2e-3", s["energy_balance_error"] < 2e-3)
    check_subcycling("with splits", s, out)

elif mode == "equivalence":
    sys.path.insert(0, os.path.join(source, "tools"))
    from sharpe_compare import low_pass
    SPHERE = os.path.join(source, "inputs/verification/fem_sphere_cavity.prm")

    def ppv(out, hz):
        t, names, pos, v = receivers(out)
        res = {}
        for n, x, vk in zip(names, pos, v):
            e = (x - 2.0) / np.linalg.norm(x - 2.0)  # radial, from the cavity at (2, 2, 2)
            vr = vk @ e
            res[n] = float(np.max(np.abs(low_pass(vr, t[1] - t[0], hz) if hz else vr)))
        return res

    c, f, d = (os.path.join(work, "equivalence_" + k) for k in ("coupled", "fem", "dem"))
    # The Sharpe scene's receivers and the centres of the pure DEM's blocks that hold them: a
    # block records its rigid motion, for a passing wave its centre's, so the three models are
    # compared at the centres (tested) and at the receivers (reported; the pure DEM's reading
    # there is its block centre's, 0.15 m nearer the cavity at 12 and 25 radii, +2.7% in PPV).
    stations = "Output/Stations file=" + os.path.join(source, "inputs/verification/coupled_equivalence.stations")
    # 10^4 DEM steps (issue 9 test 3); the PPV are in by 12 ms.
    end = "End time=0.04154"
    run(SHARPE, c, stations, end, "Output/Write snapshots=false")
    run(SPHERE, f, stations)
    # The pure DEM on the same load at the coupled run's DEM step, its ledger rows at the same
    # instants (every 19th step, where the coupled run's windows end): the two ledgers are then
    # comparable row by row. (A row one step off moves the largest imbalance by 1%.)
    sc = json.load(open(os.path.join(c, "summary.json")))
    same_step = ["Time step/Time step=%.17g" % sc["dt_dem_s"],
                 "Output/Energy interval=%.17g" % (sc["dt_fem_s"] * (1 + 1e-5))]
    run(SHARPE, d, stations, end, "Output/Write snapshots=false", *same_step, "Model=dem",
        "Blocks/Domain min=-16,-16,-16", "Blocks/Domain max=20,20,20",
        "Blocks/Subdivisions=36,36,36", "Boundaries/zmin=viscous", "Boundaries/zmax=viscous")
    for hz in (500.0, None):
        pc, pf, pd = ppv(c, hz), ppv(f, hz), ppv(d, hz)
        band = "500 Hz" if hz else "unfiltered"
        for n in [p + r + c_ for c_ in ("c", "") for p in ("ax", "dg", "dd") for r in ("12", "25", "50")]:
            # on the axes at the blocks' centres (11, 5 and 3 degrees off the axis line, which
            # runs along block edges; at nu = 0 the lattice is isotropic), low-passed
            tested = n in ("ax12c", "ax25c", "ax50c") and hz
            for other, po in (("far field alone", pf), ("pure DEM", pd)):
                rel = pc[n] / po[n] - 1
                check("%s, %s: PPV coupled / %s - 1" % (n, band, other), rel,
                      "|.| < 5%" if tested else "-", abs(rel) < 0.05 or not tested)
    # Issue 9 test 3: the coupled ledger's error against the pure DEM's on the same load, both
    # without damping over 10^4 DEM steps, at m = 19 and at m = 1 (the far field at the DEM's
    # step, its rows at the pure DEM's instants). Both are the DEM's turning blocks' error
    # (docs/theory/dem.md section 10), not round-off, and the same until the wave reaches the
    # interface; the largest imbalance in J is compared at the same instants.
    c1 = os.path.join(work, "equivalence_coupled_m1")
    run(SHARPE, c1, end, "Output/Write snapshots=false", "Far field/Time step/Time step=%.17g" % sc["dt_dem_s"],
        same_step[1])

    def imbalance(out):
        cols = ledger_columns(out, "time_s", "kinetic_J", "elastic_J", "interface_J", "damping_J",
                              "friction_J", "breakage_J", "boundary_J", "subcycling_J", "splitting_J",
                              "external_J")
        total = sum(cols[1:-1]) - cols[-1]
        return cols[0], total - total[0]

    td, ed = imbalance(d)
    sd = json.load(open(os.path.join(d, "summary.json")))
    for out in (c, c1):
        s = json.load(open(os.path.join(out, "summary.json")))
        m = s["dem_substeps_per_fem_step"]
        tc, ec = imbalance(out)
        rows = [int(np.argmin(np.abs(td - t))) for t in tc]
        same = max(abs(td[r] - t) for r, t in zip(rows, tc)) < 0.01 * sc["dt_dem_s"]
        check("m = %d: ledger rows at the pure DEM's instants (%d rows)" % (m, len(tc)), len(tc),
              "all", same)
        if not same:
            continue
        early = tc < 0.5e-3  # before the wave reaches the interface, 1.7 m from the cavity
        gap = np.max(np.abs(ec[early] - ed[rows][early])) / np.max(np.abs(ed))
        check("m = %d: imbalance - pure DEM's, first 0.5 ms (of its largest)" % m, gap, "< 1e-2", gap < 1e-2)
        ratio = np.max(np.abs(ec)) / np.max(np.abs(ed[rows]))
        check("m = %d: largest imbalance / pure DEM's (%.4g J)" % (m, np.max(np.abs(ed[rows]))), ratio,
              "<= 1.01", ratio <= 1.01)
        check("m = %d: ledger error (relative) / pure DEM's (%.4g)" % (m, sd["energy_balance_error"]),
              s["energy_balance_error"] / sd["energy_balance_error"], "-", True)
        check_subcycling("m = %d" % m, s, out)
        # No growth once the pulse has passed (the error is made while it loads the cavity's
        # turning blocks): the last 30 ms against the largest imbalance. 10^5 steps:
        # docs/theory/coupling.md section 7.
        growth = abs(ec[-1] - ec[int(np.argmin(np.abs(tc - 0.01)))]) / np.max(np.abs(ec))
        check("m = %d: imbalance's change from 10 ms to the end (of its largest)" % m, growth,
              "< 1e-2", growth < 1e-2)

elif mode in ("sharpe", "sharpe_convergence"):
    sys.path.insert(0, os.path.join(source, "tools"))
    from sharpe_compare import compare

    def sharpe(out, tested, case=""):
        results = {}
        for hz in (500.0, None):
            res = results[hz] = compare(out, hz)
            band = "500 Hz" if hz else "unfiltered"
            for r in res["receivers"]:
                axis = r["name"].startswith("ax") and hz and tested
                name = "%s%s %.0f a, %s" % (case, r["name"], r["r_over_a"], band)
                check("%s: peak / Sharpe - 1" % name,
                      r["peak_error"], "|.| < 5%" if axis else "-", abs(r["peak_error"]) < 0.05 or not axis)
                check("%s: correlation" % name,
                      r["correlation"], ">= 0.99" if axis else "-", r["correlation"] >= 0.99 or not axis)
        return results[500.0]

    if mode == "sharpe":
        out = os.path.join(work, "coupled_sharpe")
        run(SHARPE, out)
        sharpe(out, True)
        # Issue 9 test 3 on this scene (no damping, nothing breaks; the pure DEM's ledger on the
        # same load is in `equivalence`): the ledger closes at the DEM's own level (its turning
        # blocks, docs/theory/dem.md section 10) with the multi-rate scheme's term booked.
        s = json.load(open(os.path.join(out, "summary.json")))
        check("m = %d: energy ledger error" % s["dem_substeps_per_fem_step"],
              s["energy_balance_error"], "< 1e-9", s["energy_balance_error"] < 1e-9)
        check_subcycling("m = %d" % s["dem_substeps_per_fem_step"], s, out)
    else:
        # wall blocks of 1/4 m (the 8 blocks at the vertex), 1/8, 1/16 and 1/32 m (the scene)
        cavities = [("h1_4", ["Refinement/Radii=1.0,0.5", "Charge/Charge blocks=smallest"]),
                    ("h1_8", ["Refinement/Radii=1.0,0.75,0.55"]),
                    ("h1_16", ["Refinement/Radii=1.0,0.75,0.6,0.45"]),
                    ("h1_32", [])]
        last = None
        for name, sets in cavities:
            out = os.path.join(work, "coupled_sharpe_" + name)
            run(SHARPE, out, *sets)
            res = sharpe(out, False, name + ": ")
            err = next(r["peak_error"] for r in res["receivers"] if r["name"] == "ax50")
            est = res["source_error_estimate"]
            check("%s: ax50 error - h / (2a) = %.3f (low-passed)" % (name, est), err - est,
                  "|.| < 0.05", abs(err - est) < 0.05)
            if last is not None:
                check("%s: ax50 error below the coarser cavity's" % name, err, "< %.3f" % last, err < last)
            last = err
        # The same cavity in a box of 0.5 m blocks (0.5 m cells at the interface): the 1 m
        # blocks' dispersion at 500 Hz (5.5 blocks per P wavelength) gone, every receiver within 5%.
        out = os.path.join(work, "coupled_sharpe_coarse_half")
        run(SHARPE, out, "Blocks/Subdivisions=8,8,8", "Refinement/Radii=0.75,0.6,0.5,0.4")
        for r in compare(out, 500.0)["receivers"]:
            name = "0.5 m blocks: %s %.0f a, 500 Hz" % (r["name"], r["r_over_a"])
            check(name + ": peak / Sharpe - 1", r["peak_error"], "|.| < 5%", abs(r["peak_error"]) < 0.05)
            check(name + ": correlation", r["correlation"], ">= 0.99", r["correlation"] >= 0.99)
        for name, sets in [("nu025_lattice", []), ("nu025_isotropic", ["Rock/Elasticity=isotropic"])]:
            out = os.path.join(work, "coupled_sharpe_" + name)
            run(SHARPE, out, "Rock/Poisson's ratio=0.25", *sets)
            sharpe(out, False, name + ": ")

elif mode == "mpi":
    def same_ledger(label, a, b):
        # energy.csv as text, row for row: both ledgers are summed exactly (io/exact_sum.h).
        rows = [[l for l in open(os.path.join(x, "energy.csv")) if not l.startswith("#")]
                for x in (a, b)]
        differ = sum(p != q for p, q in zip(*rows)) + abs(len(rows[0]) - len(rows[1]))
        check("%s: energy.csv rows that differ, 2 ranks against 1 (of %d)" % (label, len(rows[0])),
              differ, "0: the same text", differ == 0 and len(rows[0]) > 1)
    # the Sharpe scene with the 8-block cube cavity: what is compared is 1 rank against 2
    for scene, sets in [(P_WAVE, []), (SHARPE, ["End time=0.006", "Refinement/Radii=1.0,0.5",
                                                "Charge/Charge blocks=smallest"])]:
        name = os.path.basename(scene)[:-4]
        a, b = os.path.join(work, name + "_np1"), os.path.join(work, name + "_np2")
        run(scene, a, *sets)
        run(scene, b, *sets, ranks=2)
        _, _, _, va = receivers(a)
        _, _, _, vb = receivers(b)
        rel = float(np.max(np.abs(va - vb)) / np.max(np.abs(va)))
        check("%s: 2 ranks against 1, max |dv| / max |v|" % name, rel, "< 1e-10", rel < 1e-10)
        same_ledger(name, a, b)
    # The breaking scene: the same breakage, PPV and waveforms to 1e-10. Joints' thresholds
    # amplify any last-bit difference, so this needs both parts bitwise rank-invariant: the
    # far field's sums are exact (fem/exact_sums.h); before, its coda parted at 8e-6 after 6 ms.
    scene = os.path.join(source, "inputs/verification/coupled_breaking.prm")
    a, b = os.path.join(work, "coupled_breaking_np1"), os.path.join(work, "coupled_breaking_np2")
    run(scene, a)
    run(scene, b, ranks=2)
    sa, sb = (json.load(open(os.path.join(x, "summary.json"))) for x in (a, b))
    check("coupled_breaking: broken lp points, 2 ranks - 1 rank",
          sb["n_broken_lp_points"] - sa["n_broken_lp_points"], "0",
          sb["n_broken_lp_points"] == sa["n_broken_lp_points"])
    rel = abs(sb["energy"]["breakage_J"] / sa["energy"]["breakage_J"] - 1)
    check("coupled_breaking: breakage energy, 2 ranks / 1 rank - 1", rel, "< 1e-10", rel < 1e-10)
    _, names, _, va = receivers(a)
    _, _, _, vb = receivers(b)
    for k, n in enumerate(names):
        pa, pb = (np.max(np.linalg.norm(x[k], axis=1)) for x in (va, vb))
        check("coupled_breaking %s: PPV, 2 ranks / 1 rank - 1" % n, abs(pb / pa - 1), "< 1e-10",
              abs(pb / pa - 1) < 1e-10)
    rel = float(np.max(np.abs(va - vb)) / np.max(np.abs(va)))
    check("coupled_breaking: waveforms, max |dv| / max |v|", rel, "< 1e-10", rel < 1e-10)
    same_ledger("coupled_breaking", a, b)
    # The default scene, bitwise: 1e-10 would not tell, its last-bit differences took 13 ms to
    # reach the receivers and grew to 1e-3 of the peak only by the end (130 ms).
    scene = os.path.join(source, "inputs/default.prm")
    a, b = os.path.join(work, "default_np1"), os.path.join(work, "default_np2")
    sets = ["End time=0.03", "Output/Write snapshots=false"]
    run(scene, a, *sets)
    run(scene, b, *sets, ranks=2)
    sa, sb = (json.load(open(os.path.join(x, "summary.json"))) for x in (a, b))
    check("default (30 ms): broken lp points, 2 ranks - 1 rank",
          sb["n_broken_lp_points"] - sa["n_broken_lp_points"], "0",
          sb["n_broken_lp_points"] == sa["n_broken_lp_points"])
    _, _, _, va = receivers(a)
    _, _, _, vb = receivers(b)
    dv = float(np.max(np.abs(va - vb)))
    check("default (30 ms): waveforms, max |dv| (m/s)", dv, "0: bitwise", dv == 0)
    same_ledger("default (30 ms)", a, b)
    # summary.json `warnings`: check's warnings and notes and the run's own, the same on any
    # number of ranks; the breakage warning exactly when lp points broke at the interface.
    n_at = sa["n_broken_lp_points_at_interface"]
    said = [w for w in sa["warnings"] if w.startswith("warning: ") and "reached the interface" in w]
    check("default (30 ms): breakage warning in summary.json (%d lp points at the interface)" % n_at,
          len(said), "1 iff > 0", len(said) == (1 if n_at > 0 else 0) and
          (n_at == 0 or said[0].startswith("warning: %d lp points" % n_at)))
    check("default (30 ms): warnings, 2 ranks = 1 rank (%d)" % len(sa["warnings"]),
          len(sb["warnings"]), "the same", sa["warnings"] == sb["warnings"])
else:
    raise SystemExit("unknown mode " + mode)
sys.exit(0 if ok else 1)
