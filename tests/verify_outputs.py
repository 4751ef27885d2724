#!/usr/bin/python3
"""A run writes the output contract of DESIGN.md: original.prm, parameters.prm/.json,
log.txt, summary.json (with its keys), energy.csv, receivers.h5 (/time /names /positions
/velocity /ppv, parameters attribute), receivers.csv, a .pvd of snapshots; no NaN anywhere.
usage: verify_outputs.py BIN WORK SCENE MODEL [--set ...]"""
import csv, json, math, os, subprocess, sys
import h5py
import numpy as np

binary, work, scene, model = sys.argv[1:5]
out = os.path.join(work, "outputs_" + model)
subprocess.run([binary, "run", scene, "--output", out, "--set", "Output/Progress interval=0"]
               + sys.argv[5:], check=True, stdout=subprocess.DEVNULL)
problems = []
collections = {"dem": ["blocks.pvd"], "fem": ["field.pvd"], "coupled": ["blocks.pvd", "field.pvd"]}
for f in ["original.prm", "parameters.prm", "parameters.json", "log.txt", "summary.json",
          "energy.csv", "receivers.h5", "receivers.csv"] + collections[model]:
    if not os.path.isfile(os.path.join(out, f)):
        problems.append("missing " + f)
s = json.load(open(os.path.join(out, "summary.json")))
# The scene's keys, then each part's own (and none of the other part's).
part_keys = {"dem": ["n_blocks", "n_contacts", "dt_dem_s"], "fem": ["n_fem_dofs", "dt_fem_s"]}
parts = {"dem": ["dem"], "fem": ["fem"], "coupled": ["dem", "fem"]}[model]
for key in ["scene", "n_ranks", "steps", "dt_s", "end_time_s", "wall_seconds",
            "wall_seconds_by_part", "peak_memory_mib", "energy", "energy_balance_error", "charges", "warnings"] + sum(
                (part_keys[p] for p in parts), []):
    if key not in s:
        problems.append("summary.json lacks " + key)
if not all(isinstance(w, str) and w.split(": ", 1)[0] in ("warning", "note")
           for w in s.get("warnings", [None])):
    problems.append("summary.json warnings must be 'warning: ...' or 'note: ...' strings")
for p in part_keys:
    if p not in parts:
        for key in part_keys[p]:
            if key in s:
                problems.append("summary.json of a %s run has %s" % (model, key))
    if (p in parts) != (p in s.get("wall_seconds_by_part", {})):
        problems.append("wall_seconds_by_part and the parts disagree on " + p)
if model == "coupled":
    for key in ["dem_substeps_per_fem_step", "n_tie_points", "energy_into_far_field_J"]:
        if key not in s:
            problems.append("summary.json lacks " + key)
    if "interface" not in s.get("wall_seconds_by_part", {}):
        problems.append("wall_seconds_by_part lacks interface")
if s.get("model") != model or s.get("status") != "completed":
    problems.append("summary says model %s status %s" % (s.get("model"), s.get("status")))
json.load(open(os.path.join(out, "parameters.json")))
with h5py.File(os.path.join(out, "receivers.h5")) as f:
    t, v, ppv = f["/time"][:], f["/velocity"][:], f["/ppv"][:]
    n = len(f["/names"][:])
    if v.shape != (n, len(t), 3) or f["/positions"].shape != (n, 3) or ppv.shape != (n,):
        problems.append("receivers.h5 shapes %s" % (v.shape,))
    if "parameters" not in f.attrs:
        problems.append("receivers.h5 lacks the parameters attribute")
    if not np.all(np.isfinite(v)) or n == 0 or not np.any(ppv > 0):
        problems.append("receivers.h5 velocities not finite or all zero")
    if not np.allclose(ppv, np.linalg.norm(v, axis=2).max(axis=1)):
        problems.append("/ppv is not max |v|")
rows = list(csv.DictReader(open(os.path.join(out, "receivers.csv"))))
if len(rows) != n:
    problems.append("receivers.csv has %d rows for %d receivers" % (len(rows), n))
for line in open(os.path.join(out, "energy.csv")):
    if "nan" in line.lower() or "inf" in line.lower():
        problems.append("energy.csv holds NaN/inf")
        break
print("%s run: %d receivers, %d samples, %d steps; %s" % (model, n, len(t), s["steps"],
      "; ".join(problems) or "contract complete"))
sys.exit(1 if problems else 0)
