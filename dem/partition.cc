#include "dem/partition.h"

#include <algorithm>
#include <set>

namespace blastfield::dem {

Partition::Partition(MPI_Comm comm, std::size_t n_blocks, const std::vector<int>& ci,
                     const std::vector<int>& cj)
    : comm_(comm) {
  MPI_Comm_rank(comm, &rank_);
  MPI_Comm_size(comm, &n_ranks_);
  // Tiles of 64 blocks once there are 64 of them, so that a rank's range is at most 32 blocks
  // off the even share; single blocks below (a tile per block costs an exact sum each).
  tile_shift_ = n_blocks >= 64 * 64 ? 6 : 0;
  const std::size_t tile = std::size_t(1) << tile_shift_;
  starts_.resize(n_ranks_ + 1);
  for (int r = 0; r <= n_ranks_; ++r) {
    const std::size_t even = (n_blocks * std::size_t(r)) / n_ranks_;
    starts_[r] = int(std::min(n_blocks, (even + tile / 2) / tile * tile));
  }
  starts_[n_ranks_] = int(n_blocks);
  begin_ = starts_[rank_];
  end_ = starts_[rank_ + 1];

  std::vector<std::set<int>> send(n_ranks_), recv(n_ranks_);
  for (std::size_t c = 0; c < ci.size(); ++c) {
    const int a = ci[c], b = cj[c];
    const int oa = owner(a), ob = b >= 0 ? owner(b) : oa;
    if (oa == rank_ || ob == rank_) local_contacts_.push_back(int(c));
    if (oa != ob) {
      if (oa == rank_) send[ob].insert(a), recv[ob].insert(b);
      if (ob == rank_) send[oa].insert(b), recv[oa].insert(a);
    }
  }
  send_.resize(n_ranks_);
  recv_.resize(n_ranks_);
  for (int r = 0; r < n_ranks_; ++r) {
    if (send[r].empty() && recv[r].empty()) continue;
    neighbours_.push_back(r);
    send_[r].assign(send[r].begin(), send[r].end());
    recv_[r].assign(recv[r].begin(), recv[r].end());
  }
  send_buf_.resize(n_ranks_);
  recv_buf_.resize(n_ranks_);
}

int Partition::owner(int block) const {
  return int(std::upper_bound(starts_.begin(), starts_.end(), block) - starts_.begin()) - 1;
}

void Partition::exchange(
    std::initializer_list<std::pair<std::vector<double>*, int>> fields) const {
  if (!neighbours_.empty()) exchange(send_, recv_, fields);
}

void Partition::exchange(const std::vector<std::vector<int>>& send,
                         const std::vector<std::vector<int>>& recv,
                         std::initializer_list<std::pair<std::vector<double>*, int>> fields) const {
  int stride = 0;
  for (const auto& f : fields) stride += f.second;
  std::vector<MPI_Request> requests;
  for (int r = 0; r < n_ranks_; ++r) {
    if (recv[r].empty()) continue;
    recv_buf_[r].resize(recv[r].size() * stride);
    requests.emplace_back();
    MPI_Irecv(recv_buf_[r].data(), int(recv_buf_[r].size()), MPI_DOUBLE, r, 17, comm_,
              &requests.back());
  }
  for (int r = 0; r < n_ranks_; ++r) {
    if (send[r].empty()) continue;
    auto& buf = send_buf_[r];
    buf.resize(send[r].size() * stride);
    double* p = buf.data();
    for (int blk : send[r])
      for (const auto& [data, n] : fields)
        for (int k = 0; k < n; ++k) *p++ = (*data)[std::size_t(blk) * n + k];
    requests.emplace_back();
    MPI_Isend(buf.data(), int(buf.size()), MPI_DOUBLE, r, 17, comm_, &requests.back());
  }
  if (requests.empty()) return;
  MPI_Waitall(int(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
  for (int r = 0; r < n_ranks_; ++r) {
    if (recv[r].empty()) continue;
    const double* p = recv_buf_[r].data();
    for (int blk : recv[r])
      for (const auto& [data, n] : fields)
        for (int k = 0; k < n; ++k) (*data)[std::size_t(blk) * n + k] = *p++;
  }
}

void Partition::gather_all(std::vector<double>& field, int stride) const {
  if (n_ranks_ == 1) return;
  std::vector<int> counts(n_ranks_), offsets(n_ranks_);
  for (int r = 0; r < n_ranks_; ++r)
    counts[r] = (starts_[r + 1] - starts_[r]) * stride, offsets[r] = starts_[r] * stride;
  MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, field.data(), counts.data(), offsets.data(),
                 MPI_DOUBLE, comm_);
}

std::vector<double> Partition::gather_records(const std::vector<double>& mine) const {
  std::vector<int> counts(n_ranks_), offsets(n_ranks_ + 1, 0);
  const int n_mine = int(mine.size());
  MPI_Allgather(&n_mine, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_);
  for (int r = 0; r < n_ranks_; ++r) offsets[r + 1] = offsets[r] + counts[r];
  std::vector<double> all(offsets[n_ranks_]);
  MPI_Allgatherv(mine.data(), n_mine, MPI_DOUBLE, all.data(), counts.data(), offsets.data(),
                 MPI_DOUBLE, comm_);
  return all;
}

}  // namespace blastfield::dem
