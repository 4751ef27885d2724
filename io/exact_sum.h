// An exact sum of doubles (Kulisch's long accumulator): its value does not depend on the order
// of its terms, so a ledger summed over blocks, cells or ranks gives the same bits on any number
// of ranks. Every finite double is an integer multiple of 2^-1074 below 2^1024, so a 2^-1074
// fixed-point number of 67 digits of 32 bits holds any sum of them exactly. Each digit lives in
// a signed 64-bit integer, so that 2^30 terms can be added before the carries must move up.
// value() rounds the exact sum once (within an ulp); a non-finite term makes it NaN.
#pragma once

#include <mpi.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace blastfield::io {

class ExactSum {
 public:
  void add(double x) {
    if (x == 0) return;
    std::uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    const int e = int((bits >> 52) & 0x7ff);
    if (e == 0x7ff) {
      finite_ = 0;
      return;
    }
    std::uint64_t m = bits & ((std::uint64_t(1) << 52) - 1);
    if (e != 0) m |= std::uint64_t(1) << 52;
    // |x| = m 2^(p - 1074): the lowest bit of m is bit p of the fixed-point number.
    const int p = e != 0 ? e - 1 : 0;
    const int k = p >> 5;
    const int sh = p & 31;
    const std::uint64_t w = m << sh;  // bits 0-63 of m 2^sh (< 2^85), modulo 2^64
    const std::int64_t d0 = std::int64_t(w & 0xffffffffu), d1 = std::int64_t(w >> 32);
    const std::int64_t d2 = sh > 0 ? std::int64_t(m >> (64 - sh)) : 0;
    if (bits >> 63) {
      digit_[k] -= d0, digit_[k + 1] -= d1, digit_[k + 2] -= d2;
    } else {
      digit_[k] += d0, digit_[k + 1] += d1, digit_[k + 2] += d2;
    }
    if (++pending_ == kMaxPending) carry();
  }

  ExactSum& operator+=(const ExactSum& o) {
    ExactSum b = o;
    b.carry();
    carry();
    for (int k = 0; k < kDigits; ++k) digit_[k] += b.digit_[k];
    finite_ &= b.finite_;
    pending_ = 2;  // every digit below 2^33 in magnitude
    return *this;
  }

  ExactSum& operator-=(const ExactSum& o) {
    ExactSum b = o;
    for (auto& d : b.digit_) d = -d;
    return *this += b;
  }

  double value() const {
    if (!finite_) return std::numeric_limits<double>::quiet_NaN();
    ExactSum s = *this;
    s.carry();
    const bool negative = s.digit_[kDigits - 1] < 0;
    if (negative) {
      for (auto& d : s.digit_) d = -d;
      s.carry();
    }
    // The digits are canonical now (all but the top in [0, 2^32)), so the same sum always
    // rounds the same way: from its top three nonzero digits (96 bits), within an ulp.
    int h = kDigits - 1;
    while (h > 0 && s.digit_[h] == 0) --h;
    long double v = 0;
    for (int k = h; k >= 0 && k >= h - 2; --k)
      v += std::ldexp(static_cast<long double>(s.digit_[k]), 32 * k - 1074);
    return double(negative ? -v : v);
  }

  // Every rank's sums added, on every rank (the same bits on any number of ranks). Collective.
  static void sum_over_ranks(std::vector<ExactSum*> sums, MPI_Comm comm) {
    int n_ranks = 1;
    MPI_Comm_size(comm, &n_ranks);
    if (n_ranks == 1 || sums.empty()) return;
    std::vector<std::int64_t> buf;
    buf.reserve(sums.size() * (kDigits + 1));
    for (ExactSum* s : sums) {
      s->carry();
      buf.insert(buf.end(), s->digit_.begin(), s->digit_.end());
      buf.push_back(s->finite_ ? 0 : 1);
    }
    MPI_Allreduce(MPI_IN_PLACE, buf.data(), int(buf.size()), MPI_INT64_T, MPI_SUM, comm);
    for (std::size_t q = 0; q < sums.size(); ++q) {
      const std::int64_t* d = &buf[q * (kDigits + 1)];
      std::copy(d, d + kDigits, sums[q]->digit_.begin());
      sums[q]->finite_ = d[kDigits] == 0;
      sums[q]->carry();
    }
  }

 private:
  static constexpr int kDigits = 67;  // 2098 bits of doubles, the 85-bit span of a term, headroom
  static constexpr std::uint32_t kMaxPending = std::uint32_t(1) << 30;
  std::array<std::int64_t, kDigits> digit_{};
  std::uint32_t pending_ = 0;
  int finite_ = 1;

  // Carries moved up: every digit but the top one in [0, 2^32).
  void carry() {
    for (int k = 0; k + 1 < kDigits; ++k) {
      const std::int64_t c = digit_[k] >> 32;  // floor(digit / 2^32)
      digit_[k] -= c * (std::int64_t(1) << 32);
      digit_[k + 1] += c;
    }
    pending_ = 0;
  }
};

}  // namespace blastfield::io
