// Blocks that split during a run (issue 3; paper eq. 4-5).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dem/vec3.h"
#include "scene_loader.h"

using blastfield::testing::load_dem;
namespace dem = blastfield::dem;

namespace {
struct Totals {
  double mass;
  dem::V3 momentum, angular_momentum;  // about the origin
};
Totals totals(const dem::DemModel& model) {
  const auto& B = model.blocks();
  Totals t{0, {0, 0, 0}, {0, 0, 0}};
  for (std::size_t b = 0; b < B.n; ++b) {
    const dem::V3 x = dem::load3(&B.x[3 * b]), v = dem::load3(&B.v[3 * b]);
    t.mass += B.mass[b];
    t.momentum = t.momentum + B.mass[b] * v;
    t.angular_momentum = t.angular_momentum + dem::load3(&B.L[3 * b]) + B.mass[b] * dem::cross(x, v);
  }
  return t;
}
double rel(const dem::V3& a, const dem::V3& b) {
  return std::sqrt(dem::dot(a - b, a - b) / dem::dot(b, b));
}
int worst_level_jump(const dem::DemModel& model) {
  const auto& C = model.contacts();
  const auto& B = model.blocks();
  int worst = 0;
  for (std::size_t c = 0; c < C.n; ++c)
    if (C.j[c] >= 0) worst = std::max(worst, std::abs(B.level[C.i[c]] - B.level[C.j[c]]));
  return worst;
}
}  // namespace

// Reference: a split into 8 similar children that take the parent's rigid motion conserves
// mass, linear and angular momentum exactly (parallel-axis theorem); 1e-12 relative. Here every
// block also spins on its own, so the angular momentum has spin and orbital parts.
void split_conserves(const std::vector<std::string>& extra, std::size_t min_new, bool level_rule) {
  std::vector<std::string> sets = {"Initial state/Velocity=1,-2,0.5",
                                   "Initial state/Angular velocity=0.3,0.2,-0.4", "Load 1/Amplitude=1e6"};
  sets.insert(sets.end(), extra.begin(), extra.end());
  auto model = load_dem("inputs/verification/dem_energy_conservation.prm", sets);
  for (int s = 0; s < 13; ++s) model->step();  // the pulse has loaded the joints
  const Totals t0 = totals(*model);
  const std::size_t n0 = model->n_blocks();
  const std::size_t n1 = model->split_blocks({0, 43, 100, 215});
  const Totals t1 = totals(*model);
  EXPECT_GE(n1, n0 + min_new);
  EXPECT_NEAR(t1.mass / t0.mass, 1.0, 1e-12);
  EXPECT_LT(rel(t1.momentum, t0.momentum), 1e-12);
  EXPECT_LT(rel(t1.angular_momentum, t0.angular_momentum), 1e-12);
  if (level_rule) EXPECT_LE(worst_level_jump(*model), 1);
  for (int s = 0; s < 200; ++s) model->step();
  EXPECT_FALSE(model->has_non_finite());
}

TEST(DemSplit, SplitConservesMassAndMomentum) { split_conserves({}, 4 * 7, true); }

// The same for Voronoi blocks (Blocks/Geometry = voronoi): each splits into the Voronoi cells of
// up to 8 seeds inside it (no level rule there).
TEST(DemSplit, VoronoiSplitConservesMassAndMomentum) {
  split_conserves({"Blocks/Geometry=voronoi", "Rock/Elasticity=isotropic"}, 4 * 4, false);
}

// Reference: the energy ledger (kinetic + elastic + dissipated - work) stays constant through a
// split of blocks whose joints carry the stresses of a passing pulse: the kinetic energy is
// carried over exactly, the elastic energy the stress transfer changes is booked. 1e-4 of the
// energy in play over 400 steps after the split.
void ledger_through_a_split(const std::vector<std::string>& extra) {
  std::vector<std::string> sets = {"Initial state/Velocity=1,-2,0.5", "Load 1/Amplitude=1e6"};
  sets.insert(sets.end(), extra.begin(), extra.end());
  auto model = load_dem("inputs/verification/dem_energy_conservation.prm", sets);
  for (int s = 0; s < 12; ++s) model->step();
  model->request_energy();
  model->step();
  const double before_total = model->energy().total();
  model->split_blocks({0, 43, 100, 200, 215});
  double scale = 0, worst = 0;
  for (int s = 0; s < 400; ++s) {
    model->request_energy();
    model->step();
    const auto e = model->energy();
    scale = std::max(scale, std::fabs(e.kinetic) + std::fabs(e.elastic) + std::fabs(e.external));
    worst = std::max(worst, std::fabs(e.total() - before_total));
  }
  EXPECT_FALSE(model->has_non_finite());
  EXPECT_LT(worst / scale, 1e-4) << "energy ledger through the split";
  std::printf("ledger imbalance through the split %.2e of %.4g J\n", worst / scale, scale);
}

TEST(DemSplit, EnergyLedgerStaysBalancedThroughASplit) { ledger_through_a_split({}); }
TEST(DemSplit, VoronoiEnergyLedgerStaysBalancedThroughASplit) {
  ledger_through_a_split({"Blocks/Geometry=voronoi", "Rock/Elasticity=isotropic"});
}

// Property: after any sequence of splits, face neighbours differ by at most one level and the
// mass is that of the domain.
TEST(DemSplit, LevelRuleHoldsAfterRandomSplitSequences) {
  std::mt19937 rng(7);
  auto model = load_dem("inputs/verification/dem_energy_conservation.prm",
                        {"Blocks/Subdivisions=3,3,3", "Blocks/Domain max=3,3,3",
                         "Load 1/Region max=1,1.5,3"});
  const double mass = totals(*model).mass;
  int max_level = 0;
  for (int round = 0; round < 8; ++round) {
    std::vector<int> pick;
    for (int k = 0; k < 3; ++k) pick.push_back(int(rng() % model->n_blocks()));
    model->split_blocks(pick);
    for (int s = 0; s < 3; ++s) model->step();
    ASSERT_LE(worst_level_jump(*model), 1) << "round " << round;
    EXPECT_NEAR(totals(*model).mass / mass, 1.0, 1e-12);
    for (int l : model->blocks().level) max_level = std::max(max_level, l);
  }
  EXPECT_GE(max_level, 3);
}

// Self splitting at run time: around a charge in 1 m blocks, the loaded joints make their
// blocks split (up to the level limit), the level rule holds and the run stays sound.
TEST(DemSplit, BlocksSplitByThemselvesAroundACharge) {
  auto model = load_dem("inputs/paper/cavity_pressure_unrefined.prm",
                        {"Self splitting/Enabled=true", "Self splitting/Maximum level=2",
                         "Damping/Contact damping ratio=0"});
  const std::size_t n0 = model->n_blocks();
  while (model->time() < 2e-4) model->step();
  EXPECT_GE(model->topology_version(), 1u);
  EXPECT_GT(model->n_blocks(), n0);
  EXPECT_LE(worst_level_jump(*model), 1);
  int deepest = 0;
  for (int l : model->blocks().level) deepest = std::max(deepest, l);
  EXPECT_EQ(deepest, 2) << "the level limit holds";
  EXPECT_FALSE(model->has_non_finite());
}

// Reference: a block inside a rock mass under a uniform, hydrostatic compression p is in
// equilibrium; split, its 8 children must stay so. The new inner joints start with the parent's
// mean stress (here exactly -p on every face), so nothing moves: after 50 steps the children's
// speed is round-off (below 1e-9 of p / (rho c_p), the speed a stress p would give), and every
// inner joint carries p A. Unloaded inner joints would shoot each child inwards at ~p / (rho c_p).
TEST(DemSplit, SplitKeepsAUniformlyStressedBlockInEquilibrium) {
  auto model = load_dem("inputs/verification/dem_energy_conservation.prm",
                        {"Boundaries/xmin=fixed", "Boundaries/xmax=fixed", "Boundaries/ymin=fixed",
                         "Boundaries/ymax=fixed", "Boundaries/zmin=fixed", "Load 1/History=step",
                         "Load 1/Amplitude=10e6", "Load 1/Region max=6,6,6"});
  // p on every joint and wall, and on the free top as a load: the whole mass is in equilibrium
  const double p = 10e6;
  auto& C = model->contacts();
  for (std::size_t c = 0; c < C.n; ++c)
    for (int k = 0; k < 4; ++k) C.delta[4 * c + k] = -p * C.area[c] / C.kn[c];
  const int centre = model->locate({3.5, 3.5, 3.5});  // inside: all 6 faces on neighbours
  const std::size_t n0 = model->n_blocks();
  model->split_blocks({centre});
  ASSERT_EQ(model->n_blocks(), n0 + 7);
  for (int s = 0; s < 50; ++s) model->step();
  const auto& B = model->blocks();
  double vmax = 0;
  for (std::size_t b = 0; b < B.n; ++b)
    if (B.level[b] == 1) vmax = std::max(vmax, std::sqrt(dem::dot(dem::load3(&B.v[3 * b]), dem::load3(&B.v[3 * b]))));
  const double v_ref = p / (2400 * 3000.0);
  EXPECT_LT(vmax, 1e-9 * v_ref) << "children's speed after the split";
  int inner = 0;
  const auto& Cn = model->contacts();
  for (std::size_t c = 0; c < Cn.n; ++c) {
    if (Cn.j[c] < 0 || B.level[Cn.i[c]] != 1 || B.level[Cn.j[c]] != 1) continue;
    ++inner;
    for (int k = 0; k < 4; ++k)
      EXPECT_NEAR(-Cn.kn[c] * Cn.delta[4 * c + k], p * Cn.area[c], 1e-9 * p * Cn.area[c]);
  }
  EXPECT_EQ(inner, 12) << "the 12 joints inside the split block";
}
