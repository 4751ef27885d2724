// The ledger's sums against sums whose exact value is known: io::RunningSum (compensated) and
// io::ExactSum (exact, order-free).
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <vector>

#include "io/energy.h"
#include "io/exact_sum.h"

using blastfield::io::RunningSum;

// 10^7 equal terms, the ledger's many small increments: the exact sum is N x, within one
// rounding of the product. Plain summation is off by far more, which shows the test can fail.
TEST(RunningSum, ManySmallTermsStayWithinARounding) {
  const long n = 10000000;
  const double x = 0.1, exact = double(n) * x;
  RunningSum s;
  double plain = 0;
  for (long k = 0; k < n; ++k) s.add(x), plain += x;
  EXPECT_LE(std::fabs(s.value() - exact), 2 * DBL_EPSILON * exact);
  EXPECT_GT(std::fabs(plain - exact), 1e4 * DBL_EPSILON * exact);
}

// A term larger than the sum so far (Neumaier's case, which Kahan's form loses): 1 + 1e100 +
// 1 - 1e100 = 2 exactly.
TEST(RunningSum, ATermLargerThanTheSum) {
  RunningSum s;
  for (const double x : {1.0, 1e100, 1.0, -1e100}) s.add(x);
  EXPECT_EQ(s.value(), 2.0);
}

// io::ExactSum, the ledger's order-free sum (the same bits on any number of ranks).
namespace {
using blastfield::io::ExactSum;

// Terms over 80 decades with both signs, in a fixed pseudo-random order.
std::vector<double> wide_terms(std::size_t n) {
  std::vector<double> x(n);
  std::uint64_t s = 12345;
  for (auto& v : x) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    const double u = double(s >> 11) / 9007199254740992.0;  // [0, 1)
    const double mag = std::pow(10.0, -40 + 80 * u);
    v = ((s >> 7) & 1 ? -1 : 1) * mag * (1 + u);
  }
  return x;
}
}  // namespace

// Any order, and any split into parts summed apart, gives the same bits; plain summation does
// not (which shows the test can fail).
TEST(ExactSum, OrderAndSplitDoNotChangeTheBits) {
  std::vector<double> x = wide_terms(200000);
  ExactSum forward, backward, parts[3];
  double plain_forward = 0, plain_backward = 0;
  for (std::size_t k = 0; k < x.size(); ++k) forward.add(x[k]), plain_forward += x[k];
  for (std::size_t k = x.size(); k-- > 0;) backward.add(x[k]), plain_backward += x[k];
  for (std::size_t k = 0; k < x.size(); ++k) parts[(k * 7919) % 3].add(x[k]);
  ExactSum merged = parts[2];
  merged += parts[0];
  merged += parts[1];
  EXPECT_EQ(forward.value(), backward.value());
  EXPECT_EQ(forward.value(), merged.value());
  EXPECT_NE(plain_forward, plain_backward);
}

// Against sums whose exact value is known: cancellation that plain or compensated sums lose,
// subnormals, the largest doubles, and terms that cancel to a known remainder.
TEST(ExactSum, KnownSums) {
  ExactSum a;
  for (const double x : {1e16, 1.0, -1e16, 1e-300, 1.0, -1e-300}) a.add(x);
  EXPECT_EQ(a.value(), 2.0);
  ExactSum tiny;
  for (int k = 0; k < 5; ++k) tiny.add(std::ldexp(1.0, -1074));
  EXPECT_EQ(tiny.value(), 5 * std::ldexp(1.0, -1074));
  ExactSum big;
  big.add(DBL_MAX), big.add(DBL_MAX), big.add(-DBL_MAX);
  EXPECT_EQ(big.value(), DBL_MAX);
  std::vector<double> x = wide_terms(50000);
  ExactSum c;
  for (const double v : x) c.add(v);
  c.add(-1.2345);
  for (const double v : x) c.add(-v);
  EXPECT_EQ(c.value(), -1.2345);
  ExactSum none;
  EXPECT_EQ(none.value(), 0.0);
}

// A sum of many terms of one size is the product, within the final rounding.
TEST(ExactSum, ManyEqualTerms) {
  const long n = 3000000;
  ExactSum s;
  for (long k = 0; k < n; ++k) s.add(0.1);
  EXPECT_LE(std::fabs(s.value() - double(n) * 0.1), DBL_EPSILON * double(n) * 0.1);
}

// A NaN or infinite term is not summed away: the sum says so.
TEST(ExactSum, NonFiniteTermsShow) {
  ExactSum s;
  s.add(1.0), s.add(std::nan("")), s.add(2.0);
  EXPECT_TRUE(std::isnan(s.value()));
  ExactSum t;
  t.add(1.0);
  t += s;
  EXPECT_TRUE(std::isnan(t.value()));
}
