// The Voronoi block geometry (Blocks/Geometry = voronoi, docs/theory/dem.md section 13d): the
// box octree of Refinement and Charge gives one seed per block, the best of 16 random points in
// it (the farthest from its neighbours' seeds; Blocks/Voronoi jitter shrinks the box they come
// from); the seeds' Voronoi cells in the domain box are the blocks. No joint plane runs on through many blocks, so broken rock has no straight rows
// of blocks to push along (the cross of docs/paper_reproduction.md).
// A joint is a shared polygon and becomes one contact of 4 lp points centre +- a +- b, with a
// and b along the polygon's principal axes of area so that the 4 points carry its area,
// centroid and second moment of area exactly: the normal springs then resist the face's
// rotations as the whole polygon would. The charges' seeds are not moved; their cells are taken
// out and their faces with the rock are the cavity's.
#pragma once

#include <random>
#include <vector>

#include "dem/block_mesh.h"
#include "dem/dem_config.h"
#include "dem/polyhedron.h"

namespace blastfield::dem {

// Keeps the cells (at their t = 0 positions) so that blocks can split during a run, as
// BlockMeshBuilder does for boxes: a cell splits into the Voronoi cells of 8 seeds inside it
// (best candidates, then Lloyd's iterations), clipped by the cell; every face of a neighbour
// that borders a split cell is cut into the pieces its children touch, so that each face has
// one block on either side, as in the tessellation at the start. No rule of one level across
// faces: a Voronoi mesh has no hanging faces to keep regular.
class VoronoiMeshBuilder {
 public:
  // From the box mesh of the same config (its blocks and charge_blocks give the seeds).
  VoronoiMeshBuilder(const BlockMesh& boxes, const DemConfig& config);
  // The block mesh of the cells now, built anew on each call: a run needs it only while it sets
  // itself up, so the builder keeps nothing but the cells (the memory of a fine split zone).
  BlockMesh mesh() const;
  std::size_t n_blocks() const { return block_cell_.size(); }
  // Block b's polyhedron at t = 0 (world).
  const ConvexPolyhedron& shape(std::size_t b) const { return cells_[block_cell_.at(b)].shape; }
  // As BlockMeshBuilder::split: block b of the new mesh() came from old block origin[b].
  void split(const std::vector<int>& blocks, std::vector<int>& origin, std::vector<bool>& is_child);

 private:
  struct Cell {
    ConvexPolyhedron shape;  // world, t = 0; face tags: cell index, or -1 - side
    V3 seed;
    int level, charge;       // charge: -1 for rock
    int origin_block;        // during a split: the block it was or came from
  };
  DemConfig config_;
  std::vector<Cell> cells_;
  std::vector<int> block_cell_;  // the cell of each block (the rock's cells in order)
  std::mt19937_64 rng_;
  void number_blocks();
};

// The 4 lp point offsets a, b (world) of a polygon of area A and second moment J about its
// centroid: A (a a^T + b b^T) = J.
void equivalent_lp_axes(double area, const Mat3& second, std::array<double, 3>& a,
                        std::array<double, 3>& b);

}  // namespace blastfield::dem
