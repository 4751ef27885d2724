// The Voronoi block geometry (Blocks/Geometry = voronoi, docs/theory/dem.md section 13d): the
// box octree of Refinement and Charge gives one seed per block, moved by a random fraction
// (Blocks/Voronoi jitter) of its block's size; the seeds' Voronoi cells in the domain box are
// the blocks. No joint plane runs on through many blocks, so broken rock has no straight rows
// of blocks to push along (the cross of docs/paper_reproduction.md).
// A joint is a shared polygon and becomes one contact of 4 lp points centre +- a +- b, with a
// and b along the polygon's principal axes of area so that the 4 points carry its area,
// centroid and second moment of area exactly: the normal springs then resist the face's
// rotations as the whole polygon would. The charges' seeds are not moved; their cells are taken
// out and their faces with the rock are the cavity's.
#pragma once

#include "dem/block_mesh.h"
#include "dem/dem_config.h"

namespace blastfield::dem {

// From the box mesh of the same config (its blocks and charge_blocks give the seeds).
BlockMesh voronoi_block_mesh(const BlockMesh& boxes, const DemConfig& config);

// The 4 lp point offsets a, b (world) of a polygon of area A and second moment J about its
// centroid: A (a a^T + b b^T) = J.
void equivalent_lp_axes(double area, const Mat3& second, std::array<double, 3>& a,
                        std::array<double, 3>& b);

}  // namespace blastfield::dem
