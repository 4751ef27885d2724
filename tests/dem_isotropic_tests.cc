// The isotropic rock (Rock/Elasticity = isotropic, issue 11): intact blocks behave as the
// isotropic elastic solid. References: the continuum's stress C : eps (C11 = lambda + 2 mu,
// C12 = lambda, C44 = mu) and its P and S speeds sqrt((lambda + 2 mu)/rho), sqrt(mu/rho) in
// every direction; conservation of energy and momentum; the critical step.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dem/vec3.h"
#include "scene_loader.h"
#include "free_motion.h"
#include "tension_bar.h"

using blastfield::testing::load_dem;
namespace dem = blastfield::dem;

namespace {

// A free, weightless cube of n^3 blocks of 1 m with unbreakable joints.
std::unique_ptr<dem::DemModel> cube(int n, double nu, const std::string& elasticity,
                                    std::vector<std::string> extra = {}) {
  std::vector<std::string> sets = {"Blocks/Domain max=" + std::to_string(n) + "," +
                                       std::to_string(n) + "," + std::to_string(n),
                                   "Blocks/Subdivisions=" + std::to_string(n) + "," +
                                       std::to_string(n) + "," + std::to_string(n),
                                   "Rock/Poisson's ratio=" + std::to_string(nu),
                                   "Rock/Elasticity=" + elasticity, "Load 1/Amplitude=0",
                                   "Load 1/Region max=2,3,100"};
  sets.insert(sets.end(), extra.begin(), extra.end());
  return load_dem("inputs/verification/dem_energy_conservation.prm", sets);
}

// Puts every block at the displacement u(x0) and rotation phi(x0) in one step (the joints see
// exactly those increments), and returns with the joint forces of that state in blocks().f, m.
template <typename Field>
void impose(dem::DemModel& model, Field field) {
  auto& B = model.blocks();
  const double dt = model.time_step();
  for (std::size_t b = 0; b < B.n; ++b) {
    std::array<double, 6> um = field(&B.x0[3 * b]);
    for (int d = 0; d < 3; ++d) B.v[3 * b + d] = um[d] / dt, B.w[3 * b + d] = um[3 + d] / dt;
    const dem::V3 w{um[3] / dt, um[4] / dt, um[5] / dt};
    dem::store3(&B.L[3 * b], dem::V3{B.inertia[3 * b] * w.x, B.inertia[3 * b + 1] * w.y,
                                     B.inertia[3 * b + 2] * w.z});
  }
  model.step();
}

// The blocks' rotations brought to their own (quasi-static) balance for the translations
// imposed, as the acoustic waves have them (rotation is the lattice's fast mode): Jacobi sweeps
// phi += K_rr^-1 M with the diagonal rotational stiffness k_rot of a block, measured once.
void relax_rotations(dem::DemModel& model, const std::array<double, 3>& k_rot, int sweeps) {
  auto& B = model.blocks();
  for (int s = 0; s < sweeps; ++s) {
    const std::vector<double> M = B.m;
    std::vector<double> dphi(3 * B.n);
    for (std::size_t b = 0; b < B.n; ++b)
      for (int d = 0; d < 3; ++d) dphi[3 * b + d] = M[3 * b + d] / k_rot[d];
    std::size_t b = 0;
    impose(model, [&](const double*) {
      const double* p = &dphi[3 * b++];
      return std::array<double, 6>{0, 0, 0, p[0], p[1], p[2]};
    });
  }
}

bool interior(const double* x0, int n, double depth) {
  for (int d = 0; d < 3; ++d)
    if (x0[d] < depth || x0[d] > n - depth) return false;
  return true;
}

}  // namespace

// A uniformly strained block mass carries the continuum's stress sigma = lambda tr(eps) I +
// 2 mu eps, laterally confined compression included (sigma_xx / sigma_zz = nu / (1 - nu)),
// to 1e-6, and its interior blocks are in equilibrium. The paper's lattice, for contrast, has
// no lateral stress at all (C12 = 0).
TEST(DemIsotropic, UniformStrainCarriesTheContinuumStress) {
  const int n = 8;
  const double e0 = 1e-8;
  const std::array<std::array<double, 9>, 3> strains = {{
      {0, 0, 0, 0, 0, 0, 0, 0, -e0},                          // uniaxial (confined) along z
      {0, e0, 0, e0, 0, 0, 0, 0, 0},                          // pure shear xy
      {e0, 0.3 * e0, -0.2 * e0, 0.3 * e0, -0.5 * e0, 0.1 * e0, -0.2 * e0, 0.1 * e0, 0.7 * e0},
  }};
  for (const double nu : {0.0, 0.25, 0.45}) {
    for (const auto& eps : strains) {
      auto model = cube(n, nu, "isotropic");
      const auto& rock = model->config().rock;
      const double lam = rock.lambda(), mu = rock.mu();
      impose(*model, [&](const double* x) {
        std::array<double, 6> u{0, 0, 0, 0, 0, 0};
        for (int p = 0; p < 3; ++p)
          for (int q = 0; q < 3; ++q) u[p] += eps[3 * p + q] * x[q];
        return u;
      });
      const auto sigma = model->block_stress();
      const auto& B = model->blocks();
      const double tr = eps[0] + eps[4] + eps[8];
      double scale = 0, worst = 0, worst_force = 0;
      std::array<double, 9> expected;
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) {
          expected[3 * p + q] = (p == q ? lam * tr : 0) + 2 * mu * eps[3 * p + q];
          scale = std::max(scale, std::fabs(expected[3 * p + q]));
        }
      int counted = 0;
      for (int b = model->partition().begin(); b < model->partition().end(); ++b) {
        if (!interior(&B.x0[3 * b], n, 2)) continue;
        ++counted;
        for (int k = 0; k < 9; ++k)
          worst = std::max(worst, std::fabs(sigma[9 * b + k] - expected[k]) / scale);
        worst_force = std::max(worst_force, std::sqrt(dem::dot(dem::load3(&B.f[3 * b]),
                                                               dem::load3(&B.f[3 * b]))) / scale);
      }
      MPI_Allreduce(MPI_IN_PLACE, &worst, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
      MPI_Allreduce(MPI_IN_PLACE, &worst_force, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
      MPI_Allreduce(MPI_IN_PLACE, &counted, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
      EXPECT_EQ(counted, 64);
      EXPECT_LT(worst, 1e-6) << "nu " << nu << ": stress against C : eps";
      EXPECT_LT(worst_force, 1e-6) << "nu " << nu << ": net force on an interior block / (sigma 1 m^2)";
      if (eps[8] != 0 && eps[0] == 0) {
        const int b = model->locate({n / 2 + 0.5, n / 2 + 0.5, n / 2 + 0.5});
        if (b >= 0 && model->owns(b)) {
          std::printf("nu %.2f, confined compression: sigma_xx / sigma_zz = %.9f (nu/(1-nu) %.9f)\n",
                      nu, sigma[9 * b] / sigma[9 * b + 8], nu / (1 - nu));
          EXPECT_NEAR(sigma[9 * b] / sigma[9 * b + 8], nu / (1 - nu), 1e-6);
        }
      }
    }
  }
  // The paper's lattice: no lateral stress under confined compression.
  auto lattice = cube(n, 0.25, "lattice");
  impose(*lattice, [&](const double* x) { return std::array<double, 6>{0, 0, -e0 * x[2], 0, 0, 0}; });
  const auto sigma = lattice->block_stress();
  const int b = lattice->locate({n / 2 + 0.5, n / 2 + 0.5, n / 2 + 0.5});
  if (b >= 0 && lattice->owns(b)) EXPECT_LT(std::fabs(sigma[9 * b] / sigma[9 * b + 8]), 1e-6);
}

// P and S speeds along the block axes, the face diagonals and the body diagonals, within 2% of
// the continuum's for nu = 0, 0.25, 0.45: a plane wave of 24 blocks' wavelength (u = a p cos k.x,
// the blocks turned by the continuum's rotation curl u / 2) is put on the lattice, and the joint
// forces on the interior blocks give omega^2 = -F.p / (m a cos k.x), c = omega / |k|.
TEST(DemIsotropic, WaveSpeedsInEveryDirection) {
  const int n = 16;
  const double a = 1e-9, wavelength = 24, k = 2 * M_PI / wavelength;
  const double s2 = std::sqrt(0.5), s3 = std::sqrt(1.0 / 3);
  struct Direction {
    const char* name;
    dem::V3 d, s1, s2;  // direction and the two S polarisations
  };
  const Direction dirs[] = {
      {"axis", {1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
      {"face diagonal", {s2, s2, 0}, {s2, -s2, 0}, {0, 0, 1}},
      {"body diagonal", {s3, s3, s3}, {s2, -s2, 0}, {1 / std::sqrt(6.0), 1 / std::sqrt(6.0), -2 / std::sqrt(6.0)}},
  };
  for (const std::string elasticity : {"isotropic", "lattice"}) {
    for (const double nu : {0.0, 0.25, 0.45}) {
      if (elasticity == "lattice" && nu != 0.25) continue;
      for (const auto& dir : dirs) {
        for (int wave = 0; wave < 3; ++wave) {
          const dem::V3 p = wave == 0 ? dir.d : (wave == 1 ? dir.s1 : dir.s2);
          auto model = cube(n, nu, elasticity);
          std::array<double, 3> k_rot;
          {
            auto probe = cube(n, nu, elasticity);
            const int centre_block = probe->locate({n / 2 + 0.5, n / 2 + 0.5, n / 2 + 0.5});
            for (int d = 0; d < 3; ++d) {
              auto one = cube(n, nu, elasticity);
              int b = 0;
              impose(*one, [&](const double*) {
                std::array<double, 6> u{0, 0, 0, 0, 0, 0};
                if (b++ == centre_block) u[3 + d] = 1e-9;
                return u;
              });
              k_rot[d] = -one->blocks().m[3 * centre_block + d] / 1e-9;
            }
          }
          const auto& rock = model->config().rock;
          const double c_ref = wave == 0 ? rock.p_wave_speed() : rock.s_wave_speed();
          const dem::V3 kv = k * dir.d;
          const dem::V3 kxp = dem::cross(kv, p);
          const dem::V3 centre{n / 2.0, n / 2.0, n / 2.0};
          impose(*model, [&](const double* x) {
            const double phase = dem::dot(kv, dem::load3(x) - centre);
            const dem::V3 u = (a * std::cos(phase)) * p;
            const dem::V3 phi = (-0.5 * a * std::sin(phase)) * kxp;  // curl u / 2
            return std::array<double, 6>{u.x, u.y, u.z, phi.x, phi.y, phi.z};
          });
          relax_rotations(*model, k_rot, 6);
          const auto& B = model->blocks();
          double num[2] = {0, 0};  // sum -F.p cos, sum m a cos^2
          double along = 0, across = 0, moment = 0, force = 0;
          for (int b = model->partition().begin(); b < model->partition().end(); ++b) {
            if (!interior(&B.x0[3 * b], n, 5)) continue;
            const double cs = std::cos(dem::dot(kv, dem::load3(&B.x0[3 * b]) - centre));
            const dem::V3 F = dem::load3(&B.f[3 * b]);
            num[0] -= dem::dot(F, p) * cs;
            num[1] += B.mass[b] * a * cs * cs;
            const dem::V3 Fp = F - dem::dot(F, p) * p;
            along += std::fabs(dem::dot(F, p)), across += std::sqrt(dem::dot(Fp, Fp));
            const dem::V3 M = dem::load3(&B.m[3 * b]);
            moment = std::max(moment, std::sqrt(dem::dot(M, M)));  // about a 1 m block
            force = std::max(force, std::sqrt(dem::dot(F, F)));
          }
          MPI_Allreduce(MPI_IN_PLACE, num, 2, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
          const double c = std::sqrt(num[0] / num[1]) / k;
          const double err = c / c_ref - 1;
          std::printf("%-9s nu %.2f %-13s %s: c / c_continuum = %.4f (force across p / along %.1e,"
                      " moment / (force x 1 m) %.1e)\n",
                      elasticity.c_str(), nu, dir.name, wave == 0 ? "P " : (wave == 1 ? "S1" : "S2"),
                      c / c_ref, along > 0 ? across / along : 0.0, moment / force);
          // The continuum's rotation is the blocks' own balance: no moment is left on them.
          EXPECT_LT(moment / force, 1e-3);
          if (elasticity == "isotropic") {
            EXPECT_LT(std::fabs(err), 0.02) << dir.name << " wave " << wave << " nu " << nu;
          } else if (wave == 0 && dir.name[0] == 'b') {
            // The lattice's P wave along the body diagonal: C12 = 0 makes it clearly slow.
            EXPECT_LT(c / c_ref, 0.95);
          }
        }
      }
    }
  }
}

// Energy: a free cube without damping, kinetic + elastic (joints and volumetric) constant to
// the level of dem.energy_conservation over 10^4 steps after a load pulse; momentum: the
// forces sum to zero (to round-off of the largest force).
TEST(DemIsotropic, ConservesEnergyAndMomentum) {
  auto model = load_dem("inputs/verification/dem_energy_conservation.prm",
                        {"Rock/Elasticity=isotropic", "Rock/Poisson's ratio=0.3"});
  while (model->time() < 0.0025) model->step();  // the pulse
  blastfield::testing::expect_conserved(blastfield::testing::run_free(*model, 10000), "isotropic nu 0.3, 10^4 steps");
  EXPECT_EQ(model->n_broken_points(), 0u);
}

// The critical step stays a safe bound with the volumetric coupling: at exactly dt_crit the
// P-wave column at nu = 0.45 (the coupling at its stiffest) stays stable with a closing ledger.
TEST(DemIsotropic, StableAtTheCriticalStep) {
  for (const double nu : {0.25, 0.45}) {
    auto model = load_dem("inputs/verification/dem_p_wave.prm",
                          {"End time=0.02", "Rock/Elasticity=isotropic",
                           "Rock/Poisson's ratio=" + std::to_string(nu)});
    model->set_time_step(model->critical_time_step());
    for (int s = 0; s < 2000; ++s) model->step();
    model->request_energy();
    model->step();
    const auto e = model->energy();
    EXPECT_FALSE(model->has_non_finite());
    EXPECT_LT(std::fabs(e.total()) / e.external, 1e-9) << "nu " << nu;
  }
}

// Breaking: the tension bar of dem.tension_bar with the isotropic rock breaks at its tensile
// strength judged on the face's whole normal force (springs and volumetric), and the broken
// joint then carries nothing: its blocks have dropped their volumetric stress.
TEST(DemIsotropic, JointBreaksAtItsStrengthAndThenCarriesNothing) {
  auto model = load_dem("inputs/verification/dem_tension_bar.prm", {"Rock/Elasticity=isotropic"});
  const double A = 1.0, sigma_t = 2e6;
  const auto r = blastfield::testing::pull_bar_apart(*model);
  ASSERT_GE(r.broken_contact, 0) << "no joint broke";
  EXPECT_NEAR(r.load_at_break / (sigma_t * A), 1.0, 0.01);
  EXPECT_LE(r.max_tension_after, 1e-9 * sigma_t * A) << "a broken joint must carry no tension";
}

// Self splitting/Criterion = block stress: a block splits when its mean stress reaches the
// strength fraction of the rock's Mohr-Coulomb strength on its worst plane, whatever the axes.
// Pure shear tau in the x-y plane puts (s1 - s3)/2 = tau at zero mean stress, against
// c cos(phi): every interior block splits at 1.1 x 0.8 c cos(phi), none at 0.9 x; the same
// shear rotated by 45 degrees (principal stresses along x and y, no shear on any face) too
// (joints strong in tension, so that none breaks: the faces along x carry tau in tension).
TEST(DemIsotropic, BlockStressSplitCriterionSeesTheWorstPlane) {
  const int n = 8;
  const double c = 1e6, phi = 30 * M_PI / 180, f = 0.8;
  for (const bool rotated : {false, true}) {
    for (const double factor : {0.9, 1.1}) {
      auto model = cube(n, 0.25, "isotropic",
                        {"Self splitting/Enabled=true", "Self splitting/Criterion=block stress",
                         "Rock/Cohesion=1e6", "Rock/Friction angle=30", "Rock/Tensile strength=1e7"});
      const double tau = factor * f * c * std::cos(phi), mu = model->config().rock.mu();
      const double e = tau / (2 * mu);  // eps_xy, or eps_xx = -eps_yy
      impose(*model, [&](const double* x) {
        return rotated ? std::array<double, 6>{e * x[0], -e * x[1], 0, 0, 0, 0}
                       : std::array<double, 6>{e * x[1], e * x[0], 0, 0, 0, 0};
      });
      const auto split = model->blocks_to_split();
      const auto& B = model->blocks();
      int n_interior = 0, marked = 0;
      for (std::size_t b = 0; b < B.n; ++b) {
        if (!interior(&B.x0[3 * b], n, 2)) continue;
        ++n_interior;
        marked += std::count(split.begin(), split.end(), int(b)) > 0;
      }
      EXPECT_EQ(n_interior, 64);
      EXPECT_EQ(marked, factor > 1 ? 64 : 0) << (rotated ? "principal axes along x, y" : "shear on the faces")
                                              << ", " << factor << " x the threshold";
      EXPECT_EQ(model->n_broken_points(), 0u);
    }
  }
}
