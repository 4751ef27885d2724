#!/usr/bin/python3
"""PPV against direction in a DEM run with the receivers of inputs/verification/dem_directivity.stations:
for each distance, the PPV along a block axis (ax), a face diagonal (dg) and a body diagonal (dd),
and the ratios. An isotropic medium gives 1 for a point source.
usage: tools/directivity.py OUTPUT_DIR [OUTPUT_DIR...]"""
import csv, os, re, sys

for out in sys.argv[1:]:
    ppv = {r["name"]: float(r["ppv_vector_m_s"]) for r in csv.DictReader(open(os.path.join(out, "receivers.csv")))}
    print(os.path.basename(os.path.normpath(out)))
    for name in sorted((n for n in ppv if n.startswith("ax")), key=lambda n: float(n[2:])):
        r = name[2:]
        ax, dg, dd = ppv[name], ppv.get("dg" + r), ppv.get("dd" + r)
        print("  r %4s m: PPV axis %.4g, face diagonal %.4g, body diagonal %.4g m/s; axis/face %.2f, "
              "axis/body %.2f" % (r, ax, dg, dd, ax / dg, ax / dd))
