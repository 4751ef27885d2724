"""Reading a DEM run's ParaView snapshots (blocks.pvd, snapshots/*.pvtu and their .vtu pieces,
ASCII) for the plotting tools: the list of snapshots and, for one, the 8 corners of every block
(or the centre of any cell, polyhedra included) with the cell fields asked for."""
import os, re
import numpy as np


def snapshot_list(out):
    """[(time_s, pvtu path relative to out)] in time order."""
    pvd = open(os.path.join(out, "blocks.pvd")).read()
    return [(float(t), f) for t, f in re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', pvd)]


def _pieces(out, pvtu, fields):
    """Per piece of the snapshot (all ranks): its points (n, 3), its cells' point offsets and
    the cell fields asked for."""
    for piece in re.findall(r'Source="([^"]+)"', open(os.path.join(out, pvtu)).read()):
        txt = open(os.path.join(out, os.path.dirname(pvtu), piece)).read()
        p = re.search(r"<Points>\s*<DataArray[^>]*>\s*([^<]*)<", txt).group(1)
        o = re.search(r'Name="offsets"[^>]*>\s*([^<]*)<', txt).group(1)
        values = {name: np.array(re.search(r'Name="%s"[^>]*>\s*([^<]*)<' % name, txt).group(1).split(),
                                 float) for name in fields}
        yield np.array(p.split(), float).reshape(-1, 3), np.array(o.split(), int), values


def _joined(per_cell, values, fields):
    """The pieces joined: per-cell arrays, and vector fields as (n, 3)."""
    per_cell = np.concatenate(per_cell)
    out_values = {}
    for name in fields:
        v = np.concatenate(values[name])
        out_values[name] = v.reshape(len(per_cell), -1) if v.size != len(per_cell) else v
    return per_cell, out_values


def read_snapshot(out, pvtu, fields=("displacement",)):
    """(corners, {name: values}): corners (n, 8, 3) where the blocks are now; vector fields come
    as (n, 3). The pieces of all ranks are joined."""
    corners, values = [], {name: [] for name in fields}
    for points, _, v in _pieces(out, pvtu, fields):
        corners.append(points.reshape(-1, 8, 3))
        for name in fields:
            values[name].append(v[name])
    return _joined(corners, values, fields)


def read_cell_centres(out, pvtu, fields=("displacement",)):
    """(centres, {name: values}) for any cells, hexahedra or polyhedra (Blocks/Geometry =
    voronoi): centres (n, 3) are the means of each cell's points where the blocks are now."""
    centres, values = [], {name: [] for name in fields}
    for points, ends, v in _pieces(out, pvtu, fields):
        starts = np.concatenate(([0], ends[:-1]))
        sums = np.add.reduceat(points, starts, axis=0) if len(starts) else np.zeros((0, 3))
        centres.append(sums / (ends - starts)[:, None])
        for name in fields:
            values[name].append(v[name])
    return _joined(centres, values, fields)


def reference_corners(corners, displacement):
    """The blocks where they were at t = 0 (each snapshot by itself: blocks may have split)."""
    return corners - displacement[:, None, :]
