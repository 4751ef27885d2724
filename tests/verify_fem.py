#!/usr/bin/python3
"""Far-field (FEM) verification through the standalone driver blastfield-fem-check, against the
references coded in fem/tools/fem_verify.py (Sharpe closed form, plane-wave dashpot, Pekeris).
usage: verify_fem.py FEM_CHECK SOURCE_DIR WORK_DIR {selfcheck|sharpe|absorbing|cfl|lamb|mpi}
  sharpe:    radial velocity at 5a and 10a, peak within 3%, normalised L2 misfit below 5% (p = 2)
  absorbing: plane P wave at normal incidence reflects below 2% of its energy
  cfl:       stable at 0.9 x the computed critical step; at 1.1 x detected unstable (exit code 3)
  lamb:      vertical surface velocity, correlation >= 0.99 with Pekeris (p = 3, 2 ranks; slow)
  mpi:       np 2 receivers equal np 1 to 1e-10 relative (Sharpe scene)
"""
import json, os, subprocess, sys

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
sys.exit("unknown kind " + kind)
