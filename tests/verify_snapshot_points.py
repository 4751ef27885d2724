#!/usr/bin/python3
"""Far-field snapshots at the cell vertices (`Far field/Snapshot points = vertices`) against the
full ones at every node: 8 points per cell instead of (p + 1)^3 (and one cell instead of p^3), and at each of them the same
displacement and velocity as the full snapshot has there (both written as Float32).
usage: verify_snapshot_points.py BIN WORK SCENE"""
import base64, os, re, subprocess, sys, zlib
import numpy as np

binary, work, scene = sys.argv[1:4]


def read_array(txt, name):
    """A deal.II binary DataArray: base64 of a 4 x uint32 zlib header, then of the zlib data."""
    tag = r'<DataArray type="Float32"%s[^>]*format="binary">\s*([^<]*)<' % (
        "" if name is None else ' Name="%s"' % name)
    text = re.search(tag, txt).group(1).strip()
    header = np.frombuffer(base64.b64decode(text[:24]), np.uint32)
    if header[0] != 1:
        raise SystemExit("expected one compressed block, got %d" % header[0])
    return np.frombuffer(zlib.decompress(base64.b64decode(text[24:])), np.float32)


def snapshot(points):
    out = os.path.join(work, "snapshot_points_" + points)
    subprocess.run([binary, "run", scene, "--output", out, "--set", "Output/Progress interval=0",
                    "--set", "End time=0.0005", "--set", "Output/Snapshot interval=0.0005",
                    "--set", "Far field/Snapshot points=" + points], check=True,
                   stdout=subprocess.DEVNULL)
    txt = open(os.path.join(out, "snapshots", "field_00001.0.vtu")).read()
    cells = int(re.search(r'NumberOfCells="(\d+)"', txt).group(1))
    x = read_array(txt, None).reshape(-1, 3)
    fields = {n: read_array(txt, n).reshape(-1, 3) for n in ("displacement", "velocity")}
    return cells, x, fields, os.path.getsize(os.path.join(out, "snapshots", "field_00001.0.vtu"))


ok = True
cn, xn, fn, sn = snapshot("nodes")
cv, xv, fv, sv = snapshot("vertices")
print("nodes: %d points for %d cells (%d bytes); vertices: %d points for %d cells (%d bytes)"
      % (len(xn), cn, sn, len(xv), cv, sv))
# The full snapshot draws each cell as p^3 sub-cells on its (p + 1)^3 nodes.
p = round((cn / cv) ** (1 / 3))
print("p = %d: %d sub-cells and %d points per cell in the full snapshot, 1 and 8 at the vertices"
      % (p, cn // cv, len(xn) // cv))
ok &= p >= 2 and cn == p ** 3 * cv and len(xn) == (p + 1) ** 3 * cv and len(xv) == 8 * cv
# Each vertex point is a point of the full snapshot: the same values there.
scale = np.max(np.abs(xn))
index = {tuple(np.round(p / scale, 6)): k for k, p in enumerate(xn)}
worst = {}
for name in fv:
    peak = np.max(np.abs(fn[name]))
    err = 0.0
    for k, p in enumerate(xv):
        j = index.get(tuple(np.round(p / scale, 6)))
        if j is None:
            raise SystemExit("vertex point %s is not a point of the full snapshot" % p)
        err = max(err, float(np.max(np.abs(fv[name][k] - fn[name][j]))))
    worst[name] = err / peak if peak > 0 else err
    print("%-12s at the vertices against the full snapshot: max difference %.3g of its peak "
          "(limit 1e-6: Float32)" % (name, worst[name]))
    ok &= peak > 0 and worst[name] < 1e-6
print("ok" if ok else "FAILED")
sys.exit(0 if ok else 1)
