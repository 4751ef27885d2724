#!/usr/bin/python3
"""The input fuzzer (tests/fuzz_input.cc), then a sample of what it rejected through the real
command line: every rejection must be exit code 2 with one 'error:' message, never a stack
trace, deal.II's own message or the catch-all internal error.
usage: verify_fuzz.py FUZZER BIN SRC WORK N_INPUTS N_COMMAND_LINE
"""
import json, os, shutil, subprocess, sys

fuzzer, binary, src, work, n, n_cli = sys.argv[1:7]
out = os.path.join(work, "fuzz_%s" % n)
shutil.rmtree(out, ignore_errors=True)
os.makedirs(out)
p = subprocess.run([fuzzer, n, os.path.join(src, "inputs"), "--seed", "1", "--rejected", out,
                    n_cli], capture_output=True, text=True, cwd=out)
print(p.stdout.strip())
print(p.stderr.strip()[-3000:])
if p.returncode != 0:
    failure = os.path.join(out, "fuzz_failure.prm")
    if os.path.exists(failure):
        print("---- the failing input ----\n" + open(failure, errors="replace").read()[-4000:])
    sys.exit("FAILED: the fuzzer found a failure (exit code %d)" % p.returncode)
stats = json.loads(p.stdout.strip().splitlines()[-1])
ok = stats["inputs"] == int(n) and stats["crashes"] == 0 and stats["rejected"] > 0 \
    and stats["accepted"] > 0
crash_signs = ("An error occurred in line", "Stacktrace", "Segmentation", "internal error",
               "terminate called", "Aborted")
bad = []
k = 0
while os.path.exists(os.path.join(out, "rejected_%d.prm" % k)):
    meta = open(os.path.join(out, "rejected_%d.txt" % k)).read().splitlines()
    # Beside its seed, so that relative paths in it resolve as they did in the fuzzer.
    scene = os.path.join(os.path.dirname(meta[0]), ".fuzz_rejected_%d.prm" % k)
    shutil.copy(os.path.join(out, "rejected_%d.prm" % k), scene)
    cmd = [binary, "check", scene]
    for s in meta[1:]:
        cmd += ["--set", s]
    try:
        r = subprocess.run(cmd, capture_output=True, cwd=out, timeout=120)
    finally:
        os.remove(scene)
    text = (r.stdout + r.stderr).decode(errors="replace")
    first_error = [l for l in text.splitlines() if l.startswith("error: ")]
    if r.returncode != 2 or not first_error or any(s in text for s in crash_signs):
        bad.append((k, r.returncode, text[-600:]))
    k += 1
print("%d rejected inputs through './blastfield check': %d not a clean exit 2" % (k, len(bad)))
for b in bad:
    print("  rejected_%d.prm: exit %d\n%s" % b)
if not ok or bad or k == 0:
    sys.exit("FAILED")
print("passed")
