// io::RunningSum, the ledger's compensated sum: against sums whose exact value is known.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>

#include "io/energy.h"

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
