#!/usr/bin/python3
"""Writes fem_gmsh.msh (gmsh ASCII format 2.2): a 4 x 4 x 20 m box (x, y in [0, 4], z in
[-20, 0]) of 1 m hexahedra for tests/verify_fem.py gmsh, which compares it with the same box
built by Mesh = box.
  physical surfaces (boundary ids): 1 bottom z = -20 (absorbing), 2 the four sides x = 0, 4 and
                                    y = 0, 4 (free or fixed, per run); the top z = 0 is not
                                    listed, so deal.II gives it boundary id 0 (free surface)
  physical volumes (material ids):  1 the cells above z = -10, 2 the cells below
usage: fem_gmsh_mesh.py [output.msh]   (default: fem_gmsh.msh next to this script)"""
import os
import sys

NX, NY, NZ, H, Z0 = 4, 4, 20, 1.0, -20.0


def node(i, j, k):
    return 1 + i + (NX + 1) * (j + (NY + 1) * k)


def main(path):
    lines = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$PhysicalNames", "4",
             '2 1 "absorbing_bottom"', '2 2 "sides"', '3 1 "upper"', '3 2 "lower"',
             "$EndPhysicalNames", "$Nodes", str((NX + 1) * (NY + 1) * (NZ + 1))]
    for k in range(NZ + 1):
        for j in range(NY + 1):
            for i in range(NX + 1):
                lines.append("%d %.17g %.17g %.17g" % (node(i, j, k), i * H, j * H, Z0 + k * H))
    lines.append("$EndNodes")
    elems = []  # (type, physical tag, elementary tag, nodes)
    # boundary quadrilaterals (type 3), outward normals
    for j in range(NY):
        for i in range(NX):
            elems.append((3, 1, 1, [node(i, j, 0), node(i, j + 1, 0), node(i + 1, j + 1, 0), node(i + 1, j, 0)]))
    for k in range(NZ):
        for j in range(NY):
            elems.append((3, 2, 2, [node(0, j, k), node(0, j, k + 1), node(0, j + 1, k + 1), node(0, j + 1, k)]))
            elems.append((3, 2, 3, [node(NX, j, k), node(NX, j + 1, k), node(NX, j + 1, k + 1), node(NX, j, k + 1)]))
        for i in range(NX):
            elems.append((3, 2, 4, [node(i, 0, k), node(i + 1, 0, k), node(i + 1, 0, k + 1), node(i, 0, k + 1)]))
            elems.append((3, 2, 5, [node(i, NY, k), node(i, NY, k + 1), node(i + 1, NY, k + 1), node(i + 1, NY, k)]))
    # hexahedra (type 5): bottom face counter-clockwise seen from above, then the top face
    for k in range(NZ):
        zone = 1 if Z0 + (k + 0.5) * H > -10 else 2
        for j in range(NY):
            for i in range(NX):
                elems.append((5, zone, 10 + zone, [node(i, j, k), node(i + 1, j, k), node(i + 1, j + 1, k),
                                                   node(i, j + 1, k), node(i, j, k + 1), node(i + 1, j, k + 1),
                                                   node(i + 1, j + 1, k + 1), node(i, j + 1, k + 1)]))
    lines += ["$Elements", str(len(elems))]
    for n, (typ, phys, ent, nodes) in enumerate(elems, 1):
        lines.append("%d %d 2 %d %d %s" % (n, typ, phys, ent, " ".join(map(str, nodes))))
    lines.append("$EndElements")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else
         os.path.join(os.path.dirname(os.path.abspath(__file__)), "fem_gmsh.msh"))
