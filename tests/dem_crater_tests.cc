// The crater measure (issue 3; docs/paper_reproduction.md, standard crater).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dem/crater.h"

// Reference: a closed form. A surface of 1 cm blocks lifted by u(r) = A exp(-r / L) has its
// uplift above f w inside r* = L ln(A / (f w)); the crater measure's equal-area radius must
// give r* to within the block size (1%).
TEST(DemCrater, RadiusOfAnExponentialUplift) {
  const double A = 0.5, L = 0.4, w = 1.0, f = 0.02, h = 0.01;
  std::vector<blastfield::dem::SurfaceBlock> surface;
  for (int i = 0; i < 600; ++i)
    for (int j = 0; j < 600; ++j) {
      const double x = (i + 0.5) * h, y = (j + 0.5) * h;
      const double r = std::hypot(x - 3, y - 3);
      surface.push_back({{x, y, 5.0}, {0, 0, A * std::exp(-r / L)}, {0, 0, 0}, h * h, false});
    }
  const auto m = blastfield::dem::measure_crater(surface, {3, 3, 5.0 - w}, 5.0, f);
  const double expected = L * std::log(A / (f * w));
  EXPECT_NEAR(m.burden, w, 1e-12);
  EXPECT_NEAR(m.threshold, f * w, 1e-12);
  EXPECT_NEAR(m.radius / expected, 1.0, 0.01);
  EXPECT_NEAR(m.reach, expected, h);
  EXPECT_NEAR(m.peak_uplift, A, 0.01);
}
