#!/usr/bin/python3
"""A scene run on 2 MPI ranks gives the same receivers as on 1 (issue 2, test 9), and the same
energy ledger. Reference: the 1-rank run; receivers within 1e-12 of the largest velocity, and
energy.csv the same text row for row (the ledger's sums are exact: io/exact_sum.h).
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
results, ledgers = [], []
for np_ in (1, 2):
    out = os.path.join(work, "mpi_%s_np%d" % (tag, np_))
    cmd = [binary, "run", os.path.join(source, scene), "--output", out,
           "--set", "Output/Progress interval=0"] + extra
    if np_ > 1:
        cmd = ["mpirun", "-np", str(np_), "--bind-to", "none"] + cmd
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)
    with h5py.File(os.path.join(out, "receivers.h5")) as f:
        results.append(f["/velocity"][:])
    with open(os.path.join(out, "energy.csv")) as f:
        ledgers.append([l for l in f if not l.startswith("#")])
a, b = results
scale = np.abs(a).max()
err = np.abs(a - b).max() / scale
print("max |v(np=2) - v(np=1)| / max |v| = %.3e over %d samples (peak %.4g m/s)"
      % (err, a.size, scale))
rows_1, rows_2 = ledgers
differ = [k for k, (p, q) in enumerate(zip(rows_1, rows_2)) if p != q]
print("energy.csv: %d rows on 1 rank, %d on 2, %d differ%s"
      % (len(rows_1), len(rows_2), len(differ),
         "" if not differ else " (first: row %d)\n  np=1: %s  np=2: %s"
         % (differ[0], rows_1[differ[0]], rows_2[differ[0]])))
same_ledger = len(rows_1) == len(rows_2) and len(rows_1) > 1 and not differ
sys.exit(0 if scale > 0 and err <= 1e-12 and same_ledger else 1)
