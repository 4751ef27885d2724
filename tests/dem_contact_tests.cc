// Contact detection (issue 11): blocks that were not joined meet through the contact law
// (dem/contact_law.h). References: the 1-D ODE of a linear spring-dashpot contact that carries
// no tension (RK4 at a fine step) and its closed-form restitution (Schwager and Poeschel 2007);
// the ballistic bounce height e^2 h0; the closed-form acceleration of a block sliding on an
// inclined plane, g (sin theta - cos theta tan phi); conservation of momentum and angular
// momentum in an impact; the leapfrog's exact energy conservation in a contact that holds.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dem/contact_law.h"
#include "dem/vec3.h"
#include "scene_loader.h"

using blastfield::testing::load_dem;
using blastfield::testing::load_scene;
namespace dem = blastfield::dem;

namespace {
constexpr double pi = 3.14159265358979323846;
const char* scene = "inputs/verification/dem_contact_block.prm";
// The contact's springs in this scene (0.1 x the joint stiffness of a 1 m face).
constexpr double kn = 0.1 * 21.6e9, ks = 0.1 * 14.4e9, mass = 2400;

// Puts block b at x, turned by the rotation vector phi, with velocity v and spin w.
void place(dem::Blocks& B, int b, dem::V3 x, dem::V3 phi, dem::V3 v, dem::V3 w) {
  double* q = &B.q[4 * b];
  q[0] = 1, q[1] = q[2] = q[3] = 0;
  dem::rotate_quaternion(q, phi);
  dem::quaternion_to_matrix(q, &B.R[9 * b]);
  dem::store3(&B.x[3 * b], x);
  dem::store3(&B.v[3 * b], v);
  dem::store3(&B.w[3 * b], w);
  const dem::V3 wb = dem::rotate_back(&B.R[9 * b], w);
  const double* I = &B.inertia[3 * b];
  dem::store3(&B.L[3 * b], dem::rotate(&B.R[9 * b], dem::V3{I[0] * wb.x, I[1] * wb.y, I[2] * wb.z}));
}

// The 1-D contact ODE m y'' = -m g + max(0, -k y - c y') for y < 0 (y: the block's bottom
// above the base), RK4 at step h from y0 at rest, until the apex after the first bounce.
double ode_apex(double y0, double k, double c, double m, double g, double h) {
  auto acc = [&](double y, double v) {
    const double f = y < 0 ? std::max(0.0, -k * y - c * v) : 0.0;
    return -g + f / m;
  };
  double y = y0, v = 0;
  bool bounced = false;
  for (long s = 0; s < 100000000L; ++s) {
    const double k1y = v, k1v = acc(y, v);
    const double k2y = v + 0.5 * h * k1v, k2v = acc(y + 0.5 * h * k1y, v + 0.5 * h * k1v);
    const double k3y = v + 0.5 * h * k2v, k3v = acc(y + 0.5 * h * k2y, v + 0.5 * h * k2v);
    const double k4y = v + h * k3v, k4v = acc(y + h * k3y, v + h * k3v);
    const double vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    y += h / 6 * (k1y + 2 * k2y + 2 * k3y + k4y);
    if (vn > 0) bounced = true;
    if (bounced && vn <= 0) return y;
    v = vn;
  }
  return -1;
}

// The DEM's apex of the block's bottom after its first bounce on the fixed base.
double dem_apex(dem::DemModel& model) {
  auto& B = model.blocks();
  bool bounced = false;
  double top = -1e300;
  for (int s = 0; s < 2000000; ++s) {
    model.step();
    const double v = B.v[2], bottom = B.x[2] - 0.5;
    if (v > 0) bounced = true;
    if (bounced) {
      top = std::max(top, bottom);
      if (v < 0) return top;
    }
  }
  return -1;
}
}  // namespace

// The restitution closed form against the ODE it comes from, without gravity: the speed after
// the contact ends (force zero) over the speed before.
TEST(DemContact, NoTensionRestitutionMatchesItsODE) {
  for (const double e : {0.2, 0.5, 0.9, 1.0}) {
    const double xi = dem::damping_ratio_for_restitution(e);
    EXPECT_NEAR(dem::no_tension_restitution(xi), e, 1e-12);
    const double k = 1, m = 1, c = 2 * xi * std::sqrt(k * m), h = 1e-5;
    double y = 0, v = -1;  // approaching at unit speed
    for (long s = 0; s < 10000000L; ++s) {
      auto acc = [&](double yy, double vv) { return std::max(0.0, -k * yy - c * vv) / m; };
      const double k1y = v, k1v = acc(y, v);
      const double k2y = v + 0.5 * h * k1v, k2v = acc(y + 0.5 * h * k1y, v + 0.5 * h * k1v);
      const double k3y = v + 0.5 * h * k2v, k3v = acc(y + 0.5 * h * k2y, v + 0.5 * h * k2v);
      const double k4y = v + h * k3v, k4v = acc(y + h * k3y, v + h * k3v);
      y += h / 6 * (k1y + 2 * k2y + 2 * k3y + k4y);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
      if (y >= 0 || (v > 0 && -k * y - c * v <= 0)) break;  // the contact has ended
    }
    EXPECT_NEAR(v, e, 2e-5) << "restitution " << e << " (xi " << xi << ")";
  }
}

// Test 1. A 1 m block dropped from 0.5 m onto the fixed base bounces to the apex of the 1-D
// ODE of its contact with gravity. The lagged dashpot makes the error first order in the step
// (measured at safety factor 0.1: -1.1%, -0.28%, -0.01% at e = 0.2, 0.5, 0.9; half the step
// halves it, checked at e = 0.2). At e = 0.9 the ballistic closed form e^2 h0 holds to 0.5%
// (gravity during the longer contacts of lower e takes 1% at e = 0.5 and 6% at 0.2 off it).
TEST(DemContact, DroppedBlockBouncesToTheRestitutionHeight) {
  const double h0 = 0.5, g = 9.81;
  auto run = [&](double e, double safety) {
    auto model = load_dem(scene, {"Contact detection/Restitution=" + std::to_string(e),
                                  "Time step/Safety factor=" + std::to_string(safety)});
    model->blocks().x[2] += h0;
    model->release_all_joints(true);
    const double apex = dem_apex(*model);
    EXPECT_GT(model->contact_detection()->n_rebuilds(), 0u);
    return apex;
  };
  auto ode = [&](double e) {
    const double xi = dem::damping_ratio_for_restitution(e);
    return ode_apex(h0, kn, 2 * xi * std::sqrt(kn * mass), mass, g, 2e-7);
  };
  for (const double e : {0.2, 0.5, 0.9}) {
    const double apex = run(e, 0.1), reference = ode(e);
    std::printf("e %.1f: apex %.6f m, ODE %.6f m (%+.2e), e^2 h0 %.6f m\n", e, apex, reference,
                apex / reference - 1, e * e * h0);
    EXPECT_NEAR(apex / reference, 1, e < 0.3 ? 0.015 : 0.005) << "e " << e << ": apex " << apex;
    if (e > 0.8) EXPECT_NEAR(apex / (e * e * h0), 1, 0.005) << "e " << e;
  }
  const double err1 = run(0.2, 0.1) / ode(0.2) - 1, err2 = run(0.2, 0.05) / ode(0.2) - 1;
  EXPECT_NEAR(err1 / err2, 2, 0.2) << "first order in the step: " << err1 << ", " << err2;
}

// Without damping (e = 1) the block comes back to its height: the leapfrog's error at the
// contact's onset and end is of order (omega dt)^2 (omega dt = 0.023 here).
TEST(DemContact, ElasticBounceReturnsToItsHeight) {
  auto model = load_dem(scene, {"Contact detection/Restitution=1"});
  model->blocks().x[2] += 0.5;
  model->release_all_joints(true);
  const double apex = dem_apex(*model);
  std::printf("elastic bounce: apex / h0 - 1 = %+.2e\n", apex / 0.5 - 1);
  EXPECT_NEAR(apex / 0.5, 1, 1e-3);
}

// Test 2. On a plane inclined at theta beyond the friction angle phi (30 degrees) a block
// slides with g (sin theta - cos theta tan phi); below it, it stays. The plane is the top of a
// base block held by the fixed side, and gravity is tilted instead of the blocks, so that the
// base can be held by the side's joint.
TEST(DemContact, BlockSlidesOnAnInclinedPlane) {
  for (const double theta_deg : {40.0, 20.0}) {
    auto prm = load_scene(scene, {"Blocks/Domain max=1,1,2", "Blocks/Subdivisions=1,1,2",
                                  "Contact detection/Restitution=0.3"});
    dem::DemConfig config = dem::read_config(*prm);
    const double theta = theta_deg * pi / 180, phi = 30 * pi / 180, g = config.gravity;
    config.gravity_direction = {std::sin(theta), 0, -std::cos(theta)};
    dem::DemModel model(config, MPI_COMM_WORLD);
    auto& B = model.blocks();
    // The upper block starts at the contact's static compression.
    const int top = B.x[5] > B.x[2] ? 1 : 0, base = 1 - top;
    B.x[3 * top + 2] -= mass * g * std::cos(theta) / kn;
    model.release_all_joints(false);
    std::vector<double> t, s;
    while (model.time() < 0.4) {
      model.step();
      if (model.time() > 0.05) {
        t.push_back(model.time());
        s.push_back(B.x[3 * top] - B.x[3 * base]);
      }
    }
    // Least squares s = c0 + c1 t + a t^2 / 2.
    double A[3][3] = {}, r[3] = {};
    for (std::size_t k = 0; k < t.size(); ++k) {
      const double f[3] = {1, t[k], 0.5 * t[k] * t[k]};
      for (int p = 0; p < 3; ++p) {
        r[p] += f[p] * s[k];
        for (int q = 0; q < 3; ++q) A[p][q] += f[p] * f[q];
      }
    }
    for (int p = 0; p < 3; ++p)  // Gauss elimination (A is positive definite)
      for (int q = p + 1; q < 3; ++q) {
        const double l = A[q][p] / A[p][p];
        for (int k = p; k < 3; ++k) A[q][k] -= l * A[p][k];
        r[q] -= l * r[p];
      }
    const double a = r[2] / A[2][2];
    const double expected = std::max(0.0, g * (std::sin(theta) - std::cos(theta) * std::tan(phi)));
    std::printf("theta %.0f: a %.5f m/s^2 against %.5f; slid %.3e m\n", theta_deg, a, expected,
                s.back() - s.front());
    if (expected > 0)
      EXPECT_NEAR(a / expected, 1, 0.01) << "theta " << theta_deg << ": a " << a;
    else
      EXPECT_LT(std::fabs(s.back() - s.front()), 1e-5) << "theta " << theta_deg << ": crept";
    EXPECT_GT(model.contact_detection()->n_touching(), 0u);
  }
}

// Test 3. Two free blocks, turned so that an edge of one meets an edge of the other at an angle,
// collide: momentum and angular momentum (about the origin, with x after the step and v, L of
// its half step, which the leapfrog conserves exactly for equal and opposite forces at one
// point) are conserved to 1e-12.
TEST(DemContact, EdgeImpactConservesMomentum) {
  auto model = load_dem(scene, {"Blocks/Domain max=2,1,1", "Blocks/Subdivisions=2,1,1",
                                "Gravity/Acceleration=0", "Boundaries/zmin=free"});
  auto& B = model->blocks();
  place(B, 0, {0.5, 0.5, 0.5}, {0, pi / 4, 0}, {1.0, 0.05, -0.02}, {0.3, -0.2, 0.5});
  place(B, 1, {2.0, 0.6, 0.55}, {0, 0, pi / 4}, {-1.0, 0.0, 0.03}, {-0.1, 0.4, 0.2});
  model->release_all_joints(true);
  auto momenta = [&](dem::V3& P, dem::V3& Lt) {
    P = {0, 0, 0}, Lt = {0, 0, 0};
    for (int b = 0; b < 2; ++b) {
      const dem::V3 p = B.mass[b] * dem::load3(&B.v[3 * b]);
      P = P + p;
      Lt = Lt + dem::cross(dem::load3(&B.x[3 * b]), p) + dem::load3(&B.L[3 * b]);
    }
  };
  model->step();
  dem::V3 P0, L0;
  momenta(P0, L0);
  const dem::V3 v0 = dem::load3(&B.v[0]);
  const double scale_p = 2 * mass * 1.0, scale_l = scale_p * 2;
  double worst_p = 0, worst_l = 0;
  bool touched = false;
  while (model->time() < 0.2) {
    model->step();
    touched = touched || model->contact_detection()->n_touching() > 0;
    dem::V3 P, L;
    momenta(P, L);
    worst_p = std::max(worst_p, std::sqrt(dem::dot(P - P0, P - P0)) / scale_p);
    worst_l = std::max(worst_l, std::sqrt(dem::dot(L - L0, L - L0)) / scale_l);
  }
  std::printf("edge impact: momentum %.2e, angular momentum %.2e\n", worst_p, worst_l);
  EXPECT_TRUE(touched);
  const dem::V3 dv = dem::load3(&B.v[0]) - v0;
  EXPECT_GT(std::sqrt(dem::dot(dv, dv)), 0.1) << "the blocks met";
  EXPECT_LT(worst_p, 1e-12);
  EXPECT_LT(worst_l, 1e-12);
}

// Test 4. A block resting on the base through a contact that never opens (no damping, no
// sliding), set vibrating, rocking and shearing: the ledger (kinetic + elastic - gravity's work)
// stays constant to 1e-6 of the energy in play over 10^4 steps, as dem.energy_conservation.
TEST(DemContact, EnergyConservedInAHoldingContact) {
  auto model = load_dem(scene, {"Contact detection/Restitution=1",
                                "Rock/Residual friction angle=80"});
  auto& B = model->blocks();
  const double sag = mass * 9.81 / kn;
  place(B, 0, {0.5, 0.5, 0.5 - 1.5 * sag}, {0, 0, 0}, {1e-4, 0, 0}, {1e-3, 5e-4, 2e-4});
  model->release_all_joints(true);
  double e0 = 0, scale = 0, worst = 0;
  for (int s = 0; s < 10000; ++s) {
    model->request_energy();
    model->step();
    const auto e = model->energy();
    if (s == 0) e0 = e.total();
    scale = std::max(scale, e.kinetic + e.elastic);
    worst = std::max(worst, std::fabs(e.total() - e0));
    ASSERT_EQ(model->contact_detection()->n_touching(), 1u) << "the contact opened at step " << s;
  }
  std::printf("holding contact: ledger %.2e of %.3g J\n", worst / scale, scale);
  EXPECT_GT(scale, 0);
  EXPECT_LT(worst / scale, 1e-6);
}
