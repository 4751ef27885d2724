#!/usr/bin/python3
"""./blastfield run from another folder takes relative paths from the folder it is called from:
the scene file and --output from the current folder, the stations file from the scene's folder,
and writes output/<Scene name>/ (and the pictures) there, as the README says.
usage: verify_relative_paths.py SRC BUILD WORK"""
import json, os, shutil, subprocess, sys

src, build, work = sys.argv[1:4]
here = os.path.join(work, "relative_paths")
shutil.rmtree(here, ignore_errors=True)
os.makedirs(os.path.join(here, "scenes"))
for f in ("dem_p_wave.prm", "dem_p_wave.stations"):
    shutil.copy(os.path.join(src, "inputs/verification", f), os.path.join(here, "scenes", f))
env = dict(os.environ, BLASTFIELD_BUILD_DIR=build)
wrapper = os.path.join(src, "blastfield")
common = ["--set", "End time=0.002", "--set", "Output/Write snapshots=false",
          "--set", "Output/Progress interval=0"]
problems = []


def run(args):
    p = subprocess.run([wrapper] + args, cwd=here, env=env, capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


rc, text = run(["run", "scenes/dem_p_wave.prm"] + common)
summary = os.path.join(here, "output", "dem_p_wave", "summary.json")
if rc != 0 or not os.path.isfile(summary):
    problems.append("run scenes/dem_p_wave.prm from another folder: exit %d, no %s\n%s"
                    % (rc, summary, text[-1500:]))
else:
    s = json.load(open(summary))
    if s.get("n_receivers", 0) < 1:
        problems.append("the stations file (relative to the scene's folder) gave no receivers")
    if not os.path.isfile(os.path.join(here, "output", "dem_p_wave", "receivers.png")):
        problems.append("no receivers.png beside the run's outputs")
rc, text = run(["run", "scenes/dem_p_wave.prm", "--output", "results/p"] + common)
if rc != 0 or not os.path.isfile(os.path.join(here, "results", "p", "summary.json")):
    problems.append("--output results/p from another folder: exit %d\n%s" % (rc, text[-1500:]))
rc, text = run(["check", "scenes/no_such.prm"])
if rc != 2 or "scenes/no_such.prm" not in text:
    problems.append("check scenes/no_such.prm: exit %d (expected 2)\n%s" % (rc, text[-800:]))
print("\n".join(problems) or "passed: relative paths are taken from the folder of the call")
sys.exit(1 if problems else 0)
