// Test helper: a free block system without damping run on after a load pulse, and how well it
// keeps kinetic + elastic energy and how closely its forces sum to zero (dem.isotropic,
// dem.polyhedron).
#pragma once

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include <cstdio>

#include "dem/dem_model.h"

namespace blastfield::testing {

struct FreeMotion {
  double energy = -1;       // kinetic + elastic at the first step, J
  double energy_drift = 0;  // largest |E - E_0| / E_0
  double force_sum = 0;     // largest |sum of forces| / largest force (1 rank only)
};

inline FreeMotion run_free(dem::DemModel& model, int steps) {
  FreeMotion r;
  const auto& B = model.blocks();
  for (int s = 0; s < steps; ++s) {
    model.request_energy();
    model.step();
    const auto e = model.energy();
    const double total = e.kinetic + e.elastic;
    if (r.energy < 0) r.energy = total;
    r.energy_drift = std::max(r.energy_drift, std::fabs(total - r.energy) / r.energy);
    if (s % 100 == 0 && model.partition().n_ranks() == 1) {
      double sum[3] = {0, 0, 0}, largest = 0;
      for (std::size_t b = 0; b < B.n; ++b)
        for (int d = 0; d < 3; ++d)
          sum[d] += B.f[3 * b + d], largest = std::max(largest, std::fabs(B.f[3 * b + d]));
      for (int d = 0; d < 3; ++d) r.force_sum = std::max(r.force_sum, std::fabs(sum[d]) / largest);
    }
  }
  return r;
}

// The run's figures printed, and checked: energy kept to 1e-6 (dem.energy_conservation's level),
// the forces' sum to 1e-12 of the largest.
inline void expect_conserved(const FreeMotion& r, const char* label) {
  std::printf("%s: energy drift %.2e, sum of forces / largest %.1e\n", label, r.energy_drift,
              r.force_sum);
  EXPECT_GT(r.energy, 1.0);
  EXPECT_LT(r.energy_drift, 1e-6);
  EXPECT_LT(r.force_sum, 1e-12);
}

}  // namespace blastfield::testing
