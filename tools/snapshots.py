"""Reading a DEM run's ParaView snapshots (blocks.pvd, snapshots/*.pvtu and their .vtu pieces,
ASCII) for the plotting tools: the list of snapshots and, for one, the 8 corners of every block
(or the centre of any cell, polyhedra included) with the cell fields asked for."""
import os, re
import numpy as np


def snapshot_list(out):
    """[(time_s, pvtu path relative to out)] in time order."""
    pvd = open(os.path.join(out, "blocks.pvd")).read()
    return [(float(t), f) for t, f in re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', pvd)]


def read_snapshot(out, pvtu, fields=("displacement",)):
    """(corners, {name: values}): corners (n, 8, 3) where the blocks are now; vector fields come
    as (n, 3). The pieces of all ranks are joined."""
    corners, values = [], {name: [] for name in fields}
    for piece in re.findall(r'Source="([^"]+)"', open(os.path.join(out, pvtu)).read()):
        txt = open(os.path.join(out, os.path.dirname(pvtu), piece)).read()
        p = re.search(r"<Points>\s*<DataArray[^>]*>\s*([^<]*)<", txt).group(1)
        corners.append(np.array(p.split(), float).reshape(-1, 8, 3))
        for name in fields:
            d = re.search(r'Name="%s"[^>]*>\s*([^<]*)<' % name, txt).group(1)
            values[name].append(np.array(d.split(), float))
    corners = np.concatenate(corners)
    out_values = {}
    for name, v in values.items():
        v = np.concatenate(v)
        out_values[name] = v.reshape(len(corners), -1) if v.size != len(corners) else v
    return corners, out_values


def read_cell_centres(out, pvtu, fields=("displacement",)):
    """(centres, {name: values}) for any cells, hexahedra or polyhedra (Blocks/Geometry =
    voronoi): centres (n, 3) are the means of each cell's points where the blocks are now."""
    centres, values = [], {name: [] for name in fields}
    for piece in re.findall(r'Source="([^"]+)"', open(os.path.join(out, pvtu)).read()):
        txt = open(os.path.join(out, os.path.dirname(pvtu), piece)).read()
        p = re.search(r"<Points>\s*<DataArray[^>]*>\s*([^<]*)<", txt).group(1)
        points = np.array(p.split(), float).reshape(-1, 3)
        o = re.search(r'Name="offsets"[^>]*>\s*([^<]*)<', txt).group(1)
        ends = np.array(o.split(), int)
        starts = np.concatenate(([0], ends[:-1]))
        sums = np.add.reduceat(points, starts, axis=0) if len(starts) else np.zeros((0, 3))
        centres.append(sums / (ends - starts)[:, None])
        for name in fields:
            d = re.search(r'Name="%s"[^>]*>\s*([^<]*)<' % name, txt).group(1)
            values[name].append(np.array(d.split(), float))
    centres = np.concatenate(centres)
    out_values = {}
    for name, v in values.items():
        v = np.concatenate(v)
        out_values[name] = v.reshape(len(centres), -1) if v.size != len(centres) else v
    return centres, out_values


def reference_corners(corners, displacement):
    """The blocks where they were at t = 0 (each snapshot by itself: blocks may have split)."""
    return corners - displacement[:, None, :]
