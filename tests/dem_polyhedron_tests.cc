// Convex polyhedra and Voronoi cells (dem/polyhedron.h, dem/voronoi.h) against closed forms:
// box and rotated-box moments, a cut-off corner, and tessellations that fill their box, agree on
// every shared face and match a brute-force construction.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dem/polyhedron.h"
#include "dem/voronoi.h"
#include "dem/voronoi_mesh.h"
#include "free_motion.h"
#include "scene_loader.h"

using namespace blastfield::dem;
namespace dem = blastfield::dem;

namespace {

const std::array<int, 6> kSides = {-1, -2, -3, -4, -5, -6};

double max_abs_diff(const Mat3& a, const Mat3& b) {
  double d = 0;
  for (int k = 0; k < 9; ++k) d = std::max(d, std::fabs(a[k] - b[k]));
  return d;
}

// Seeds of a jittered lattice (jitter as a fraction of the spacing) in [0, n h]^3.
std::vector<V3> jittered_lattice(int n, double h, double jitter, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  std::vector<V3> seeds;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        seeds.push_back({h * (x + 0.5 + u(rng)), h * (y + 0.5 + u(rng)), h * (z + 0.5 + u(rng))});
  return seeds;
}

}  // namespace

TEST(DemPolyhedron, BoxMomentsAreExact) {
  const ConvexPolyhedron p = ConvexPolyhedron::box({1, 2, 3}, {3, 3, 6}, kSides);
  const double a = 2, b = 1, c = 3, V = a * b * c;
  EXPECT_NEAR(p.volume(), V, 1e-14 * V);
  const V3 x = p.centroid();
  EXPECT_NEAR(x.x, 2, 1e-14);
  EXPECT_NEAR(x.y, 2.5, 1e-14);
  EXPECT_NEAR(x.z, 4.5, 1e-14);
  const Mat3 I = p.inertia();
  const Mat3 exact = {V * (b * b + c * c) / 12, 0, 0, 0, V * (a * a + c * c) / 12, 0,
                      0, 0, V * (a * a + b * b) / 12};
  EXPECT_LT(max_abs_diff(I, exact), 1e-13 * V * c * c);
  // Each face's polygon: area, outward normal, second moment of a rectangle.
  const PolygonMoments top = polygon_moments(p.face_polygon(5));
  EXPECT_NEAR(top.area, a * b, 1e-14);
  EXPECT_NEAR(top.normal.z, 1, 1e-15);
  EXPECT_NEAR(top.second[0], a * a * a * b / 12, 1e-14);
  EXPECT_NEAR(top.second[4], a * b * b * b / 12, 1e-14);
  EXPECT_NEAR(top.second[1], 0, 1e-14);
}

TEST(DemPolyhedron, CutCornerHasTheClosedFormVolume) {
  // The unit cube less the corner x + y + z < 1/2 (a tetrahedron of volume (1/2)^3 / 6).
  ConvexPolyhedron p = ConvexPolyhedron::box({0, 0, 0}, {1, 1, 1}, kSides);
  EXPECT_TRUE(p.clip({-1, -1, -1}, -0.5, 7));
  EXPECT_NEAR(p.volume(), 1 - 1.0 / 48, 1e-14);
  ASSERT_EQ(p.n_faces(), 7u);
  const PolygonMoments cap = polygon_moments(p.face_polygon(6));
  EXPECT_EQ(p.face_tag(6), 7);
  // An equilateral triangle of side sqrt(2) / 2, normal -(1, 1, 1) / sqrt(3).
  EXPECT_NEAR(cap.area, std::sqrt(3.0) / 4 * 0.5, 1e-14);
  EXPECT_NEAR(cap.normal.x, -1 / std::sqrt(3.0), 1e-14);
  // A plane that touches only a vertex or holds a face cuts nothing.
  EXPECT_FALSE(p.clip({1, 1, 1}, 3, 8));
  EXPECT_FALSE(p.clip({1, 0, 0}, 1, 8));
  EXPECT_NEAR(p.volume(), 1 - 1.0 / 48, 1e-14);
}

TEST(DemPolyhedron, RotatedBoxFromSixPlanes) {
  // A 3 x 2 x 1 box turned by a general rotation, cut out of a large box by its six planes: its
  // inertia is R diag(I) R^T and its volume 6.
  const double q[4] = {0.8, 0.2, -0.4, 0.4};
  const double qn = std::sqrt(0.64 + 0.04 + 0.16 + 0.16);
  const double qu[4] = {q[0] / qn, q[1] / qn, q[2] / qn, q[3] / qn};
  double R[9];
  quaternion_to_matrix(qu, R);
  const V3 centre{0.3, -0.2, 0.1};
  const double half[3] = {1.5, 1.0, 0.5};
  ConvexPolyhedron p = ConvexPolyhedron::box({-5, -5, -5}, {5, 5, 5}, kSides);
  for (int a = 0; a < 3; ++a) {
    const V3 axis{R[a], R[3 + a], R[6 + a]};
    p.clip(axis, dot(axis, centre) + half[a], 10 + 2 * a);
    p.clip(-1.0 * axis, -dot(axis, centre) + half[a], 11 + 2 * a);
  }
  EXPECT_NEAR(p.volume(), 6, 1e-13);
  EXPECT_EQ(p.n_faces(), 6u);
  EXPECT_EQ(p.vertices().size(), 8u);
  const V3 x = p.centroid();
  EXPECT_NEAR(x.x, centre.x, 1e-14);
  EXPECT_NEAR(x.y, centre.y, 1e-14);
  const double d[3] = {6 * (4 + 1) / 12.0, 6 * (9 + 1) / 12.0, 6 * (9 + 4) / 12.0};
  Mat3 exact{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) exact[3 * r + c] += R[3 * r + k] * d[k] * R[3 * c + k];
  EXPECT_LT(max_abs_diff(p.inertia(), exact), 1e-12);
  EXPECT_TRUE(p.contains(centre, 0));
  EXPECT_FALSE(p.contains({3, 3, 3}, 0));
}

TEST(DemVoronoi, CellsFillTheBoxAndAgreeOnTheirFaces) {
  const double h = 0.5;
  const int n = 8;
  const std::vector<V3> seeds = jittered_lattice(n, h, 0.35, 11);
  const ConvexPolyhedron box = ConvexPolyhedron::box({0, 0, 0}, {n * h, n * h, n * h}, kSides);
  const auto cells = voronoi_cells(seeds, box, 0);
  double volume = 0;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    ASSERT_FALSE(cells[i].empty());
    EXPECT_TRUE(cells[i].contains(seeds[i], 1e-12));
    const double V = cells[i].volume();
    volume += V;
    // Pyramids on its faces from the seed: V = sum A d / 3, d the seed's distance to the face.
    double pyramids = 0;
    for (std::size_t f = 0; f < cells[i].n_faces(); ++f) {
      const PolygonMoments pm = polygon_moments(cells[i].face_polygon(f));
      pyramids += pm.area * dot(pm.normal, pm.centroid - seeds[i]) / 3;
    }
    EXPECT_NEAR(pyramids, V, 1e-12 * V);
  }
  EXPECT_NEAR(volume, std::pow(n * h, 3), 1e-12 * std::pow(n * h, 3));
  // Every face i-j is found from j too, with the same area, on the bisector of the two seeds.
  const auto faces = shared_faces(cells, 0, 0);
  std::size_t matched = 0;
  for (const VoronoiFace& f : faces) {
    const V3 d = seeds[f.j] - seeds[f.i];
    const double L = std::sqrt(dot(d, d));
    EXPECT_NEAR(dot(f.moments.normal, (1 / L) * d), 1, 1e-12);
    EXPECT_NEAR(dot(f.moments.centroid - seeds[f.i], (1 / L) * d), L / 2, 1e-12 * L);
    for (std::size_t g = 0; g < cells[f.j].n_faces(); ++g)
      if (cells[f.j].face_tag(g) == f.i) {
        EXPECT_NEAR(polygon_moments(cells[f.j].face_polygon(g)).area, f.moments.area,
                    1e-12 * h * h);
        ++matched;
      }
  }
  EXPECT_EQ(matched, faces.size());
  // About 14-15 faces per cell in a jittered lattice; 3 n^2 (n - 1) of a plain one.
  EXPECT_GT(faces.size(), std::size_t(3 * n * n * (n - 1)));
}

TEST(DemVoronoi, GridSearchMatchesBruteForce) {
  // Graded seeds (dense near a corner) against clipping each cell by every other seed.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<V3> seeds;
  for (int k = 0; k < 300; ++k) {
    const double r = std::pow(u(rng), 2);
    seeds.push_back({3 * r * u(rng), 2 * r * u(rng) + 0.1 * u(rng), 1.5 * u(rng)});
  }
  const ConvexPolyhedron box = ConvexPolyhedron::box({0, 0, 0}, {3, 2.1, 1.5}, kSides);
  const auto cells = voronoi_cells(seeds, box, 100);
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    ConvexPolyhedron brute = box;
    for (std::size_t j = 0; j < seeds.size(); ++j)
      if (j != i)
        brute.clip(seeds[j] - seeds[i], 0.5 * (dot(seeds[j], seeds[j]) - dot(seeds[i], seeds[i])),
                   100 + static_cast<int>(j));
    EXPECT_NEAR(cells[i].volume(), brute.volume(), 1e-12 * 9) << "cell " << i;
    EXPECT_EQ(cells[i].n_faces(), brute.n_faces()) << "cell " << i;
  }
}

TEST(DemVoronoi, PlainLatticeGivesCubes) {
  // No jitter: every bisector passes through cell vertices and faces of the others (the
  // degenerate case); the cells must still be the lattice's cubes.
  const std::vector<V3> seeds = jittered_lattice(4, 1.0, 0, 1);
  const auto cells = voronoi_cells(seeds, ConvexPolyhedron::box({0, 0, 0}, {4, 4, 4}, kSides), 0);
  for (const ConvexPolyhedron& c : cells) {
    EXPECT_NEAR(c.volume(), 1, 1e-13);
    EXPECT_EQ(c.n_faces(), 6u);
    EXPECT_EQ(c.vertices().size(), 8u);
  }
  EXPECT_EQ(shared_faces(cells, 0, 1e-9).size(), 3u * 16 * 3);
}

// ---- The block DEM on Voronoi blocks (Blocks/Geometry = voronoi).

TEST(DemVoronoi, PolygonLpPointsCarryTheFaceMoments) {
  // A cell's faces: 4 points at c +- a +- b with A/4 each have the polygon's second moment.
  const std::vector<V3> seeds = jittered_lattice(3, 1.0, 0.3, 3);
  const auto cells = voronoi_cells(seeds, ConvexPolyhedron::box({0, 0, 0}, {3, 3, 3}, kSides), 0);
  const ConvexPolyhedron& c = cells[13];  // the middle one: all its faces are shared
  for (std::size_t f = 0; f < c.n_faces(); ++f) {
    const PolygonMoments pm = polygon_moments(c.face_polygon(f));
    std::array<double, 3> a, b;
    equivalent_lp_axes(pm.area, pm.second, a, b);
    double worst = 0, scale = 0;
    for (int r = 0; r < 3; ++r)
      for (int s = 0; s < 3; ++s) {
        const double J = pm.area * (a[r] * a[s] + b[r] * b[s]);
        worst = std::max(worst, std::fabs(J - pm.second[3 * r + s]));
        scale = std::max(scale, std::fabs(pm.second[3 * r + s]));
      }
    EXPECT_LT(worst, 1e-12 * scale) << "face " << f;
    EXPECT_NEAR(a[0] * pm.normal.x + a[1] * pm.normal.y + a[2] * pm.normal.z, 0, 1e-12);
  }
}

namespace {
std::unique_ptr<DemModel> voronoi_cube(std::vector<std::string> extra = {}) {
  std::vector<std::string> sets = {"Rock/Elasticity=isotropic", "Rock/Poisson's ratio=0.3",
                                   "Blocks/Geometry=voronoi"};
  sets.insert(sets.end(), extra.begin(), extra.end());
  return blastfield::testing::load_dem("inputs/verification/dem_energy_conservation.prm", sets);
}
}  // namespace

TEST(DemVoronoi, BlocksFillTheDomainWithTheirMass) {
  auto model = voronoi_cube();
  const auto& B = model->blocks();
  double mass = 0;
  for (std::size_t b = 0; b < B.n; ++b) mass += B.mass[b];
  const double rho = model->config().rock.density;
  EXPECT_NEAR(mass, rho * 6 * 6 * 6, 1e-12 * rho * 216);
  EXPECT_EQ(B.n, 216u);
  // About 7 shared faces per cell in a jittered lattice, against 3 for cubes.
  EXPECT_GT(model->n_contacts(), 5 * B.n);
}

TEST(DemVoronoi, UniformDilatationGivesTheVolumetricStrain) {
  // theta_b = 3 e for every block under u = e x (the divergence theorem's weights are exact for
  // dilatation, free faces or not).
  auto model = voronoi_cube({"Load 1/Amplitude=0"});
  auto& B = model->blocks();
  const double e = 1e-5, dt = model->time_step();
  for (std::size_t b = 0; b < B.n; ++b)
    for (int d = 0; d < 3; ++d) B.v[3 * b + d] = e * (B.x0[3 * b + d] - 3) / dt;
  model->step();
  const auto& theta = model->volumetric()->strain();
  double worst = 0;
  for (std::size_t b = 0; b < B.n; ++b) worst = std::max(worst, std::fabs(theta[b] / (3 * e) - 1));
  EXPECT_LT(worst, 1e-9);
}

TEST(DemVoronoi, ConservesEnergyAndMomentum) {
  // As DemIsotropic.ConservesEnergyAndMomentum on the same cube of Voronoi blocks.
  auto model = voronoi_cube();
  while (model->time() < 0.0025) model->step();  // the pulse
  blastfield::testing::expect_conserved(blastfield::testing::run_free(*model, 4000), "voronoi nu 0.3, 4000 steps");
  EXPECT_FALSE(model->has_non_finite());
}

TEST(DemVoronoi, StableAtTheCriticalStep) {
  // At exactly the computed critical step the cube stays bounded (kinetic + elastic no larger
  // after 3000 more steps than after the load pulse) and its ledger closes to the truncation
  // level of a step at its limit (2.5e-7 here with the load pulse's kinks).
  auto model = voronoi_cube();
  model->set_time_step(model->critical_time_step());
  while (model->time() < 0.0025) model->step();
  model->request_energy();
  model->step();
  const auto e0 = model->energy();
  for (int s = 0; s < 3000; ++s) model->step();
  model->request_energy();
  model->step();
  const auto e = model->energy();
  EXPECT_FALSE(model->has_non_finite());
  EXPECT_LT(e.kinetic + e.elastic, (1 + 1e-6) * (e0.kinetic + e0.elastic));
  EXPECT_LT(std::fabs(e.total()) / e.external, 1e-6);
}

TEST(DemVoronoi, CriticalStepIsWithinAFactorOfTheTrueLimit) {
  // The computed step of Voronoi blocks comes from a bound, 2 max_b lambda_max of each block's
  // own scaled stiffness (plus the volumetric coupling's): safe, but exact only for a uniform
  // lattice. How far below the true limit is it? The leapfrog's stability depends on
  // dt^2 lambda_max(M^-1 K) alone, so dt_crit with every mass and inertia divided by k^2 is
  // k dt_crit. From a random start (every mode excited) the free cube stays bounded at k = 1
  // and blows up at k = 1.9: the true limit lies between (measured: 1.75-1.80), so the bound
  // takes at least 1 / 1.9 of the step it could.
  auto grows = [](double k) {
    auto model = voronoi_cube({"Load 1/Amplitude=0"});
    model->set_time_step(model->critical_time_step());
    auto& B = model->blocks();
    const double s = 1 / (k * k);
    for (auto* v : {&B.mass, &B.inertia, &B.inertia_tensor})
      for (double& x : *v) x *= s;
    for (double& x : B.inv_inertia) x /= s;
    for (double& x : B.inv_sqrt_inertia) x /= std::sqrt(s);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    for (double& v : B.v) v = 1e-6 * u(rng);
    model->request_energy();
    model->step();
    const auto e0 = model->energy();
    for (int step = 0; step < 4000 && !model->has_non_finite(); ++step) model->step();
    model->request_energy();
    model->step();
    const auto e = model->energy();
    return model->has_non_finite() || !(e.kinetic + e.elastic < 100 * (e0.kinetic + e0.elastic));
  };
  EXPECT_FALSE(grows(1.0));
  EXPECT_TRUE(grows(1.9));
}

TEST(DemVoronoi, SplitCellsMeetTheirNeighboursFaceToFace) {
  // After splits (neighbours among them, and a second generation), every block's surface is
  // covered once by its contacts and its free faces: each face has one block on either side.
  auto model = voronoi_cube({"Self splitting/Maximum level=3"});
  model->split_blocks({100, 101, 107, 136});
  model->split_blocks({0, 1, 2, 3, 100, 101});
  const auto& C = model->contacts();
  const auto& B = model->blocks();
  std::vector<double> covered(B.n, 0.0), surface(B.n, 0.0);
  for (std::size_t c = 0; c < C.n; ++c) {
    covered[C.i[c]] += 4 * C.area[c];
    if (C.j[c] >= 0) covered[C.j[c]] += 4 * C.area[c];
  }
  int levels[4] = {0, 0, 0, 0};
  for (std::size_t b = 0; b < B.n; ++b) ++levels[std::min(B.level[b], 3)];
  EXPECT_GT(levels[1], 30);
  EXPECT_GT(levels[2], 3);
  // Free sides of the cube (load and viscous faces): the rest of each surface.
  double worst = 0, mass = 0;
  for (std::size_t b = 0; b < B.n; ++b) mass += B.mass[b];
  EXPECT_NEAR(mass, model->config().rock.density * 216, 1e-12 * 2700 * 216);
  for (std::size_t b = 0; b < B.n; ++b) {
    const dem::V3 x = dem::load3(&B.x0[3 * b]);
    const bool inside = x.x > 1.2 && x.x < 4.8 && x.y > 1.2 && x.y < 4.8 && x.z > 1.2 && x.z < 4.8;
    if (!inside) continue;
    double area = 0;
    for (std::size_t f = 0; f < model->block_shape(b).n_faces(); ++f)
      area += polygon_moments(model->block_shape(b).face_polygon(f)).area;
    worst = std::max(worst, std::fabs(covered[b] / area - 1));
  }
  EXPECT_LT(worst, 1e-9);
  for (int s = 0; s < 100; ++s) model->step();
  EXPECT_FALSE(model->has_non_finite());
}
