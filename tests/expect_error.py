#!/usr/bin/python3
"""Bad input is rejected before the run: exit code 2 and one message naming the parameter.
usage: expect_error.py "expected text" [more expected texts...] -- command...
Fails on any other exit code, a missing text, or signs of a crash (stack trace, deal.II source).
"""
import subprocess, sys

sep = sys.argv.index("--")
expected, cmd = sys.argv[1:sep], sys.argv[sep + 1:]
p = subprocess.run(cmd, capture_output=True, text=True)
text = p.stdout + p.stderr
print(text.strip())
bad = [t for t in expected if t not in text]
crash = any(s in text for s in ("An error occurred in line", "Stacktrace", "Segmentation",
                                 "internal error", "terminate called"))
if p.returncode != 2 or bad or crash:
    print("FAILED: exit code %d (expected 2); missing %s; crash signs %s" % (p.returncode, bad, crash))
    sys.exit(1)
