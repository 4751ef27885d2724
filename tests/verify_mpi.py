#!/usr/bin/python3
"""A scene run on 2 MPI ranks gives the same receivers as on 1 (issue 2, test 9).
Reference: the 1-rank run; tolerance 1e-12 relative to the largest velocity.
usage: verify_mpi.py BLASTFIELD_BIN SOURCE_DIR WORK_DIR SCENE [--set ...]
"""
import hashlib, subprocess, sys, os
import numpy as np
import h5py

binary, source, work, scene = sys.argv[1:5]
extra = sys.argv[5:]
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1")
# One folder per scene and overrides: the mpi tests may run at the same time.
tag = hashlib.sha1(" ".join([scene] + extra).encode()).hexdigest()[:10]
results = []
for np_ in (1, 2):
    out = os.path.join(work, "mpi_%s_np%d" % (tag, np_))
    cmd = [binary, "run", os.path.join(source, scene), "--output", out,
           "--set", "Output/Progress interval=0"] + extra
    if np_ > 1:
        cmd = ["mpirun", "-np", str(np_), "--bind-to", "none"] + cmd
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)
    with h5py.File(os.path.join(out, "receivers.h5")) as f:
        results.append(f["/velocity"][:])
a, b = results
scale = np.abs(a).max()
err = np.abs(a - b).max() / scale
print("max |v(np=2) - v(np=1)| / max |v| = %.3e over %d samples (peak %.4g m/s)"
      % (err, a.size, scale))
sys.exit(0 if scale > 0 and err <= 1e-12 else 1)
