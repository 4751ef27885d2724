#include "dem/crater.h"

#include <algorithm>
#include <cmath>

namespace blastfield::dem {

CraterMeasure measure_crater(const std::vector<SurfaceBlock>& surface,
                             const std::array<double, 3>& charge, double z_top,
                             double uplift_fraction) {
  CraterMeasure m;
  m.burden = z_top - charge[2];
  m.threshold = uplift_fraction * m.burden;
  double area = 0;
  for (const auto& b : surface) {
    m.peak_uplift = std::max(m.peak_uplift, b.u[2]);
    if (!(b.u[2] >= m.threshold)) continue;
    area += b.area;
    ++m.blocks;
    m.reach = std::max(m.reach, std::hypot(b.x0[0] - charge[0], b.x0[1] - charge[1]));
  }
  m.radius = std::sqrt(area / M_PI);
  return m;
}

}  // namespace blastfield::dem
