// MPI distribution of the DEM: contiguous ranges of blocks per rank (blocks are numbered in
// deal.II cell order, so ranges are compact slabs), each rank computing the contacts that touch
// its blocks, and exchanging the motion of ghost blocks after every step. Forces on a block are
// summed in global contact order on every rank, so any number of ranks gives the same bits. The
// ranges start on whole tiles of blocks (a number of blocks that depends on the block count
// only), so that the ledger's sums per tile are the same on any partition (dem/tiled_sum.h).
#pragma once

#include <mpi.h>

#include <initializer_list>
#include <utility>
#include <vector>

namespace blastfield::dem {

class Partition {
 public:
  // `pairs` lists (i, j) of every contact (j < 0: wall).
  Partition(MPI_Comm comm, std::size_t n_blocks, const std::vector<int>& i,
            const std::vector<int>& j);

  int rank() const { return rank_; }
  int n_ranks() const { return n_ranks_; }
  MPI_Comm comm() const { return comm_; }
  int owner(int block) const;
  bool owns(int block) const { return block >= begin_ && block < end_; }
  int begin() const { return begin_; }
  int end() const { return end_; }
  // Blocks b and c share a tile if b >> tile_shift() == c >> tile_shift(); a tile lies on one rank.
  int tile_shift() const { return tile_shift_; }
  // Contacts (indices into the global list) that this rank computes.
  const std::vector<int>& local_contacts() const { return local_contacts_; }

  // Sends the owned values of the ghost blocks other ranks need; `stride` doubles per block.
  // Each field: (array, doubles per block).
  void exchange(std::initializer_list<std::pair<std::vector<double>*, int>> fields) const;
  // The same for other lists (the partners of new contacts): send[r] are owned blocks rank r
  // needs, recv[r] the blocks rank r sends (both sorted, one list per rank, empty if none).
  void exchange(const std::vector<std::vector<int>>& send, const std::vector<std::vector<int>>& recv,
                std::initializer_list<std::pair<std::vector<double>*, int>> fields) const;
  // Makes every rank's copy of a per-block field (`stride` doubles per block) complete, with
  // each block's values from its owner. Collective.
  void gather_all(std::vector<double>& field, int stride) const;
  // Every rank's `mine`, concatenated in rank order, on every rank. Collective.
  std::vector<double> gather_records(const std::vector<double>& mine) const;

 private:
  MPI_Comm comm_;
  int rank_ = 0, n_ranks_ = 1;
  int begin_ = 0, end_ = 0;
  int tile_shift_ = 0;
  std::vector<int> starts_;
  std::vector<int> local_contacts_;
  std::vector<int> neighbours_;
  std::vector<std::vector<int>> send_, recv_;
  mutable std::vector<std::vector<double>> send_buf_, recv_buf_;
};

}  // namespace blastfield::dem
