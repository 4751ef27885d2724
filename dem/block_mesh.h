// Geometry of the block system, built from a deal.II Triangulation whose active cells are the
// blocks (DESIGN.md): deal.II keeps the 2:1 rule across faces and tells which small faces touch
// a big one (neighbor_child_on_subface). Everything is copied out into plain arrays here; no
// deal.II type leaves this file pair.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "dem/block_model.h"
#include "dem/dem_config.h"

namespace blastfield::dem {

struct BlockMesh {
  std::vector<std::array<double, 3>> centre, half;  // m
  std::vector<int> level;
  // Blocks that are not boxes (Blocks/Geometry = voronoi): each block's volume and its inertia
  // tensor about the centroid for unit density (world axes, row-major), m^3 and m^5; empty for
  // boxes. Their half is that of the cube of the same volume; their shapes stay with the
  // builder (VoronoiMeshBuilder::shape).
  std::vector<double> volume;
  std::vector<std::array<double, 9>> unit_inertia;
  bool polyhedral() const { return !volume.empty(); }
  // A contact face between blocks i and j (j = -1: a fixed wall). The contact region is the
  // smaller of the two faces: centre offsets from each centroid, and the half-quarter vectors
  // a, b whose +- combinations give the 4 lp points.
  struct Face {
    int i, j;
    int axis;                         // normal axis 0..2 (-1: a polygon face, see normal)
    double sign;                      // i's outward normal is sign * e_axis
    std::array<double, 3> normal;     // i's outward unit normal (world)
    std::array<double, 3> ci, cj, a, b;
    double area;                      // whole contact region, m^2
    double spacing;                   // centroid distance along the normal (half for walls), m
    bool tie = false;                 // a wall on a coupled side: tied to the far field
  };
  std::vector<Face> faces;
  // Block faces on free / viscous sides (for loads and dashpots) and on the charges' cavities.
  std::vector<BoundaryFace> boundary;
  std::vector<double> charge_volume;  // per charge: volume of the blocks it replaced, m^3
  std::vector<int> n_charge_blocks;   // per charge
  // The blocks the charges replaced: centre, half sizes and charge, m.
  struct ChargeBlock {
    std::array<double, 3> centre, half;
    int charge;
  };
  std::vector<ChargeBlock> charge_blocks;
};

// BoundaryFace::side of a face on charge k's cavity is cavity_side + k (0..5 are the domain
// sides).
constexpr int cavity_side = 6;
inline bool on_cavity(int side) { return side >= cavity_side; }

// Throws io::InputError if the geometry cannot be built as asked (e.g. periodic sides that do
// not match).
BlockMesh build_block_mesh(const DemConfig& config);

// Keeps the block octree (a deal.II Triangulation, hidden here) so that blocks can split
// during a run: each split block becomes 8 similar children (eq. 4-5), and neighbours split too
// where the rule of one level across faces needs it.
class BlockMeshBuilder {
 public:
  explicit BlockMeshBuilder(const DemConfig& config);
  ~BlockMeshBuilder();
  const BlockMesh& mesh() const;
  // Splits `blocks` (indices into mesh()); afterwards block b of the new mesh() came from old
  // block origin[b]: unchanged (is_child false) or as one of its children.
  void split(const std::vector<int>& blocks, std::vector<int>& origin, std::vector<bool>& is_child);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace blastfield::dem
