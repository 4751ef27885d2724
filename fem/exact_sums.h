// Sums whose value does not depend on the order of their terms, so that the far field gives the
// same bits on any number of ranks (a node's cell contributions are added in the partition's
// cell order, and across a partition boundary as owner part plus ghost part). Every term is
// rounded to a common grid g, a power of two, fine enough that all partial sums of up to
// 2^headroom_log2 terms of size at most `largest` are multiples of g below 2^53 g: such sums are
// exact, whatever their order. The rounding costs at most g/2 = largest 2^(headroom_log2 - 53) per
// term (docs/theory/fem.md section 4.2).
#pragma once

#include <cmath>

namespace blastfield::fem {

// The grid for terms of size at most `largest` (> 0), summed at most 2^headroom_log2 at a time.
inline double exact_sum_grid(double largest, int headroom_log2) {
  return std::ldexp(1.0, std::ilogb(largest) + 1 + headroom_log2 - 53);
}

// x on the grid g (a power of two: the scaling is exact; rint rounds to nearest, ties to even).
inline double on_grid(double x, double g) { return std::rint(x * (1 / g)) * g; }

}  // namespace blastfield::fem
