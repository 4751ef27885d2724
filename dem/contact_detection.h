// Contact detection for blocks that have come apart (issue 11, docs/theory/dem.md 13c).
// A joint whose blocks have moved apart is released by DemModel; from then on its blocks are
// loose, and this unit finds every block (or fixed side) a loose block may touch and applies the
// contact law (dem/contact_law.h) to the pairs that do.
//  - Broad phase: a sparse cell grid per refinement level (cells of that level's block size),
//    holding every block's bounding box at the position it was binned at, inflated by the
//    margin. Candidate pairs are those of a loose block whose inflated boxes overlap. A block is
//    binned again only when it has moved (translation plus its radius x its rotation) more than
//    a quarter of the margin; the candidates are found again when any block has moved half of it,
//    so no pair can come into contact unseen. A block that has travelled half its size from
//    where it started (carried off with rock still joined to it) is loose as well. Until the
//    first joint is released nothing is built and the step pays one reduction of four numbers.
//  - Narrow phase: box against box (dem/box_contact.h) every step for every candidate.
//  - Ranks: every rank holds the grid and the loose flags of all blocks (records of the blocks
//    that moved are gathered at each rebuild), computes the pairs of its own blocks in the global
//    order of (i, j), and exchanges the motion of the partners it does not own every step; so the
//    forces on a block are summed in the same order on any number of ranks.
#pragma once

#include <mpi.h>

#include <array>
#include <cstdint>
#include <functional>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "dem/block_model.h"
#include "dem/contact_law.h"
#include "dem/tiled_sum.h"
#include "dem/dem_config.h"
#include "dem/partition.h"

namespace blastfield::dem {

class ContactDetection {
 public:
  // `springs(s)`: the joint stiffness per unit area K_n, K_s across a face of blocks of size s.
  ContactDetection(const DemConfig& config, const Blocks& blocks, const Partition& partition,
                   std::function<std::array<double, 2>(double)> springs);

  // The joints of this rank's blocks (i, j), j = -1 - side for a fixed side: a pair joined by a
  // joint that holds is never a candidate. Once per set-up.
  void set_joints(const std::vector<std::array<int, 2>>& joints);
  // A joint of this rank between i and j was released in this step (its blocks come loose).
  // placed: the caller put the blocks where they are (tests), so an overlap they have is real.
  void release(int i, int j, bool placed = false);

  // The forces of every candidate pair this step, added to the owned blocks' f and m; the
  // energy of the pairs this rank books, at their block i's tile (elastic only with_energy).
  // dt: the last drift's length.
  struct Energy {
    TiledSum &elastic, &friction, &damping;
  };
  template <bool with_energy>
  void add_forces(Blocks& B, double dt, Energy e);

  // After the step's drift and the ghost exchange (collective): sends the partners' motion,
  // finds the candidates again when blocks have moved, and returns the largest stiffness and
  // damping rates the contacts of this step add to a block's own (max over ranks, 1/s^2 and 1/s:
  // lambda_max of M^-1/2 K_bb M^-1/2 and of the dashpots), for the time step.
  struct StepBound {
    double stiffness = 0, damping = 0;
  };
  StepBound end_step(Blocks& B, const std::vector<double>& joint_bound);

  // Splits renumber the blocks: the pairs this rank books as records, and, on the new model,
  // the records of all ranks with the old block numbers mapped to the new ones (-1: split, the
  // pair is dropped and found again). Pairs that stay keep their springs' state.
  std::vector<double> export_pairs() const;
  void import_pairs(const Blocks& B, const std::vector<double>& records,
                    const std::vector<int>& old_to_new);

  // Figures for summary.json and tests.
  std::size_t n_candidates() const { return pairs_.size(); }  // pairs of this rank
  std::size_t n_touching() const;                             // of them, in contact now
  std::size_t n_loose_blocks() const { return loose_list_.size(); }  // global, at the last rebuild
  unsigned long n_rebuilds() const { return n_rebuilds_; }
  unsigned long n_touching_total() const;  // collective: pairs in contact now, global (each once)
  double damping_ratio() const { return restitution_xi_; }
  // What the springs of the pairs this rank books hold after the last step, J.
  void add_stored_energy(TiledSum& e) const;
  // Collective: pairs first seen already overlapping (each once), and the deepest overlap, m.
  std::pair<unsigned long, double> initial_overlaps() const;
  double margin() const { return margin_; }
  double memory_bytes() const;

 private:
  struct Pair {
    int i, j;  // i a block; j a block > i, or -1 - side for a fixed side
    ContactSprings springs;
    ContactShear shear;
    double q_prev[12];  // dashpot forces and moments of the last step on B and A, for the ledger
    bool touching;
    bool seen;    // evaluated since it became a candidate
    bool placed;  // released by release_all_joints: the blocks were placed, their overlap is meant
    // Overlap the pair already had when it was first seen (the paper's joints let a block sink
    // into an edge or corner neighbour it shares no joint with, or turn a corner into the
    // neighbour it slid past): the springs push back only beyond it, and it shrinks as the
    // blocks part (LS-DYNA's IGNORE = 1), so no energy appears out of nothing when detection
    // takes such a pair on.
    double offset;
    double elastic;  // in its springs after the last step, J
  };
  void build_grid(Blocks& B);
  void bin(int b, const Blocks& B);
  void unbin(int b);
  void find_candidates(const Blocks& B);
  void exchange_partners(Blocks& B);
  // How far b's corners can have gone since the position xr and orientation qr (a bound).
  double travel(int b, const Blocks& B, const double* xr, const double* qr) const;
  double moved(int b, const Blocks& B) const;      // since it was binned
  double travelled(int b, const Blocks& B) const;  // from its start
  bool joined(int i, int j) const;
  ContactSprings springs_of(const Blocks& B, int i, int j) const;

  const DemConfig& config_;
  const Partition& partition_;
  std::function<std::array<double, 2>(double)> springs_;
  double margin_ = 0;        // m
  double restitution_xi_ = 0;
  bool built_ = false;
  bool released_since_rebuild_ = false;
  std::vector<std::uint8_t> loose_;       // every block, on every rank
  std::vector<int> loose_list_;           // the same as a list
  std::vector<int> newly_loose_;          // owned blocks loose since the last rebuild
  std::vector<double> bin_x_, bin_q_;     // where and how each block was binned
  std::vector<double> box_;               // its inflated box there (min 3, max 3)
  std::vector<double> radius_;            // centre to corner, m
  std::vector<double> min_half_;          // smallest half extent, m
  std::vector<double> level_cell_;        // cell size per level, m
  struct CellRange {
    int level;
    int lo[3], hi[3];
  };
  std::vector<CellRange> cells_of_;
  std::vector<std::unordered_map<std::uint64_t, std::vector<int>>> grid_;  // per level
  std::vector<std::uint64_t> joints_;       // pair keys of the joints, sorted
  std::unordered_set<std::uint64_t> released_, placed_;
  std::vector<Pair> pairs_;                 // this rank's, sorted by (i, j)
  // Partners: per rank, the owned blocks it needs and the blocks it sends us (sorted).
  std::vector<std::vector<int>> send_, recv_;
  std::vector<std::vector<double>> send_buf_, recv_buf_;
  unsigned long n_rebuilds_ = 0;
  unsigned long n_overlapping_ = 0;  // pairs of this rank first seen overlapping
  double max_overlap_ = 0;           // the deepest of them, m
  std::vector<double> bound_k_, bound_c_;  // per block, this step's contact rates
  std::vector<int> bound_blocks_;
};

}  // namespace blastfield::dem
