#!/usr/bin/python3
"""How far self-splitting reaches from the charge in each direction: the blocks finer than the
coarse lattice in the last snapshot, at their reference positions, binned into cones of 12
degrees half-angle about the block axes, the face diagonals and the body diagonals (those that
point up are left out: the free surface cuts them short). For each class, the largest distance
from the charge of a fine block's centre in any of its cones, and the mean over its cones;
and the diagonals' reach against the axes'; the same for the blocks with a broken lp point. An
isotropic rock gives the same reach in every direction (issue 11: within 20%).
usage: tools/split_reach.py [--at TIME_S] OUTPUT_DIR [OUTPUT_DIR...]   (also writes
split_reach.json there; --at: the snapshot nearest that time instead of the last)"""
import itertools, json, os, sys
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from snapshots import read_cell_centres, snapshot_list

HALF_ANGLE = np.radians(12)


def directions():
    out = {"axis": [], "face diagonal": [], "body diagonal": []}
    for d in itertools.product((-1, 0, 1), repeat=3):
        d = np.array(d, float)
        n = int(np.count_nonzero(d))
        if n == 0 or d[2] > 0:
            continue
        out[("axis", "face diagonal", "body diagonal")[n - 1]].append(d / np.linalg.norm(d))
    return out


def reach(out, at=None):
    snapshots = snapshot_list(out)
    t, pvtu = snapshots[-1] if at is None else min(snapshots, key=lambda s: abs(s[0] - at))
    centres, f = read_cell_centres(out, pvtu, ("displacement", "level", "broken_lp_points"))
    s = json.load(open(os.path.join(out, "summary.json")))
    charge = np.array(s["charges"][0]["position_m"])
    centre = centres - f["displacement"] - charge  # where the blocks were at t = 0
    result = {"time_s": t, "n_blocks": s["n_blocks"], "finest_block_m": s["finest_block_m"]}
    # The split blocks (finer than the coarse lattice), and beside them the blocks with a broken
    # lp point (the broken zone: "broken" in the json).
    for key, chosen in (("", f["level"] > 0), ("broken ", f["broken_lp_points"] > 0)):
        dist = np.linalg.norm(centre[chosen], axis=1)
        unit = centre[chosen] / np.maximum(dist, 1e-300)[:, None]
        for name, dirs in directions().items():
            per_cone = []
            for d in dirs:
                inside = unit @ d >= np.cos(HALF_ANGLE)
                per_cone.append(float(dist[inside].max()) if inside.any() else 0.0)
            result[key + name] = {"max_m": max(per_cone), "mean_m": float(np.mean(per_cone)),
                                  "per_cone_m": per_cone}
    for name in ("face diagonal", "body diagonal"):
        result[name + " / axis"] = result[name]["max_m"] / result["axis"]["max_m"]
    return result


args = sys.argv[1:]
at = None
if "--at" in args:  # the snapshot nearest this time, s (else the last)
    k = args.index("--at")
    at = float(args[k + 1])
    del args[k:k + 2]
for out in args:
    r = reach(out, at)
    json.dump(r, open(os.path.join(out, "split_reach.json"), "w"), indent=1)
    print("%s: t %.3g ms, %d blocks, finest %.4g m; reach of split blocks: axes %.2f m (mean %.2f), "
          "face diagonals %.2f m (%.2f), body diagonals %.2f m (%.2f); diagonals / axes %.2f, %.2f"
          % (os.path.basename(os.path.normpath(out)), r["time_s"] * 1e3, r["n_blocks"],
             r["finest_block_m"], r["axis"]["max_m"], r["axis"]["mean_m"],
             r["face diagonal"]["max_m"], r["face diagonal"]["mean_m"], r["body diagonal"]["max_m"],
             r["body diagonal"]["mean_m"], r["face diagonal / axis"], r["body diagonal / axis"]))
    print("  blocks with a broken lp point reach: axes %.2f m, face diagonals %.2f m, body "
          "diagonals %.2f m" % (r["broken axis"]["max_m"], r["broken face diagonal"]["max_m"],
                                r["broken body diagonal"]["max_m"]))
