#!/usr/bin/python3
"""The self-splitting zone of the isotropic rock on Voronoi blocks is round (issue 11): the 2 kg
scene (inputs/paper/particle_motion_2kg_self_splitting_voronoi.prm) at level limit 3, 3 ms.
Reference: an isotropic rock splits as far along the face and body diagonals as along the axes;
allowed: within 20% (tools/split_reach.py: in cones of 12 degrees, the farthest split block of
each cone, averaged over the cones of the axes, face and body diagonals), with the split zone beyond the pre-refined sphere (axes > 3 m) so that the ratio
measures splitting, and the ledger closed to 1e-3 (first splits at the safety factor 0.8:
3.4e-4, 9.4e-5 at 0.4). The same scene on boxes makes a cross (0.59, 0.63: docs).
usage: verify_split_isotropy.py BLASTFIELD_BIN SOURCE_DIR WORK_DIR"""
import json, os, subprocess, sys

binary, source, work = sys.argv[1:4]
out = os.path.join(work, "split_isotropy_voronoi")
scene = os.path.join(source, "inputs/paper/particle_motion_2kg_self_splitting_voronoi.prm")
subprocess.run([binary, "run", scene, "--output", out, "--set", "End time=0.003",
                "--set", "Self splitting/Maximum level=3", "--set", "Output/Progress interval=0"],
               check=True, stdout=subprocess.DEVNULL)
subprocess.run(["/usr/bin/python3", os.path.join(source, "tools/split_reach.py"), out], check=True)
r = json.load(open(os.path.join(out, "split_reach.json")))
s = json.load(open(os.path.join(out, "summary.json")))
# The reach of a class of directions: the farthest split block in each of its cones, averaged
# over the cones (random cells make the single farthest block of all a noisy figure: over three
# seeds of the cells it scatters by 15%, the mean by 5%; for boxes the two are the same).
axes = r["axis"]["mean_m"]
face, body = r["face diagonal"]["mean_m"] / axes, r["body diagonal"]["mean_m"] / axes
print("farthest of all: face diagonals / axes %.3f, body diagonals / axes %.3f (reported)"
      % (r["face diagonal / axis"], r["body diagonal / axis"]))
error = s["energy_balance_error"]
checks = [("face diagonals / axes %.3f (allowed [0.8, 1.2])" % face, 0.8 <= face <= 1.2),
          ("body diagonals / axes %.3f (allowed [0.8, 1.2])" % body, 0.8 <= body <= 1.2),
          ("reach along the axes %.2f m (beyond the pre-refined 3 m)" % axes, axes > 3),
          ("energy balance error %.2e (allowed 1e-3)" % error, error < 1e-3)]
ok = True
for text, good in checks:
    print(text, "ok" if good else "FAILED")
    ok &= good
sys.exit(0 if ok else 1)
