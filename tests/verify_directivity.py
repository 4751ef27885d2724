#!/usr/bin/python3
"""PPV against direction in the block lattice (docs/theory/dem.md, sections 9 and 13): the
unrefined cavity scene (uniform 1 m blocks, a 2 m cubic cavity) with a 100 MPa Hann pulse of
4 ms (wavelength 12 m) and unbreakable joints, receivers of inputs/verification/dem_directivity.stations.
1. nu = 0: the lattice's long-wave constants are isotropic (C12 = lambda = 0, C11 - C12 = 2 C44),
   so the PPV at 5 and 6 m must not depend on the direction: axis / face-diagonal and
   axis / body-diagonal ratios within [0.7, 1.4] (reference 1; the margin is the cubic cavity's
   near field at 2.5-3 cavity sizes).
2. nu = 0.25 (the paper's rock): the documented anisotropy, the same ratios within [1.6, 2.6]
   (measured 2.2): a change of the lattice that alters it must update the docs.
usage: verify_directivity.py BLASTFIELD_BIN SOURCE_DIR WORK_DIR
"""
import csv, os, subprocess, sys

binary, source, work = sys.argv[1:4]
ok = True
for nu, lo, hi in [(0, 0.7, 1.4), (0.25, 1.6, 2.6)]:
    out = os.path.join(work, "directivity_nu%g" % nu)
    subprocess.run([binary, "run", os.path.join(source, "inputs/paper/cavity_pressure_unrefined.prm"),
                    "--output", out, "--set", "Output/Progress interval=0",
                    "--set", "Output/Stations file=../verification/dem_directivity.stations",
                    "--set", "End time=0.008", "--set", "Output/Write snapshots=false",
                    "--set", "Charge/Pressure model=history", "--set", "Charge/History=hann",
                    "--set", "Charge/Duration=0.004", "--set", "Charge/Amplitude=1e8",
                    "--set", "Rock/Cohesion=1e13", "--set", "Rock/Tensile strength=1e13",
                    "--set", "Rock/Poisson's ratio=%g" % nu], check=True, stdout=subprocess.DEVNULL)
    ppv = {r["name"]: float(r["ppv_vector_m_s"]) for r in csv.DictReader(open(os.path.join(out, "receivers.csv")))}
    for r in ("5", "6"):
        for diag in ("dg", "dd"):
            ratio = ppv["ax" + r] / ppv[diag + r]
            good = lo <= ratio <= hi
            ok &= good
            print("nu %-4g r %s m: PPV axis / %s %.3f (allowed [%g, %g]) %s"
                  % (nu, r, "face diagonal" if diag == "dg" else "body diagonal", ratio, lo, hi,
                     "ok" if good else "FAILED"))
sys.exit(0 if ok else 1)
