// A sum over the DEM's blocks and contacts (a term of the energy ledger) with the same bits on any
// number of ranks. Each term is added to the tile of the block that books it (its own block, or
// a contact's block i); a tile is a run of consecutive blocks that lies wholly on one rank
// (Partition::tile_shift), and its terms arrive in the global order of blocks and contacts on
// every partition, so its plain double sum is the same bits on any partition. The tiles' sums
// then go into an exact sum (io/exact_sum.h), whose value does not depend on their order.
#pragma once

#include <vector>

#include "dem/partition.h"
#include "io/exact_sum.h"

namespace blastfield::dem {

class TiledSum {
 public:
  // Tiles of the blocks P owns (after set-up or a split), all zero.
  void reset(const Partition& P) {
    shift_ = P.tile_shift();
    first_ = P.begin() >> shift_;
    const int last = P.end() > P.begin() ? ((P.end() - 1) >> shift_) + 1 : first_;
    tiles_.assign(std::size_t(last - first_), 0.0);
  }
  // Only for a block this rank owns.
  void add(int block, double x) { tiles_[std::size_t((block >> shift_) - first_)] += x; }
  // The tiles' sums, exactly, into s; the tiles back to zero.
  void take_into(io::ExactSum& s) {
    for (double& t : tiles_) s.add(t), t = 0;
  }
  io::ExactSum take() {
    io::ExactSum s;
    take_into(s);
    return s;
  }

 private:
  int shift_ = 0, first_ = 0;
  std::vector<double> tiles_;
};

}  // namespace blastfield::dem
