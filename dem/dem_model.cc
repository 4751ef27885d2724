#include "dem/dem_model.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "dem/joint_law.h"
#include "dem/vec3.h"
#include "io/input_error.h"
#include "io/vtu.h"

namespace blastfield::dem {

namespace {
constexpr double pi = 3.14159265358979323846;

// lp point k of a face: c + s_a a + s_b b, the four quarter-square centres (paper fig. 1).
inline double lp_sa(int k) { return (k == 1 || k == 2) ? 1.0 : -1.0; }
inline double lp_sb(int k) { return k >= 2 ? 1.0 : -1.0; }

// The normal force a joint's lp point k holds in its stored state, compression positive
// (eq. 1): a broken point carries no tension.
inline double lp_normal_force(const Contacts& C, std::size_t c, int k) {
  const double fn = -C.kn[c] * C.delta[4 * c + k];
  return C.broken[4 * c + k] ? std::max(0.0, fn) : fn;
}

using Mat6 = Eigen::Matrix<double, 6, 6>;

// Adds the springs (and dashpots) of contact c's lp points at its block i (side 0) or j (side 1)
// to that block's 6x6 translation-rotation stiffness K (and damping D).
void add_joint_springs(const Contacts& C, std::size_t c, int side, Mat6& K, Mat6* D) {
  const V3 n = load3(&C.ni[3 * c]);
  V3 t1{0, 0, 0}, t2{0, 0, 0};
  if (!C.polygons) {
    const int axis = n.x != 0 ? 0 : (n.y != 0 ? 1 : 2);
    (&t1.x)[(axis + 1) % 3] = 1;
    (&t2.x)[(axis + 2) % 3] = 1;
  } else {  // any two unit tangents: the shear springs are the same in every direction
    t1 = cross(n, std::fabs(n.x) < 0.9 ? V3{1, 0, 0} : V3{0, 1, 0});
    t1 = (1 / std::sqrt(dot(t1, t1))) * t1;
    t2 = cross(n, t1);
  }
  auto add = [&](const V3& r, const V3& e, double k) {
    Eigen::Matrix<double, 6, 1> g;
    const V3 m = cross(r, e);
    g << e.x, e.y, e.z, m.x, m.y, m.z;
    K += k * g * g.transpose();
    if (D) *D += C.damping[c] * g * g.transpose();
  };
  for (int k = 0; k < 4; ++k) {
    const V3 off = lp_sa(k) * load3(&C.a[3 * c]) + lp_sb(k) * load3(&C.b[3 * c]);
    const V3 r = load3(side ? &C.cj[3 * c] : &C.ci[3 * c]) + off;
    add(r, n, C.kn[c]);
    add(r, t1, C.ks[c]);
    add(r, t2, C.ks[c]);
  }
}

// lambda_max of M^-1/2 K M^-1/2 of block b (and of its damping D).
std::array<double, 2> block_rates(const Blocks& B, int b, const Mat6& K, const Mat6* D) {
  Eigen::Matrix<double, 6, 1> s;
  const double sm = 1 / std::sqrt(B.mass[b]);
  s << sm, sm, sm, 1 / std::sqrt(B.inertia[3 * b]), 1 / std::sqrt(B.inertia[3 * b + 1]),
      1 / std::sqrt(B.inertia[3 * b + 2]);
  Mat6 S = s.asDiagonal();
  if (!B.inv_sqrt_inertia.empty())  // a polyhedral block: I^-1/2 of its full tensor
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) S(3 + r, 3 + c) = B.inv_sqrt_inertia[9 * b + 3 * r + c];
  const Mat6 A = S * K * S;
  std::array<double, 2> r{0, 0};
  r[0] = Eigen::SelfAdjointEigenSolver<Mat6>(A, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
  if (D) {
    const Mat6 Ad = S * *D * S;
    r[1] = Eigen::SelfAdjointEigenSolver<Mat6>(Ad, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
  }
  return r;
}
}  // namespace

DemModel::DemModel(const DemConfig& config, MPI_Comm comm) : config_(config), comm_(comm) {
  builder_ = std::make_unique<BlockMeshBuilder>(config_);
  if (config_.geometry == DemConfig::Geometry::voronoi) {
    voronoi_ = std::make_unique<VoronoiMeshBuilder>(builder_->mesh(), config_);
    builder_.reset();  // its boxes gave the seeds; the cells split by themselves
  }
  set_up_from_builder();
  peak_surface_speed_.assign(blocks_.n, 0.0);
  if (config_.geostatic && config_.gravity > 0) set_up_geostatic_state();
  // The geostatic state is the springs'; the volumetric strain counts from it.
  if (volumetric_)
    volumetric_->set_reference(contacts_, *partition_, std::vector<double>(blocks_.n, 0.0),
                               std::vector<double>(blocks_.n, 1.0));
  compute_critical_time_step();
  if (config_.time_step > 0) {
    set_time_step(config_.time_step);
  } else {
    if (!std::isfinite(dt_critical_))
      throw io::InputError("Time step/Time step", "0",
                           "an automatic step needs joints, and this scene has none",
                           "Set the time step explicitly.");
    dt_ = config_.safety_factor * dt_critical_;
  }
}

void DemModel::set_up_from_builder() {
  if (voronoi_)
    set_up(voronoi_->mesh());  // built for this, then freed
  else
    set_up(builder_->mesh());
}

// Blocks, their distribution over the ranks, contacts and boundaries of a block mesh (at start
// and after a split).
void DemModel::set_up(const BlockMesh& mesh) {
  set_up_blocks(mesh);
  block_contacts_start_.clear(), block_contacts_.clear(), released_now_.clear();
  std::vector<int> gi, gj;
  for (const auto& f : mesh.faces) gi.push_back(f.i), gj.push_back(f.j);
  partition_ = std::make_unique<Partition>(comm_, blocks_.n, gi, gj);
  for (TiledSum& t : step_sums_) t.reset(*partition_);
  set_up_contacts(mesh);
  set_up_boundaries(mesh);
  if (config_.rock.isotropic) {
    volumetric_ = std::make_unique<VolumetricCoupling>(mesh, partition_->local_contacts(),
                                                       config_.rock.lambda());
    contact_normal_.assign(3 * contacts_.n, 0.0);
  }
  if (config_.contact_detection.enabled) {
    // New contacts are rock on rock: the lattice's full normal stiffness (lambda + 2 mu)/L also
    // for the isotropic rock, whose joints leave lambda to the blocks.
    auto springs = [this](double s) -> std::array<double, 2> {
      if (config_.manual_stiffness) return {config_.normal_stiffness, config_.shear_stiffness};
      return {(config_.rock.lambda() + 2 * config_.rock.mu()) / s, 2 * config_.rock.mu() / s};
    };
    detection_ = std::make_unique<ContactDetection>(config_, blocks_, *partition_, springs);
    std::vector<std::array<int, 2>> joints;
    for (std::size_t c = 0; c < contacts_.n; ++c)
      if (contacts_.tie[c] < 0) joints.push_back(joint_pair(c));
    detection_->set_joints(joints);
    contacts_.released.assign(contacts_.n, 0);
  }
}

std::array<int, 2> DemModel::joint_pair(std::size_t c) const {
  const Contacts& C = contacts_;
  if (C.j[c] >= 0) return {std::min(C.i[c], C.j[c]), std::max(C.i[c], C.j[c])};
  return {C.i[c], -1 - (2 * C.axis[c] + (C.sign[c] > 0 ? 1 : 0))};  // a fixed side
}

void DemModel::update_joint_rates() {
  // The blocks of the joints released in this step: their joints' rates without them (the
  // contacts' rates are added to these, Weyl's sum, for the step).
  const Contacts& C = contacts_;
  if (block_contacts_start_.empty()) {
    block_contacts_start_.assign(blocks_.n + 1, 0);
    for (std::size_t c = 0; c < C.n; ++c)
      for (int b : {C.i[c], C.j[c]})
        if (b >= 0) ++block_contacts_start_[b + 1];
    for (std::size_t b = 0; b < blocks_.n; ++b) block_contacts_start_[b + 1] += block_contacts_start_[b];
    block_contacts_.assign(block_contacts_start_.back(), 0);
    std::vector<int> fill(block_contacts_start_.begin(), block_contacts_start_.end() - 1);
    for (std::size_t c = 0; c < C.n; ++c)
      for (int b : {C.i[c], C.j[c]})
        if (b >= 0) block_contacts_[fill[b]++] = int(c);
  }
  const bool damped = config_.contact_damping_ratio > 0;
  for (const std::size_t r : released_now_)
    for (int b : {C.i[r], C.j[r]}) {
      if (b < 0 || !partition_->owns(b)) continue;
      Mat6 K = Mat6::Zero(), D = Mat6::Zero();
      for (int k = block_contacts_start_[b]; k < block_contacts_start_[b + 1]; ++k) {
        const int c = block_contacts_[k];
        if (!C.released[c]) add_joint_springs(C, c, C.j[c] == b ? 1 : 0, K, damped ? &D : nullptr);
      }
      const auto rates = block_rates(blocks_, b, K, damped ? &D : nullptr);
      joint_rate_[2 * b] = rates[0], joint_rate_[2 * b + 1] = rates[1];
    }
  released_now_.clear();
}

void DemModel::release_all_joints(bool walls) {
  Contacts& C = contacts_;
  for (std::size_t c = 0; c < C.n; ++c) {
    if (C.tie[c] >= 0 || (C.j[c] < 0 && !walls)) continue;
    for (int k = 0; k < 4; ++k) C.broken[4 * c + k] = 1, C.delta[4 * c + k] = 0;
    for (int k = 0; k < 12; ++k) C.fs[12 * c + k] = 0;
    if (detection_ && !C.released[c]) {
      C.released[c] = 1;
      const auto p = joint_pair(c);
      detection_->release(p[0], p[1], /*placed=*/true);
      released_now_.push_back(c);
    }
  }
  if (detection_) update_joint_rates();
  ledger_[kElastic] = stored_elastic_energy();
  if (detection_) detection_->end_step(blocks_, joint_rate_);
}

DemModel::JointStiffness DemModel::joint_stiffness(double spacing) const {
  if (config_.manual_stiffness) return {config_.normal_stiffness, config_.shear_stiffness};
  // The spring between two centroids stands for the rock between them (docs/theory/dem.md):
  // K_n = (lambda + 2 mu)/L and K_s = 2 mu/L; the isotropic rock's blocks carry lambda
  // themselves (volumetric coupling), so its normal springs are 2 mu/L.
  const double lam = config_.rock.lambda(), mu = config_.rock.mu();
  return {((config_.rock.isotropic ? 0.0 : lam) + 2 * mu) / spacing, 2 * mu / spacing};
}

std::array<double, 2> DemModel::lattice_speeds(double h) const {
  const JointStiffness k = joint_stiffness(h);
  const double rho = config_.rock.density;
  const double coupling = config_.rock.isotropic ? config_.rock.lambda() : 0.0;
  return {std::sqrt((k.kn * h + coupling) / rho), std::sqrt(k.ks * h / (2 * rho))};
}

void DemModel::set_time_step(double dt) {
  if (!(dt > 0) || dt > dt_critical_ * (1 + 1e-12)) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "must be > 0 and at most the critical time step %.6g s of this block system",
                  dt_critical_);
    char hint[160];
    std::snprintf(hint, sizeof hint,
                  "Use at most %.6g s (the default safety factor gives %.6g s), or 0 for "
                  "automatic.",
                  dt_critical_, config_.safety_factor * dt_critical_);
    char val[40];
    std::snprintf(val, sizeof val, "%.6g", dt);
    throw io::InputError("Time step/Time step", val, buf, hint);
  }
  dt_ = dt;
}

void DemModel::set_up_blocks(const BlockMesh& mesh) {
  Blocks& B = blocks_;
  const std::size_t n = mesh.centre.size();
  B.n = n;
  auto zeros = [n](int k) { return std::vector<double>(k * n, 0.0); };
  B.x = zeros(3), B.v = zeros(3), B.L = zeros(3), B.w = zeros(3), B.q = zeros(4), B.R = zeros(9);
  B.mass = zeros(1), B.inertia = zeros(3), B.half = zeros(3), B.dashpot = zeros(3);
  B.static_force = zeros(3), B.static_moment = zeros(3), B.f = zeros(3), B.m = zeros(3);
  B.f_ext_prev = zeros(3), B.m_ext_prev = zeros(3), B.f_visc_prev = zeros(3);
  B.m_visc_prev = zeros(3);
  B.level = mesh.level;
  B.broken_points.assign(n, 0);
  f_load_ = zeros(3), m_load_ = zeros(3);
  const double rho = config_.rock.density;
  B.inertia_tensor.clear(), B.inv_inertia.clear(), B.inv_sqrt_inertia.clear();
  if (mesh.polyhedral()) B.inertia_tensor = zeros(9), B.inv_inertia = zeros(9), B.inv_sqrt_inertia = zeros(9);
  for (std::size_t b = 0; b < n; ++b) {
    const auto& h = mesh.half[b];
    const double m = mesh.polyhedral() ? rho * mesh.volume[b] : rho * 8 * h[0] * h[1] * h[2];
    B.mass[b] = m;
    B.inertia[3 * b + 0] = m * (h[1] * h[1] + h[2] * h[2]) / 3;
    B.inertia[3 * b + 1] = m * (h[0] * h[0] + h[2] * h[2]) / 3;
    B.inertia[3 * b + 2] = m * (h[0] * h[0] + h[1] * h[1]) / 3;
    Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
    if (mesh.polyhedral()) {
      // The full tensor in the world axes (the body frame at t = 0); inertia keeps its diagonal.
      const Mat3& unit = mesh.unit_inertia[b];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) I(r, c) = rho * 0.5 * (unit[3 * r + c] + unit[3 * c + r]);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
      const Eigen::Matrix3d V = eig.eigenvectors();
      const Eigen::Vector3d l = eig.eigenvalues();
      const Eigen::Matrix3d inv = V * l.cwiseInverse().asDiagonal() * V.transpose();
      const Eigen::Matrix3d inv_sqrt = V * l.cwiseSqrt().cwiseInverse().asDiagonal() * V.transpose();
      for (int r = 0; r < 3; ++r) {
        B.inertia[3 * b + r] = I(r, r);
        for (int c = 0; c < 3; ++c) {
          B.inertia_tensor[9 * b + 3 * r + c] = I(r, c);
          B.inv_inertia[9 * b + 3 * r + c] = inv(r, c), B.inv_sqrt_inertia[9 * b + 3 * r + c] = inv_sqrt(r, c);
        }
      }
    }
    for (int d = 0; d < 3; ++d) {
      B.x[3 * b + d] = mesh.centre[b][d];
      B.half[3 * b + d] = h[d];
      B.v[3 * b + d] = config_.initial_velocity[d];
      B.w[3 * b + d] = config_.initial_angular_velocity[d];
      B.L[3 * b + d] = B.inertia[3 * b + d] * config_.initial_angular_velocity[d];
    }
    if (mesh.polyhedral()) {
      const auto& w0 = config_.initial_angular_velocity;
      for (int d = 0; d < 3; ++d) B.L[3 * b + d] = I(d, 0) * w0[0] + I(d, 1) * w0[1] + I(d, 2) * w0[2];
    }
    B.q[4 * b] = 1;
    B.R[9 * b] = B.R[9 * b + 4] = B.R[9 * b + 8] = 1;
    // Gravity is part of the external work; start the ledger's trapezoid with it.
    for (int d = 0; d < 3; ++d)
      B.f_ext_prev[3 * b + d] = m * (config_.gravity * config_.gravity_direction[d]);
  }
  B.x0 = B.x;
}

void DemModel::set_up_contacts(const BlockMesh& mesh) {
  const Rock& rock = config_.rock;
  strength_.cohesion = rock.cohesion;
  strength_.tensile = rock.tensile_strength;
  strength_.tan_friction = std::tan(rock.friction_angle * pi / 180);
  strength_.tan_residual = std::tan(rock.residual_friction_angle * pi / 180);
  if (rock.shear_fracture_energy > 0 && rock.cohesion > 0)
    strength_.softening = rock.cohesion / (2 * rock.shear_fracture_energy);
  n_global_contacts_ = mesh.faces.size();

  Contacts& C = contacts_;
  const auto& local = partition_->local_contacts();
  C.n = local.size();
  const std::size_t n = C.n;
  C.i.resize(n), C.j.resize(n);
  for (auto* v : {&C.ci, &C.cj, &C.a, &C.b, &C.ni, &C.nj}) v->assign(3 * n, 0.0);
  for (auto* v : {&C.kn, &C.ks, &C.area, &C.damping, &C.sign, &C.a_len, &C.b_len})
    v->assign(n, 0.0);
  C.axis.assign(n, 0);
  C.polygons = mesh.polyhedral();
  C.delta.assign(4 * n, 0.0);
  C.fs.assign(12 * n, 0.0);
  C.broken.assign(4 * n, 0);
  C.slip.assign(n, 0.0);
  if (config_.contact_damping_ratio > 0) C.fd.assign(12 * n, 0.0);
  own_i_.resize(n), own_j_.resize(n);
  broke_since_check_.assign(n, 0);
  contact_ids_ = local;
  // Tie faces keep their numbers through splits (found by their centre); a split may not
  // reach them (blocks_to_split keeps off the tied blocks).
  auto tie_key = [&](const BlockMesh::Face& f) {
    std::array<long long, 3> key;
    for (int d = 0; d < 3; ++d) key[d] = std::llround((mesh.centre[f.i][d] + f.ci[d]) * 1e6);
    return key;
  };
  const bool first_set_up = tie_numbers_.empty();
  tie_block_.assign(mesh.centre.size(), 0);
  std::size_t n_ties = 0;
  for (const auto& f : mesh.faces) {
    if (!f.tie) continue;
    ++n_ties;
    tie_block_[f.i] = 1;
    if (first_set_up) tie_numbers_.emplace(tie_key(f), int(tie_numbers_.size()));
  }
  if (n_ties != tie_numbers_.size())
    throw io::InputError("Self splitting/Maximum level", std::to_string(config_.splitting.max_level),
                         "self-splitting must keep off the blocks tied to the far field",
                         "Enlarge the DEM box (Blocks/Domain min, max) or lower the level limit.");
  n_tie_faces_ = n_ties;
  tie_velocity_.assign(12 * n_ties, 0.0);
  tie_force_.assign(12 * n_ties, 0.0);
  C.tie.assign(n, -1);
  tie_booked_by_.assign(n_ties, -1);
  for (std::size_t c = 0; c < n; ++c) {
    const auto& f = mesh.faces[local[c]];
    C.i[c] = f.i, C.j[c] = f.j;
    if (f.tie) {
      const auto it = tie_numbers_.find(tie_key(f));
      if (it == tie_numbers_.end())
        throw io::InputError("Self splitting/Maximum level",
                             std::to_string(config_.splitting.max_level),
                             "self-splitting must keep off the blocks tied to the far field",
                             "Enlarge the DEM box (Blocks/Domain min, max) or lower the level limit.");
      C.tie[c] = it->second;
      if (partition_->owns(f.i)) tie_booked_by_[it->second] = f.i;
    }
    own_i_[c] = partition_->owns(f.i);
    own_j_[c] = f.j >= 0 && partition_->owns(f.j);
    for (int d = 0; d < 3; ++d) {
      C.ci[3 * c + d] = f.ci[d], C.cj[3 * c + d] = f.cj[d];
      C.a[3 * c + d] = f.a[d], C.b[3 * c + d] = f.b[d];
    }
    if (C.polygons) {
      for (int d = 0; d < 3; ++d) C.ni[3 * c + d] = f.normal[d], C.nj[3 * c + d] = -f.normal[d];
      C.a_len[c] = std::sqrt(f.a[0] * f.a[0] + f.a[1] * f.a[1] + f.a[2] * f.a[2]);
      C.b_len[c] = std::sqrt(f.b[0] * f.b[0] + f.b[1] * f.b[1] + f.b[2] * f.b[2]);
    } else {
      C.ni[3 * c + f.axis] = f.sign;
      C.axis[c] = std::uint8_t(f.axis);
      C.sign[c] = f.sign;
      C.a_len[c] = f.a[(f.axis + 1) % 3];
      C.b_len[c] = f.b[(f.axis + 2) % 3];
      C.nj[3 * c + f.axis] = -f.sign;  // j's outward normal (world, for walls)
    }
    const double As = f.area / 4;
    C.area[c] = As;
    const auto [Kn, Ks] = joint_stiffness(f.spacing);
    // A tie spans block centre to face like a fixed wall's (2 x a joint's stiffness); the factor
    // is for studying that choice (docs/theory/coupling.md section 3).
    const double tie_factor = f.tie ? config_.tie_stiffness_factor : 1.0;
    C.kn[c] = tie_factor * Kn * As;
    C.ks[c] = tie_factor * Ks * As;
    if (config_.contact_damping_ratio > 0) {
      const double mi = blocks_.mass[f.i];
      const double m_eff = f.j >= 0 ? mi * blocks_.mass[f.j] / (mi + blocks_.mass[f.j]) : mi;
      C.damping[c] = 2 * config_.contact_damping_ratio * std::sqrt(C.kn[c] * m_eff);
    }
  }
  // Effective lattice wave speeds along the block axes (= the rock's when calibrated).
  const double h = 2 * (mesh.half.empty() ? 1.0 : mesh.half[0][2]);
  const auto speeds = lattice_speeds(h);
  c_p_eff_ = speeds[0], c_s_eff_ = speeds[1];
}

namespace {
// The height at which an lp point of a face region takes the geostatic stress: the stress is
// linear in depth, and the region's 4 lp points (at +-1/4 of its height about its centre z0)
// carry its resultant exactly but only 3/4 of its moment (A H^2/16 against the integral's
// A H^2/12). Taken at z0 + 4/3 (z - z0), they carry both, so that a block whose opposite faces
// are cut into different contacts (a level change) is in equilibrium as a whole block is.
inline double geostatic_height(double z0, double z) { return z0 + (4.0 / 3.0) * (z - z0); }

// The geostatic joint force a boundary face would carry, at its 4 lp points (as
// set_up_geostatic_state loads every joint): sigma = rho g depth x factor, the depth below z_top
// of each lp point of the face of the block centred at height z_block. Calls add(r, f) per lp
// point, r from the block's centre.
template <typename Add>
void geostatic_face_forces(const BoundaryFace& bf, double z_top, double z_block, double rho_g,
                           double K0, Add&& add) {
  if (bf.polygon) {
    // Its 4 points carry the polygon's moments exactly: each takes the traction sigma n of the
    // geostatic stress sigma = -rho g depth diag(K0, K0, 1) at its own height.
    for (int k = 0; k < 4; ++k) {
      const V3 r = load3(bf.centre.data()) + lp_sa(k) * load3(bf.a.data()) + lp_sb(k) * load3(bf.b.data());
      const double sigma_v = rho_g * (z_top - (z_block + r.z));
      const V3 n = load3(bf.normal.data());
      add(r, (-sigma_v * bf.area / 4) * V3{K0 * n.x, K0 * n.y, n.z});
    }
    return;
  }
  const int axis = bf.normal[0] != 0 ? 0 : (bf.normal[1] != 0 ? 1 : 2);
  const int t1 = (axis + 1) % 3, t2 = (axis + 2) % 3;
  const double factor = axis == 2 ? 1.0 : K0;  // a box face: vertical or lateral stress
  for (int k = 0; k < 4; ++k) {
    V3 r = load3(bf.centre.data());
    double* rp = &r.x;
    rp[t1] += lp_sa(k) * 0.5 * bf.extent[t1];
    rp[t2] += lp_sb(k) * 0.5 * bf.extent[t2];
    const double depth = z_top - geostatic_height(z_block + bf.centre[2], z_block + r.z);
    const double sigma = rho_g * depth * factor;
    add(r, (-sigma * bf.area / 4) * load3(bf.normal.data()));
  }
}

// The hold of an unfired cavity face: the geostatic joint force of the charge block it borders
// (nothing without a geostatic state), as geostatic_face_forces gives it.
template <typename Add>
void hold_face_forces(const DemConfig& config, const BoundaryFace& bf, double z_block, Add&& add) {
  if (!config.geostatic || !(config.gravity > 0)) return;
  // (The charge lies below the top: depth > 0.)
  geostatic_face_forces(bf, config.domain_max[2], z_block, config.rock.density * config.gravity,
                        config.lateral_pressure_coefficient, add);
}
}  // namespace

void DemModel::set_up_boundaries(const BlockMesh& mesh) {
  Blocks& B = blocks_;
  loaded_faces_.clear(), loaded_blocks_.clear(), top_faces_.clear();
  std::vector<double> pressure;  // kept through a split: the gas acts on the new faces alike
  for (const auto& q : charges_) pressure.push_back(q.pressure);
  charges_.clear();
  charges_.resize(config_.charges.size());
  for (std::size_t k = 0; k < pressure.size() && k < charges_.size(); ++k)
    charges_[k].pressure = pressure[k];
  const double rho = config_.rock.density, g = config_.gravity;
  const double z_top = config_.domain_max[2], K0 = config_.lateral_pressure_coefficient;
  boundary_faces_ = mesh.boundary;
  for (const auto& bf : mesh.boundary) {
    const int b = bf.block;
    if (on_cavity(bf.side)) {
      if (partition_->owns(b)) {
        ChargeState& q = charges_[std::size_t(bf.side - cavity_side)];
        q.faces.push_back({b, -1, bf.centre, bf.normal, bf.area});
        loaded_blocks_.push_back(b);
        // Until the face is fired it carries the geostatic joint force of the charge's block,
        // at the 4 lp points as set_up_geostatic_state loads every joint.
        V3 F{0, 0, 0}, M{0, 0, 0};
        hold_face_forces(config_, bf, B.x[3 * b + 2],
                         [&](const V3& r, const V3& f) { F = F + f, M = M + cross(r, f); });
        q.hold_force.insert(q.hold_force.end(), {F.x, F.y, F.z});
        q.hold_moment.insert(q.hold_moment.end(), {M.x, M.y, M.z});
      }
      continue;
    }
    if (bf.side == 5 && partition_->owns(b)) top_faces_.emplace_back(b, bf.centre);
    const SideType type = config_.sides[bf.side];
    const int axis = bf.side / 2;
    if (type == SideType::viscous) {
      // Lysmer dashpots rho c A (eq. 16) with the lattice's own wave speeds.
      const auto [cp, cs] = lattice_speeds(2 * B.half[3 * b + axis]);
      for (int d = 0; d < 3; ++d)
        B.dashpot[3 * b + d] += rho * (d == axis ? cp : cs) * bf.area;
      // Static boundary traction that keeps the geostatic state (lateral earth pressure on the
      // sides, the overburden on a viscous bottom), distributed on the 4 lp points.
      const bool lateral = axis < 2 && config_.lateral_earth_pressure;
      const bool bottom = bf.side == 4 && config_.lateral_earth_pressure;
      if ((lateral || bottom) && g > 0) {
        geostatic_face_forces(bf, z_top, B.x[3 * b + 2], rho * g, K0,
                              [&](const V3& r, const V3& F) {
                                add3(&B.static_force[3 * b], F);
                                add3(&B.static_moment[3 * b], cross(r, F));
                              });
      }
    }
  }
  for (int b = 0; b < int(B.n); ++b)
    for (int d = 0; d < 3; ++d) {
      B.f_ext_prev[3 * b + d] += B.static_force[3 * b + d];
      B.m_ext_prev[3 * b + d] = B.static_moment[3 * b + d];
    }

  for (std::size_t l = 0; l < config_.loads.size(); ++l) {
    const FaceLoad& load = config_.loads[l];
    int count = 0;
    for (const auto& bf : mesh.boundary) {
      if (bf.side != load.side) continue;
      bool inside = true;
      for (int d = 0; d < 3; ++d) {
        const double c = B.x[3 * bf.block + d] + bf.centre[d];
        inside = inside && c >= load.region_min[d] && c <= load.region_max[d];
      }
      if (!inside) continue;
      ++count;
      if (!partition_->owns(bf.block)) continue;
      loaded_faces_.push_back({bf.block, int(l), bf.centre, bf.normal, bf.area});
      loaded_blocks_.push_back(bf.block);
    }
    if (count == 0) {
      const std::string key = "Load " + std::to_string(l + 1) + "/Faces";
      throw io::InputError(key, side_names[load.side],
                           "the load must select at least one block face on a free or viscous "
                           "side inside its region",
                           "Check the side's boundary type and the load's Region min/max.");
    }
  }
  for (std::size_t k = 0; k < charges_.size(); ++k) {
    const Charge& c = config_.charges[k];
    ChargeState& q = charges_[k];
    ExplosiveProperties explosive = c.explosive;
    if (c.blocks_are_charge) explosive.mass = explosive.density * mesh.charge_volume[k];
    q.gas = std::make_unique<ExplosiveGas>(explosive, "Charge/");
    q.n_blocks = mesh.n_charge_blocks[k];
    for (const auto& cf : q.faces) {
      std::array<double, 3> x;
      for (int d = 0; d < 3; ++d) x[d] = blocks_.x[3 * cf.block + d] + cf.centre[d];
      q.face_x0.insert(q.face_x0.end(), x.begin(), x.end());
      q.fire_time.push_back(c.fire_time_at(x));
    }
    q.volume0 = q.volume = mesh.charge_volume[k];
  }
  // The thickness of the blocks on each cavity's wall (area-weighted over its faces, all ranks;
  // after a split, of the blocks there now): a cavity of blocks drives the elastic far field about
  // h / (2a) harder than the sphere of its volume (coupled.sharpe_convergence), so check reports it.
  std::vector<double> wall(2 * charges_.size(), 0.0);
  for (std::size_t k = 0; k < charges_.size(); ++k)
    for (const auto& cf : charges_[k].faces) {
      // Along the face's normal; a polyhedral block: the cube of its volume.
      double thickness = 0;
      if (contacts_.polygons)
        thickness = 2 * blocks_.half[3 * cf.block];
      else
        for (int d = 0; d < 3; ++d) thickness += 2 * std::abs(cf.normal[d]) * blocks_.half[3 * cf.block + d];
      wall[2 * k] += cf.area * thickness;
      wall[2 * k + 1] += cf.area;
    }
  if (!wall.empty())
    MPI_Allreduce(MPI_IN_PLACE, wall.data(), int(wall.size()), MPI_DOUBLE, MPI_SUM, comm_);
  for (std::size_t k = 0; k < charges_.size(); ++k)
    charges_[k].wall_block = wall[2 * k + 1] > 0 ? wall[2 * k] / wall[2 * k + 1] : 0.0;
  std::sort(loaded_blocks_.begin(), loaded_blocks_.end());
  loaded_blocks_.erase(std::unique(loaded_blocks_.begin(), loaded_blocks_.end()),
                       loaded_blocks_.end());
  // Face loads start at their t = 0 value for the ledger's trapezoid.
  for (const auto& lf : loaded_faces_) {
    const FaceLoad& load = config_.loads[lf.load];
    const double p = load.history.value(0);
    const V3 F = load.traction ? (p * lf.area) * load3(load.direction.data())
                               : (-p * lf.area) * load3(lf.normal.data());
    add3(&B.f_ext_prev[3 * lf.block], F);
    add3(&B.m_ext_prev[3 * lf.block], cross(load3(lf.centre.data()), F));
  }
}

void DemModel::set_up_geostatic_state() {
  // sigma_v = rho g depth, sigma_h = K0 sigma_v on every lp point; with rigid blocks and these
  // joint forces every block is in equilibrium (weight = difference of top and bottom forces,
  // lateral forces and moments cancel, also across level changes: geostatic_height).
  const double rho = config_.rock.density, g = config_.gravity;
  const double z_top = config_.domain_max[2], K0 = config_.lateral_pressure_coefficient;
  Contacts& C = contacts_;
  if (C.polygons) {
    // Each lp point takes sigma n at its own height (the 4 points carry the polygon's moments):
    // the normal part as the spring's opening, the rest as its shear force on j, -sigma n A_s
    // minus its normal part.
    for (std::size_t c = 0; c < C.n; ++c) {
      const int i = C.i[c];
      const V3 n = load3(&C.ni[3 * c]);
      const V3 r0 = load3(&blocks_.x[3 * i]) + load3(&C.ci[3 * c]);
      for (int k = 0; k < 4; ++k) {
        const V3 x = r0 + lp_sa(k) * load3(&C.a[3 * c]) + lp_sb(k) * load3(&C.b[3 * c]);
        const double sigma_v = rho * g * std::max(0.0, z_top - x.z);
        const V3 t = (-sigma_v) * V3{K0 * n.x, K0 * n.y, n.z};  // sigma n, tension positive
        const double tn = dot(t, n);
        C.delta[4 * c + k] = tn * C.area[c] / C.kn[c];
        store3(&C.fs[12 * c + 3 * k], (-C.area[c]) * (t - tn * n));
      }
    }
    return;
  }
  for (std::size_t c = 0; c < C.n; ++c) {
    const int i = C.i[c];
    const bool vertical = C.ni[3 * c + 2] != 0;
    const double z0 = blocks_.x[3 * i + 2] + C.ci[3 * c + 2];
    for (int k = 0; k < 4; ++k) {
      const double z = geostatic_height(z0, z0 + lp_sa(k) * C.a[3 * c + 2] + lp_sb(k) * C.b[3 * c + 2]);
      const double sigma_v = rho * g * std::max(0.0, z_top - z);
      const double sigma = vertical ? sigma_v : K0 * sigma_v;
      C.delta[4 * c + k] = -sigma * C.area[c] / C.kn[c];
    }
  }
}


void DemModel::compute_critical_time_step() {
  // Gershgorin-type bound: K <= 2 blockdiag(K_bb) for a sum of two-body springs, hence
  // omega_max^2 <= 2 max_b lambda_max(M_b^-1/2 K_bb M_b^-1/2) with the 6x6 translation-rotation
  // stiffness K_bb of block b. dt_crit = 2 / omega_max.
  const Contacts& C = contacts_;
  const Blocks& B = blocks_;
  // The joint dashpots likewise give a bound on the damping rate: C <= 2 blockdiag(C_bb).
  const bool damped = config_.contact_damping_ratio > 0;
  std::vector<Mat6> K(B.n), D(damped ? B.n : 0);
  std::vector<std::uint8_t> has(B.n, 0);
  for (std::size_t c = 0; c < C.n; ++c)
    for (int side = 0; side < 2; ++side) {
      const int b = side ? C.j[c] : C.i[c];
      if (b < 0 || !partition_->owns(b)) continue;
      if (!has[b]) {
        K[b].setZero(), has[b] = 1;
        if (damped) D[b].setZero();
      }
      add_joint_springs(C, c, side, K[b], damped ? &D[b] : nullptr);
    }
  double bounds[2] = {0, 0};  // max lambda of M^-1/2 K M^-1/2 and of M^-1/2 C M^-1/2
  joint_rate_.assign(2 * B.n, 0.0);
  for (int b = partition_->begin(); b < partition_->end(); ++b) {
    if (!has[b]) continue;
    const auto r = block_rates(B, b, K[b], damped ? &D[b] : nullptr);
    joint_rate_[2 * b] = r[0], joint_rate_[2 * b + 1] = r[1];
    bounds[0] = std::max(bounds[0], r[0]);
    bounds[1] = std::max(bounds[1], r[1]);
  }
  MPI_Allreduce(MPI_IN_PLACE, bounds, 2, MPI_DOUBLE, MPI_MAX, comm_);
  joint_rate_max_[0] = bounds[0], joint_rate_max_[1] = bounds[1];
  // The isotropic rock's volumetric coupling is not a sum of two-body springs: its own bound,
  // added by Weyl's inequality (bounds[0] enters as omega^2 = 2 bounds[0]).
  if (volumetric_) bounds[0] += 0.5 * volumetric_->stiffness_bound(B, C, *partition_);
  // The detonation gas is a stiff spring on the cavity faces: dP/dV = -gamma P / V couples them
  // all, K_gas = (gamma P / V) g g^T with g_b = sum of A n (and r x A n) over block b's cavity
  // faces, so lambda_max(M^-1 K_gas) = (gamma P / V) g^T M^-1 g exactly; Weyl's inequality adds
  // it to the joints' bound.
  // Several charges: their springs act on different blocks unless cavities share a block, so
  // the largest bound holds; where they share one, the sum (Weyl again).
  {
    std::vector<double> g(6 * B.n, 0.0);
    std::vector<int> charge_of(B.n, -1);
    double largest = 0, sum = 0;
    int shared = 0;
    for (std::size_t k = 0; k < charges_.size(); ++k) {
      const ChargeState& q = charges_[k];
      if (config_.charges[k].prescribed) continue;
      for (const auto& cf : q.faces) {
        const V3 an = cf.area * load3(cf.normal.data());
        const V3 m = cross(load3(cf.centre.data()), an);
        add3(&g[6 * cf.block], an);
        add3(&g[6 * cf.block + 3], m);
        if (charge_of[cf.block] >= 0 && charge_of[cf.block] != int(k)) shared = 1;
        charge_of[cf.block] = int(k);
      }
      // Over the (owned) blocks of its faces in block order: the same sum as over all blocks.
      std::vector<int> touched;
      for (const auto& cf : q.faces) touched.push_back(cf.block);
      std::sort(touched.begin(), touched.end());
      touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
      double gMg = 0;
      for (int b : touched) {
        double* gb = &g[6 * b];
        gMg += (gb[0] * gb[0] + gb[1] * gb[1] + gb[2] * gb[2]) / B.mass[b];
        if (B.inv_inertia.empty()) {
          for (int d = 0; d < 3; ++d) gMg += gb[3 + d] * gb[3 + d] / B.inertia[3 * b + d];
        } else {
          const auto Ig = times_inverse_inertia(B, b, {gb[3], gb[4], gb[5]}, false);
          for (int d = 0; d < 3; ++d) gMg += gb[3 + d] * Ig[d];
        }
      }
      for (const auto& cf : q.faces)
        for (int d = 0; d < 6; ++d) g[6 * cf.block + d] = 0;
      MPI_Allreduce(MPI_IN_PLACE, &gMg, 1, MPI_DOUBLE, MPI_SUM, comm_);
      const double v = config_.charges[k].charge_equivalent ? q.gas->charge_volume() : q.volume0;
      const double bound = config_.charges[k].explosive.gamma * q.gas->pressure(v) / v * gMg;
      largest = std::max(largest, bound);
      sum += bound;
    }
    MPI_Allreduce(MPI_IN_PLACE, &shared, 1, MPI_INT, MPI_MAX, comm_);
    gas_stiffness_bound_ = shared ? sum : largest;
    bounds[0] += 0.5 * gas_stiffness_bound_;  // bounds[0] enters as omega^2 = 2 bounds[0]
  }
  extra_rate_ = bounds[0] - joint_rate_max_[0];
  dt_critical_ = critical_step_for(bounds[0], bounds[1]);
}

double DemModel::critical_step_for(double rate, double damping_rate) const {
  if (rate <= 0) return std::numeric_limits<double>::infinity();
  // Lagged (explicit) joint damping lowers the limit. A mode m u'' + c u' + k u = 0 is stable
  // for dt <= (sqrt(4 w^2 + c^2) - c) / w^2 (= 2 (sqrt(1 + xi^2) - xi) / w), which decreases in
  // both w and c/m: the bounds w_max and (c/m)_max give a safe step for every mode.
  const double w = std::sqrt(2 * rate), c = 2 * damping_rate;
  return (std::sqrt(4 * w * w + c * c) - c) / (w * w);
}

void DemModel::adopt_critical_step() {
  if (dt_ > config_.safety_factor * dt_critical_) dt_ = config_.safety_factor * dt_critical_;
  // The first kick after the change spans the mean of the last and the new step, with the new,
  // stiffer springs. Near the limit its kick x drift would exceed the new step's square and
  // that one step would amplify the motion (omega^2 h_kick h_drift > 4): shorten it so that
  // 1/2 (dt_last + dt_1) dt_1 = dt^2, then go on at dt.
  const double dt_last = last_drift();
  if (dt_ < dt_last) {
    dt_resume_ = dt_;
    dt_ = 0.5 * (std::sqrt(dt_last * dt_last + 8 * dt_ * dt_) - dt_last);
  }
}

double DemModel::finest_block_size() const {
  double h = std::numeric_limits<double>::max();
  for (std::size_t b = 0; b < blocks_.n; ++b)
    for (int d = 0; d < 3; ++d) h = std::min(h, 2 * blocks_.half[3 * b + d]);
  return h;
}

double DemModel::memory_bytes() const {
  // Per block: 52 doubles of state; per contact: 24 doubles + 4 lp x 4 doubles + flags.
  // The isotropic rock's coupling: 7 doubles and a flag per block; 2 indices, 2 weights and
  // the step's normal per contact.
  const double coupling = volumetric_ ? double(blocks_.n) * 57 + double(contacts_.n) * 56 : 0.0;
  const double detection =
      detection_ ? detection_->memory_bytes() + double(contacts_.n) + 16.0 * blocks_.n : 0.0;
  return double(blocks_.n) * (52 * 8 + 8) + double(contacts_.n) * (24 * 8 + 16 * 8 + 4 + 16) +
         coupling + detection;
}

template <bool with_energy, bool polygons>
void DemModel::contact_forces() {
  Blocks& B = blocks_;
  Contacts& C = contacts_;
  const int b0 = partition_->begin(), b1 = partition_->end();
  std::fill(B.f.begin() + 3 * b0, B.f.begin() + 3 * b1, 0.0);
  std::fill(B.m.begin() + 3 * b0, B.m.begin() + 3 * b1, 0.0);
  // The relative displacement since the last step is that of the last drift, x_n - x_(n-1).
  const double dt = last_drift();
  const Strength strength = strength_;
  TiledSum &elastic = step_sums_[kElastic], &tie_elastic = step_sums_[kTieElastic];
  TiledSum &friction = step_sums_[kFriction], &breakage = step_sums_[kBreakage];
  TiledSum& damping = step_sums_[kDamping];

  const bool detecting = detection_ != nullptr;
  if (n_tie_faces_ > 0) tie_last_ = tie_force_;
  for (std::size_t c = 0; c < C.n; ++c) {
    // A released joint carries nothing: contact detection has its pair.
    if (detecting && C.released[c]) continue;
    const int i = C.i[c], j = C.j[c];
    const int ax = C.axis[c], t1 = ax == 2 ? 0 : ax + 1, t2 = ax == 0 ? 2 : ax - 1;
    const double sg = C.sign[c], la = C.a_len[c], lb = C.b_len[c];
    auto column = [](const double* R, int k) { return V3{R[k], R[3 + k], R[6 + k]}; };
    const double* Ri = &B.R[9 * i];
    const V3 ci = rotate(Ri, load3(&C.ci[3 * c]));
    V3 ai, bi, ni;
    if (polygons) {
      ai = rotate(Ri, load3(&C.a[3 * c])), bi = rotate(Ri, load3(&C.b[3 * c]));
      ni = rotate(Ri, load3(&C.ni[3 * c]));
    } else {
      ai = la * column(Ri, t1), bi = lb * column(Ri, t2), ni = sg * column(Ri, ax);
    }
    const V3 vi = load3(&B.v[3 * i]), wi = load3(&B.w[3 * i]);
    V3 cj{0, 0, 0}, aj{0, 0, 0}, bj{0, 0, 0}, nj{0, 0, 0}, vj{0, 0, 0}, wj{0, 0, 0};
    if (j >= 0) {
      const double* Rj = &B.R[9 * j];
      cj = rotate(Rj, load3(&C.cj[3 * c]));
      if (polygons) {
        aj = rotate(Rj, load3(&C.a[3 * c])), bj = rotate(Rj, load3(&C.b[3 * c]));
        nj = rotate(Rj, load3(&C.nj[3 * c]));
      } else {
        aj = la * column(Rj, t1), bj = lb * column(Rj, t2), nj = (-sg) * column(Rj, ax);
      }
      vj = load3(&B.v[3 * j]), wj = load3(&B.w[3 * j]);
    } else if (polygons) {
      nj = load3(&C.nj[3 * c]);  // a wall does not turn
    } else {
      (&nj.x)[ax] = -sg;  // a wall does not turn
    }
    // Contact frame (eq. 9-11): the mean of the two face normals, from i towards j. Blocks
    // thrown out of a crater can tumble until the two normals nearly cancel: then i's decides.
    V3 n = ni - nj;
    const double nn = dot(n, n);
    n = nn > 1e-12 ? (1 / std::sqrt(nn)) * n : ni;
    JointMotion motion;
    motion.n = n;
    if (volumetric_) store3(&contact_normal_[3 * c], n);

    const double h = 0.5 * dt;
    motion.twist = h * dot(wi + wj, n);  // dt x mean spin about the normal
    // Relative velocity of j's lp point w.r.t. i's (eq. 6-8) with the lever arms at mid-step,
    // r - dt/2 w x r (the midpoint rule keeps a rigid rotation exact to third order). It is
    // linear in the lp offsets, so v_rel(k) = V0 + s_a VA + s_b VB per face.
    const V3 ci_m = ci - h * cross(wi, ci), ai_m = ai - h * cross(wi, ai), bi_m = bi - h * cross(wi, bi);
    const V3 cj_m = cj - h * cross(wj, cj), aj_m = aj - h * cross(wj, aj), bj_m = bj - h * cross(wj, bj);
    const V3 V0 = (vj - vi) + cross(wj, cj_m) - cross(wi, ci_m);
    const V3 VA = cross(wj, aj_m) - cross(wi, ai_m);
    const V3 VB = cross(wj, bj_m) - cross(wi, bi_m);
    const int tie = C.tie[c];
    for (int k = 0; k < 4; ++k) {
      motion.vrel[k] = V0 + lp_sa(k) * VA + lp_sb(k) * VB;
      // A tie's wall moves with the far field at its lp point.
      if (tie >= 0) motion.vrel[k] = motion.vrel[k] + load3(&tie_velocity_[12 * tie + 3 * k]);
      motion.du[k] = dt * motion.vrel[k];
    }
    // A broken joint whose two lp points have truly moved apart (a normal gap, or overlap,
    // beyond half the thinner block; or slid past each other by a whole face) no longer touches
    // there: its normal displacement is taken from the real gap, never below zero, so that it
    // carries no force and picks up contact again only when the points truly come back. The
    // incremental sum of eq. 6-8 drifts once blocks turn far: without this, tumbling ejecta
    // can find their old joints "compressed" and blow up.
    // With contact detection a fixed wall's broken joint is judged the same way (its lp points
    // stay where the face was at the start), and a joint apart at all 4 points is released.
    const bool wall_gap = detecting && j < 0 && tie < 0;
    if (C.broken[4 * c] != 0 && (j >= 0 || wall_gap)) {
      // (A polygon's blocks: half is that of the cube of their volume.)
      const int rax = polygons ? 0 : ax;
      const double reach_n = j >= 0 ? std::min(B.half[3 * i + rax], B.half[3 * j + rax])
                                    : B.half[3 * i + rax];
      const double reach_t = 4 * std::max(la, lb);  // the face's edge
      V3 d0, da, db;
      if (j >= 0) {
        d0 = (load3(&B.x[3 * j]) + cj) - (load3(&B.x[3 * i]) + ci), da = aj - ai, db = bj - bi;
      } else {
        V3 a0{0, 0, 0}, b0{0, 0, 0};
        if (polygons) {
          a0 = load3(&C.a[3 * c]), b0 = load3(&C.b[3 * c]);
        } else {
          (&a0.x)[t1] = la, (&b0.x)[t2] = lb;
        }
        d0 = (load3(&B.x0[3 * i]) + load3(&C.ci[3 * c])) - (load3(&B.x[3 * i]) + ci);
        da = a0 - ai, db = b0 - bi;
      }
      // Released: every point truly away (a gap, or slid past), not sunk into the other block.
      bool all_apart = true;
      for (int k = 0; k < 4; ++k) {
        const V3 g = d0 + lp_sa(k) * da + lp_sb(k) * db;
        const double gn = dot(g, n);
        const V3 gt = g - gn * n;
        const bool slid = dot(gt, gt) > reach_t * reach_t;
        motion.apart[k] = std::fabs(gn) > reach_n || slid;
        motion.gap_n[k] = std::max(0.0, gn);
        all_apart = all_apart && (gn > reach_n || slid);
      }
      if (detecting && all_apart) {
        C.released[c] = 1;
        const auto p = joint_pair(c);
        detection_->release(p[0], p[1]);
        released_now_.push_back(c);
      }
    }
    // The joint law of the face (dem/joint_law.h); a tie breaks only if ties may.
    const JointFace face{C.kn[c], C.ks[c], C.damping[c], C.area[c],
                         tie < 0 || config_.ties_breakable,
                         volumetric_ ? -4 * volumetric_->tension(c) : 0.0};
    const JointResponse r = joint_law<with_energy>(face, strength, motion, joint_state(C, c));
    if (r.past_split_threshold) broke_since_check_[c] = 1;
    // Forces and moments to the centroids (eq. 12-15), summed per face.
    V3 force{0, 0, 0}, f_a{0, 0, 0}, f_b{0, 0, 0};
    for (int k = 0; k < 4; ++k) {
      if (tie >= 0) store3(&tie_force_[12 * tie + 3 * k], r.f[k]);  // on the far field
      force = force + r.f[k];
      f_a = f_a + lp_sa(k) * r.f[k];
      f_b = f_b + lp_sb(k) * r.f[k];
    }
    // sum_k r_k x f_k with r_k = c + s_a a + s_b b.
    const V3 mi = cross(ci, force) + cross(ai, f_a) + cross(bi, f_b);
    const V3 mj = cross(cj, force) + cross(aj, f_a) + cross(bj, f_b);
    if (own_j_[c]) add3(&B.f[3 * j], force), add3(&B.m[3 * j], mj);
    if (own_i_[c]) {
      add3(&B.f[3 * i], -1.0 * force), add3(&B.m[3 * i], -1.0 * mi);
      if (with_energy) (tie >= 0 ? tie_elastic : elastic).add(i, r.elastic);
      friction.add(i, r.friction), breakage.add(i, r.breakage), damping.add(i, r.damping);
    }
  }
  if (volumetric_) {
    volumetric_forces();
    if (with_energy) volumetric_->add_energy(*partition_, elastic);
  }
  // The ties' work on the far field over the last drift, the wall having moved by dt v: the
  // forces at its two ends averaged, as the leapfrog's energy pairs them. Reckoned from the
  // forces at t = 0 (the first step's, at rest), as the far field's static state holds them,
  // so that the large geostatic part does not swamp it with round-off.
  if (n_tie_faces_ > 0 && tie_force_start_.empty()) tie_force_start_ = tie_last_ = tie_force_;
  for (std::size_t t = 0; t < tie_booked_by_.size(); ++t) {
    if (tie_booked_by_[t] < 0) continue;
    double w = 0;
    for (std::size_t k = 12 * t; k < 12 * t + 12; ++k)
      w += (tie_last_[k] + tie_force_[k] - 2 * tie_force_start_[k]) * tie_velocity_[k];
    step_sums_[kTieWork].add(tie_booked_by_[t], 0.5 * dt * w);
  }
  if (detecting) {
    if (!released_now_.empty()) update_joint_rates();
    detection_->add_forces<with_energy>(B, dt, {elastic, friction, damping});
  }
}

void DemModel::volumetric_forces() {
  // The strains at x_n, from the openings the joint law has just brought up to date.
  volumetric_->update(contacts_, *partition_, step_sums_[kBreakage]);
  Blocks& B = blocks_;
  const Contacts& C = contacts_;
  for (std::size_t c = 0; c < C.n; ++c) {
    const double P = volumetric_->tension(c);
    if (P == 0) continue;
    // The same tension at the 4 lp points: the resultant -4 P n acts on j at the face centre.
    const V3 n = load3(&contact_normal_[3 * c]);
    const V3 F = (-4 * P) * n;
    const int i = C.i[c], j = C.j[c];
    if (own_j_[c]) {
      add3(&B.f[3 * j], F);
      add3(&B.m[3 * j], cross(rotate(&B.R[9 * j], load3(&C.cj[3 * c])), F));
    }
    if (own_i_[c]) {
      add3(&B.f[3 * i], -1.0 * F);
      add3(&B.m[3 * i], -1.0 * cross(rotate(&B.R[9 * i], load3(&C.ci[3 * c])), F));
    }
    if (C.tie[c] >= 0)  // the far field takes j's share
      for (int k = 0; k < 4; ++k) add3(&tie_force_[12 * C.tie[c] + 3 * k], (-P) * n);
  }
}

std::vector<double> DemModel::current_cavity_volumes() {
  // The volume the cavity faces sweep, accumulated step by step: dV = sum A dx_f . n_out with
  // n_out = -(the block face's outward normal), so that the gas does exactly P dV of work on
  // the rock, also when face blocks tumble. (A divergence-theorem sum over the rigid faces would
  // miss the gaps opening at the cavity's edges; total displacements against the current normal
  // go wrong once a face turns.)
  std::vector<double> dv(charges_.size(), 0.0);
  for (std::size_t q = 0; q < charges_.size(); ++q) {
    ChargeState& c = charges_[q];
    for (std::size_t k = 0; k < c.faces.size(); ++k) {
      const auto& cf = c.faces[k];
      const double* R = &blocks_.R[9 * cf.block];
      const V3 xf = load3(&blocks_.x[3 * cf.block]) + rotate(R, load3(cf.centre.data()));
      const V3 n = rotate(R, load3(cf.normal.data()));
      dv[q] -= dot(xf - load3(&c.face_x0[3 * k]), n) * cf.area;
      store3(&c.face_x0[3 * k], xf);
    }
  }
  if (!dv.empty())
    MPI_Allreduce(MPI_IN_PLACE, dv.data(), int(dv.size()), MPI_DOUBLE, MPI_SUM, comm_);
  for (std::size_t q = 0; q < charges_.size(); ++q) dv[q] += charges_[q].volume;
  return dv;
}

void DemModel::external_forces() {
  Blocks& B = blocks_;
  for (int b : loaded_blocks_)
    for (int d = 0; d < 3; ++d) f_load_[3 * b + d] = m_load_[3 * b + d] = 0;
  // Detonation gas on each current cavity (eq. 19-20), or a prescribed history; a column's
  // faces once its detonation front has passed them.
  const std::vector<double> volumes = current_cavity_volumes();
  for (std::size_t k = 0; k < charges_.size(); ++k) {
    const Charge& q = config_.charges[k];
    ChargeState& c = charges_[k];
    c.volume = volumes[k];
    const double since = time_ - q.detonation_time;
    c.pressure = since < 0 || !q.fires ? 0.0
                 : q.prescribed ? q.history.value(since)
                 : c.gas->pressure(q.charge_equivalent
                                       ? c.gas->charge_volume() + c.volume - c.volume0
                                       : c.volume);
    for (std::size_t f = 0; f < c.faces.size(); ++f) {
      if (time_ < c.fire_time[f]) {
        add3(&f_load_[3 * c.faces[f].block], load3(&c.hold_force[3 * f]));
        add3(&m_load_[3 * c.faces[f].block], load3(&c.hold_moment[3 * f]));
        continue;
      }
      const auto& cf = c.faces[f];
      const double* R = &B.R[9 * cf.block];
      const V3 F = (-c.pressure * cf.area) * rotate(R, load3(cf.normal.data()));
      add3(&f_load_[3 * cf.block], F);
      add3(&m_load_[3 * cf.block], cross(rotate(R, load3(cf.centre.data())), F));
    }
  }
  for (const auto& lf : loaded_faces_) {
    const FaceLoad& load = config_.loads[lf.load];
    const double p = load.history.value(time_);
    const double* R = &B.R[9 * lf.block];
    const V3 F = load.traction ? (p * lf.area) * load3(load.direction.data())
                               : (-p * lf.area) * rotate(R, load3(lf.normal.data()));
    add3(&f_load_[3 * lf.block], F);
    add3(&m_load_[3 * lf.block], cross(rotate(R, load3(lf.centre.data())), F));
  }
}

template <bool with_energy>
void DemModel::integrate() {
  Blocks& B = blocks_;
  // Leapfrog with a step that may change (blocks split): the kick spans the mean of the last
  // and the next drift, and the work of the last step is paired with the last drift's length.
  const double dt = dt_, alpha = config_.mass_damping;
  const V3 g = config_.gravity * load3(config_.gravity_direction.data());
  const double dt_last = last_drift();
  const double dt_kick = 0.5 * (dt_last + dt);
  const double a_rot = 0.5 * alpha * dt_kick;
  TiledSum &damping = step_sums_[kDamping], &boundary = step_sums_[kBoundary];
  TiledSum &external = step_sums_[kExternal], &kinetic = step_sums_[kKinetic];
  for (int b = partition_->begin(); b < partition_->end(); ++b) {
    const double m = B.mass[b];
    // Translation, with time-centred viscous terms (mass damping and boundary dashpots):
    // m (v+ - v-)/dt = F - c (v+ + v-)/2.
    const V3 f_ext = load3(&B.static_force[3 * b]) + load3(&f_load_[3 * b]) + m * g;
    const V3 f = load3(&B.f[3 * b]) + f_ext;
    const V3 v_old = load3(&B.v[3 * b]);
    double v_new[3], f_visc[3];
    const double* fo = &v_old.x;
    const double* ff = &f.x;
    for (int d = 0; d < 3; ++d) {
      const double cb = B.dashpot[3 * b + d], c = cb + alpha * m;
      v_new[d] = ((m / dt_kick - 0.5 * c) * fo[d] + ff[d]) / (m / dt_kick + 0.5 * c);
      f_visc[d] = -0.5 * c * (fo[d] + v_new[d]);
      if (c > 0) {
        const double work = -0.5 * dt_last * fo[d] * (B.f_visc_prev[3 * b + d] + f_visc[d]);
        boundary.add(b, work * cb / c);
        damping.add(b, work * (c - cb) / c);
      }
      B.f_visc_prev[3 * b + d] = f_visc[d];
      B.v[3 * b + d] = v_new[d];
      B.x[3 * b + d] += dt * v_new[d];
    }
    // Rotation: angular momentum is the integrated variable; M includes joint moments.
    const V3 m_ext = load3(&B.static_moment[3 * b]) + load3(&m_load_[3 * b]);
    const V3 M = load3(&B.m[3 * b]) + m_ext;
    const V3 L_old = load3(&B.L[3 * b]);
    const V3 w_old = load3(&B.w[3 * b]);
    const V3 L_new = (1 / (1 + a_rot)) * ((1 - a_rot) * L_old + dt_kick * M);
    if (alpha > 0) {
      const V3 m_visc = (-0.5 * alpha) * (L_old + L_new);
      damping.add(b, -0.5 * dt_last * dot(w_old, load3(&B.m_visc_prev[3 * b]) + m_visc));
      store3(&B.m_visc_prev[3 * b], m_visc);
    }
    external.add(b, 0.5 * dt_last * (dot(v_old, load3(&B.f_ext_prev[3 * b]) + f_ext) +
                                     dot(w_old, load3(&B.m_ext_prev[3 * b]) + m_ext)));
    store3(&B.f_ext_prev[3 * b], f_ext);
    store3(&B.m_ext_prev[3 * b], m_ext);
    store3(&B.L[3 * b], L_new);

    const double* I = &B.inertia[3 * b];
    double* R = &B.R[9 * b];
    double* q = &B.q[4 * b];
    V3 w;
    const bool tensor = !B.inv_inertia.empty();
    if (!tensor && I[0] == I[1] && I[1] == I[2]) {
      w = (1 / I[0]) * L_new;
    } else {
      // omega = R I^-1 R^T L at mid-step: predict the half-step orientation once.
      auto omega = [&](const double* Rm) {
        const V3 Lb = rotate_back(Rm, L_new);
        if (tensor) return rotate(Rm, rotate(&B.inv_inertia[9 * b], Lb));  // R I^-1 Lb
        return rotate(Rm, V3{Lb.x / I[0], Lb.y / I[1], Lb.z / I[2]});
      };
      double q_mid[4] = {q[0], q[1], q[2], q[3]}, R_mid[9];
      rotate_quaternion(q_mid, (0.5 * dt) * omega(R));
      quaternion_to_matrix(q_mid, R_mid);
      w = omega(R_mid);
    }
    store3(&B.w[3 * b], w);
    rotate_quaternion(q, dt * w);
    quaternion_to_matrix(q, R);
    if (with_energy) kinetic.add(b, 0.5 * m * dot(v_old, load3(v_new)) + 0.5 * dot(w_old, L_new));
  }
  dt_drift_ = dt;
}

void DemModel::step() {
  const bool e = energy_step_;
  if (contacts_.polygons)
    e ? contact_forces<true, true>() : contact_forces<false, true>();
  else
    e ? contact_forces<true, false>() : contact_forces<false, false>();
  external_forces();
  if (e)
    integrate<true>();
  else
    integrate<false>();
  book_step_sums(e);
  partition_->exchange({{&blocks_.x, 3}, {&blocks_.v, 3}, {&blocks_.w, 3}, {&blocks_.R, 9}});
  track_surface_speed();
  time_ += dt_;
  ++steps_;
  energy_step_ = false;
  if (dt_resume_ > 0) dt_ = dt_resume_, dt_resume_ = 0;
  if (detection_) {
    // The contacts of this step may need a shorter step than the joints (never a longer one).
    const auto rate = detection_->end_step(blocks_, joint_rate_);
    const double dt_crit = critical_step_for(
        std::max(joint_rate_max_[0], rate.stiffness) + extra_rate_,
        std::max(joint_rate_max_[1], rate.damping));
    if (dt_crit < dt_critical_) {
      // 1% below what the contacts need now, so that the levers' small changes from step to
      // step do not change it every step.
      dt_critical_ = 0.99 * dt_crit;
      adopt_critical_step();
    }
  }
  if (config_.splitting.enabled && steps_ % unsigned(config_.splitting.check_interval) == 0) {
    const auto split = blocks_to_split();
    if (!split.empty()) split_blocks(split);
  }
}

void DemModel::track_surface_speed() {
  for (const auto& [b, centre] : top_faces_) {
    const V3 v = load3(&blocks_.v[3 * b]) +
                 cross(load3(&blocks_.w[3 * b]), rotate(&blocks_.R[9 * b], load3(centre.data())));
    peak_surface_speed_[b] = std::max(peak_surface_speed_[b], std::sqrt(dot(v, v)));
  }
}

std::vector<DemModel::TiePoint> DemModel::tie_points() const {
  // Each tie is computed on one rank (its block's owner): it fills its points, the sum over
  // ranks has them all.
  const std::size_t n = n_tie_points();
  std::vector<double> data(14 * n, 0.0);
  const Contacts& C = contacts_;
  for (std::size_t c = 0; c < C.n; ++c) {
    if (C.tie[c] < 0 || !own_i_[c]) continue;
    const int i = C.i[c];
    const V3 n_i = load3(&C.ni[3 * c]);
    for (int k = 0; k < 4; ++k) {
      double* d = &data[14 * (4 * C.tie[c] + k)];
      const V3 x = load3(&blocks_.x0[3 * i]) + load3(&C.ci[3 * c]) + lp_sa(k) * load3(&C.a[3 * c]) +
                   lp_sb(k) * load3(&C.b[3 * c]);
      const V3 f = lp_normal_force(C, c, k) * n_i + load3(&C.fs[12 * c + 3 * k]);
      store3(d, x);
      store3(d + 3, n_i);
      // (the isotropic rock's ties are stiffer by what the block's strain adds to their opening)
      d[6] = C.kn[c] + (volumetric_ ? volumetric_->tie_normal_stiffness(c) : 0.0), d[7] = C.ks[c];
      store3(d + 8, f);
      d[11] = 1;
    }
  }
  MPI_Allreduce(MPI_IN_PLACE, data.data(), int(data.size()), MPI_DOUBLE, MPI_SUM, comm_);
  std::vector<TiePoint> out(n);
  for (std::size_t p = 0; p < n; ++p) {
    const double* d = &data[14 * p];
    out[p] = {{d[0], d[1], d[2]}, {d[3], d[4], d[5]}, d[6], d[7], {d[8], d[9], d[10]}};
  }
  return out;
}

void DemModel::book_step_sums(bool energy_step) {
  for (int t = 0; t < kTerms; ++t) {
    if (t == kKinetic || t == kElastic || t == kTieElastic) {
      if (energy_step) ledger_[t] = step_sums_[t].take();
    } else {
      step_sums_[t].take_into(ledger_[t]);
    }
  }
}

std::array<io::ExactSum, DemModel::kTerms> DemModel::ledger_over_ranks() const {
  std::array<io::ExactSum, kTerms> s = ledger_;
  std::vector<io::ExactSum*> all;
  for (auto& t : s) all.push_back(&t);
  io::ExactSum::sum_over_ranks(all, comm_);
  return s;
}

double DemModel::tie_work() const { return ledger_over_ranks()[kTieWork].value(); }

io::EnergyRow DemModel::energy() const {
  const auto s = ledger_over_ranks();
  io::EnergyRow r;
  r.kinetic = s[kKinetic].value(), r.elastic = s[kElastic].value();
  r.damping = s[kDamping].value(), r.friction = s[kFriction].value();
  r.breakage = s[kBreakage].value(), r.boundary = s[kBoundary].value();
  r.external = s[kExternal].value(), r.splitting = s[kSplitting].value();
  r.interface = s[kTieElastic].value();
  return r;
}

bool DemModel::has_non_finite() const {
  int bad = 0;
  for (int b = partition_->begin(); b < partition_->end() && !bad; ++b)
    for (int d = 0; d < 3; ++d)
      if (!std::isfinite(blocks_.v[3 * b + d]) || !std::isfinite(blocks_.x[3 * b + d]) ||
          !std::isfinite(blocks_.L[3 * b + d]))
        bad = 1;
  MPI_Allreduce(MPI_IN_PLACE, &bad, 1, MPI_INT, MPI_MAX, comm_);
  return bad != 0;
}

int DemModel::locate(const std::array<double, 3>& p) const {
  const Blocks& B = blocks_;
  if (voronoi_) {
    const V3 q = load3(p.data());
    for (std::size_t b = 0; b < B.n; ++b) {
      const V3 r = q - load3(&B.x0[3 * b]);
      if (dot(r, r) > 3 * 4 * B.half[3 * b] * B.half[3 * b]) continue;  // well outside
      if (voronoi_->shape(b).contains(q, 1e-12 * B.half[3 * b])) return int(b);
    }
    return -1;
  }
  for (std::size_t b = 0; b < B.n; ++b) {
    bool inside = true;
    for (int d = 0; d < 3 && inside; ++d)
      inside = std::fabs(p[d] - B.x0[3 * b + d]) <= B.half[3 * b + d] * (1 + 1e-12);
    if (inside) return int(b);
  }
  return -1;
}

std::array<double, 3> DemModel::point_velocity(int b, const std::array<double, 3>& p0) const {
  const Blocks& B = blocks_;
  const V3 r = rotate(&B.R[9 * b], V3{p0[0] - B.x0[3 * b], p0[1] - B.x0[3 * b + 1],
                                      p0[2] - B.x0[3 * b + 2]});
  const V3 v = load3(&B.v[3 * b]) + cross(load3(&B.w[3 * b]), r);
  return {v.x, v.y, v.z};
}

std::array<double, 3> DemModel::contact_force(std::size_t c) const {
  const Contacts& C = contacts_;
  const double* Ri = &blocks_.R[9 * C.i[c]];
  V3 n = rotate(Ri, load3(&C.ni[3 * c]));
  if (C.j[c] >= 0) n = n - rotate(&blocks_.R[9 * C.j[c]], load3(&C.nj[3 * c]));
  else n = n - load3(&C.nj[3 * c]);
  const double nn = dot(n, n);
  n = nn > 1e-12 ? (1 / std::sqrt(nn)) * n : rotate(Ri, load3(&C.ni[3 * c]));
  V3 f{0, 0, 0};
  for (int k = 0; k < 4; ++k) {
    f = f + lp_normal_force(C, c, k) * n + load3(&C.fs[12 * c + 3 * k]);
  }
  if (volumetric_) f = f + (-4 * volumetric_->tension(c)) * n;
  return {f.x, f.y, f.z};
}

std::vector<SurfaceBlock> DemModel::surface_blocks() const {
  const Blocks& B = blocks_;
  std::vector<int> joints(B.n, 0), broken(B.n, 0);
  for (std::size_t c = 0; c < contacts_.n; ++c) {
    const int nb = contacts_.broken[4 * c] != 0;
    if (own_i_[c]) ++joints[contacts_.i[c]], broken[contacts_.i[c]] += nb;
    if (own_j_[c]) ++joints[contacts_.j[c]], broken[contacts_.j[c]] += nb;
  }
  constexpr int stride = 12;
  std::vector<double> mine;
  for (const auto& bf : boundary_faces_) {
    const int b = bf.block;
    if (bf.side != 5 || !partition_->owns(b)) continue;
    for (int d = 0; d < 3; ++d) mine.push_back(B.x0[3 * b + d]);
    for (int d = 0; d < 3; ++d) mine.push_back(B.x[3 * b + d] - B.x0[3 * b + d]);
    for (int d = 0; d < 3; ++d) mine.push_back(B.v[3 * b + d]);
    mine.push_back(bf.area);
    mine.push_back(joints[b] > 0 && broken[b] == joints[b] ? 1.0 : 0.0);
    mine.push_back(peak_surface_speed_[b]);
  }
  const std::vector<double> all = partition_->gather_records(mine);
  std::vector<SurfaceBlock> out(all.size() / stride);
  for (std::size_t k = 0; k < out.size(); ++k) {
    const double* p = &all[stride * k];
    out[k] = {{p[0], p[1], p[2]}, {p[3], p[4], p[5]}, {p[6], p[7], p[8]}, p[9], p[10] > 0.5, p[11]};
  }
  return out;
}

io::ExactSum DemModel::stored_elastic_energy() const {
  const Contacts& C = contacts_;
  TiledSum e;
  e.reset(*partition_);
  for (std::size_t c = 0; c < C.n; ++c)
    for (int k = 0; k < 4 && own_i_[c] && C.tie[c] < 0; ++k) {  // (ties: interface)
      const double fn = lp_normal_force(C, c, k);
      const V3 fs = load3(&C.fs[12 * c + 3 * k]);
      e.add(C.i[c], fn * fn / (2 * C.kn[c]) + dot(fs, fs) / (2 * C.ks[c]));
    }
  if (volumetric_) volumetric_->add_energy(*partition_, e);
  // New contacts: a split starts contact detection afresh, so what they hold is re-meshed away.
  if (detection_) detection_->add_stored_energy(e);
  return e.take();
}

std::vector<int> DemModel::blocks_to_split() {
  const Contacts& C = contacts_;
  const Blocks& B = blocks_;
  const auto& sp = config_.splitting;
  std::vector<unsigned char> split(B.n, 0), keep(B.n, 0);
  auto mark = [&](std::size_t c) {
    for (int b : {C.i[c], C.j[c]})
      if (b >= 0 && B.level[b] < sp.max_level) split[b] = 1;
  };
  for (std::size_t b = 0; b < B.n; ++b) keep[b] = tie_block_[b];
  if (sp.criterion == SelfSplitting::Criterion::block_stress) {
    // The worst plane through the block: Mohr-Coulomb on its principal stresses (tension
    // positive, s1 >= s2 >= s3), (s1 - s3)/2 against c cos(phi) - (s1 + s3)/2 sin(phi), and the
    // tensile cut-off on s1. Every joint of an owned block is on this rank.
    std::fill(broke_since_check_.begin(), broke_since_check_.end(), std::uint8_t(0));
    const std::vector<double> sigma = mean_block_stress(B, C);
    const double phi = std::atan(strength_.tan_friction);
    const double f = sp.strength_fraction;
    for (int b = partition_->begin(); b < partition_->end(); ++b) {
      if (B.level[b] >= sp.max_level) continue;
      Eigen::Matrix3d s;
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) s(p, q) = sigma[9 * b + 3 * p + q];
      const Eigen::Vector3d e = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(s, Eigen::EigenvaluesOnly).eigenvalues();
      const double s1 = e[2], s3 = e[0];  // ascending
      const double shear = 0.5 * (s1 - s3);
      const double strength = strength_.cohesion * std::cos(phi) - 0.5 * (s1 + s3) * std::sin(phi);
      const bool sheared = strength > 0 ? shear >= f * strength : shear > 0;
      const bool pulled = strength_.tensile > 0 && s1 >= f * strength_.tensile;
      if (sheared || pulled) split[b] = 1;
    }
  }
  for (std::size_t c = 0; c < C.n && sp.criterion == SelfSplitting::Criterion::joints; ++c) {
    // A joint loaded past its strength within one step broke without being seen at the
    // threshold: it marks its blocks all the same.
    if (broke_since_check_[c]) {
      broke_since_check_[c] = 0;
      mark(c);
      continue;
    }
    if (C.broken[4 * c]) continue;
    double fn = 0;
    V3 fs{0, 0, 0};
    for (int k = 0; k < 4; ++k) {
      fn -= C.kn[c] * C.delta[4 * c + k];
      fs = fs + load3(&C.fs[12 * c + 3 * k]);
    }
    if (volumetric_) fn -= 4 * volumetric_->tension(c);  // the face's whole normal force
    const double area = 4 * C.area[c];
    const double shear_strength =
        strength_.cohesion_left(C.slip[c]) * strength_.cohesion * area + fn * strength_.tan_friction;
    const bool shear = shear_strength > 0 && std::sqrt(dot(fs, fs)) >= sp.strength_fraction * shear_strength;
    const bool tension = strength_.tensile > 0 && fn < 0 &&
                         -fn >= sp.strength_fraction * strength_.tensile * area;
    if (shear || tension) mark(c);
  }
  // Every rank must split the same blocks: a joint computed on either side marks them.
  MPI_Allreduce(MPI_IN_PLACE, split.data(), int(split.size()), MPI_UNSIGNED_CHAR, MPI_MAX, comm_);
  // Tied blocks never split, nor blocks whose split could make one split through the rule of one
  // level (across faces, edges and corners, and in a cascade through coarser blocks between):
  // a block of level l keeps off every tied block of level l_t < l by (l - l_t) of the coarsest
  // blocks (the far field's interface points must stay where they are). Checked for the blocks
  // to split only, against the tied blocks: the same on every rank (all blocks are known).
  if (n_tie_faces_ > 0) {
    double coarse = 0;
    for (std::size_t b = 0; b < B.n; ++b)
      for (int d = 0; d < 3; ++d) coarse = std::max(coarse, 2 * B.half[3 * b + d]);
    std::vector<std::size_t> tied;
    for (std::size_t b = 0; b < B.n; ++b)
      if (tie_block_[b]) tied.push_back(b);
    for (std::size_t b = 0; b < B.n; ++b) {
      if (!split[b] || keep[b]) continue;
      for (const std::size_t t : tied) {
        if (B.level[t] >= B.level[b]) continue;
        double gap = 0;  // box to box, largest over the axes (0 when they touch)
        for (int d = 0; d < 3; ++d)
          gap = std::max(gap, std::fabs(B.x0[3 * b + d] - B.x0[3 * t + d]) -
                                  B.half[3 * b + d] - B.half[3 * t + d]);
        if (gap < (B.level[b] - B.level[t]) * coarse * (1 + 1e-9)) {
          keep[b] = 1;
          break;
        }
      }
    }
  }
  std::vector<int> out;
  for (std::size_t b = 0; b < B.n; ++b)
    if (split[b] && !keep[b]) out.push_back(int(b));
  return out;
}

Contacts DemModel::take_all_contacts() {
  // What the split reads of the old joints: geometry, stiffness, area and the 4 lp states.
  Contacts& C = contacts_;
  if (partition_->n_ranks() == 1) {  // in global order already: moved, only what is read
    Contacts out;
    out.n = C.n;
    out.i = std::move(C.i), out.j = std::move(C.j), out.ci = std::move(C.ci);
    out.a = std::move(C.a), out.b = std::move(C.b), out.kn = std::move(C.kn);
    out.area = std::move(C.area), out.delta = std::move(C.delta), out.fs = std::move(C.fs);
    out.broken = std::move(C.broken), out.slip = std::move(C.slip), out.fd = std::move(C.fd);
    out.released = std::move(C.released);
    C = Contacts();
    return out;
  }
  // id, i, j, ci, a, b, kn, area, delta 4, fs 12, broken 4, slip (and the dashpot forces fd 12,
  // and the released flag with contact detection)
  const bool damped = !C.fd.empty(), detecting = !C.released.empty();
  const int stride = (damped ? 47 : 35) + (detecting ? 1 : 0);
  std::vector<double> mine;
  for (std::size_t c = 0; c < C.n; ++c) {
    if (!own_i_[c]) continue;
    mine.push_back(contact_ids_[c]);
    mine.push_back(C.i[c]);
    mine.push_back(C.j[c]);
    for (const auto* f : {&C.ci, &C.a, &C.b})
      for (int d = 0; d < 3; ++d) mine.push_back((*f)[3 * c + d]);
    mine.push_back(C.kn[c]);
    mine.push_back(C.area[c]);
    for (int k = 0; k < 4; ++k) mine.push_back(C.delta[4 * c + k]);
    for (int k = 0; k < 12; ++k) mine.push_back(C.fs[12 * c + k]);
    for (int k = 0; k < 4; ++k) mine.push_back(C.broken[4 * c + k]);
    mine.push_back(C.slip[c]);
    if (damped)
      for (int k = 0; k < 12; ++k) mine.push_back(C.fd[12 * c + k]);
    if (detecting) mine.push_back(C.released[c]);
  }
  const std::vector<double> all = partition_->gather_records(mine);
  const std::size_t n = all.size() / stride;
  Contacts out;
  out.n = n;
  out.i.resize(n), out.j.resize(n), out.ci.resize(3 * n), out.a.resize(3 * n), out.b.resize(3 * n);
  out.kn.resize(n), out.area.resize(n), out.delta.resize(4 * n), out.fs.resize(12 * n);
  out.broken.resize(4 * n);
  out.slip.resize(n);
  if (damped) out.fd.resize(12 * n);
  if (detecting) out.released.resize(n);
  for (std::size_t r = 0; r < n; ++r) {
    const double* p = &all[stride * r];
    const std::size_t c = std::size_t(p[0]);  // global order, as on one rank
    out.i[c] = int(p[1]), out.j[c] = int(p[2]);
    for (int d = 0; d < 3; ++d)
      out.ci[3 * c + d] = p[3 + d], out.a[3 * c + d] = p[6 + d], out.b[3 * c + d] = p[9 + d];
    out.kn[c] = p[12], out.area[c] = p[13];
    for (int k = 0; k < 4; ++k) out.delta[4 * c + k] = p[14 + k];
    for (int k = 0; k < 12; ++k) out.fs[12 * c + k] = p[18 + k];
    for (int k = 0; k < 4; ++k) out.broken[4 * c + k] = std::uint8_t(p[30 + k]);
    out.slip[c] = p[34];
    if (damped)
      for (int k = 0; k < 12; ++k) out.fd[12 * c + k] = p[35 + k];
    if (detecting) out.released[c] = std::uint8_t(p[stride - 1]);
  }
  C = Contacts();
  return out;
}

std::vector<double> DemModel::mean_block_stress(const Blocks& B, const Contacts& C,
                                                bool joints_only) const {
  std::vector<double> sigma(9 * B.n, 0.0);
  auto add = [&](int b, const V3& r, const V3& f) {
    const double* rr = &r.x;
    const double* ff = &f.x;
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) sigma[9 * b + 3 * p + q] += rr[p] * ff[q];
  };
  for (std::size_t c = 0; c < C.n; ++c) {
    const int i = C.i[c], j = C.j[c];
    const double* Ri = &B.R[9 * i];
    const V3 ci = load3(&C.ci[3 * c]), a = load3(&C.a[3 * c]), b = load3(&C.b[3 * c]);
    V3 n = cross(a, b);  // the joint normal, from i towards j (the face lies beyond i's centroid)
    n = (dot(n, ci) < 0 ? -1.0 : 1.0) / std::sqrt(dot(n, n)) * n;
    const V3 nw = rotate(Ri, n);
    for (int k = 0; k < 4; ++k) {
      const V3 f = lp_normal_force(C, c, k) * nw + load3(&C.fs[12 * c + 3 * k]);  // on j
      const V3 ri = rotate(Ri, ci + lp_sa(k) * a + lp_sb(k) * b);
      add(i, ri, -1.0 * f);
      if (j >= 0) add(j, load3(&B.x[3 * i]) + ri - load3(&B.x[3 * j]), f);
    }
    if (volumetric_ && !joints_only) {  // (C is this rank's contacts_ then)
      const V3 f = (-4 * volumetric_->tension(c)) * nw;
      const V3 ri = rotate(Ri, ci);
      add(i, ri, -1.0 * f);
      if (j >= 0) add(j, load3(&B.x[3 * i]) + ri - load3(&B.x[3 * j]), f);
    }
  }
  for (const auto& bf : boundary_faces_) {
    if (!on_cavity(bf.side)) continue;
    const std::size_t k = std::size_t(bf.side - cavity_side);
    std::array<double, 3> x0;
    for (int d = 0; d < 3; ++d) x0[d] = B.x0[3 * bf.block + d] + bf.centre[d];
    const double* R = &B.R[9 * bf.block];
    if (time_ < config_.charges[k].fire_time_at(x0)) {
      // Not fired: the face holds the rock (set_up_boundaries), lp point by lp point.
      hold_face_forces(config_, bf, B.x0[3 * bf.block + 2],
                       [&](const V3& r, const V3& f) { add(bf.block, rotate(R, r), rotate(R, f)); });
      continue;
    }
    add(bf.block, rotate(R, load3(bf.centre.data())),
        (-charges_[k].pressure * bf.area) * rotate(R, load3(bf.normal.data())));
  }
  for (std::size_t b = 0; b < B.n; ++b) {
    double* s = &sigma[9 * b];
    const double volume = voronoi_ ? B.mass[b] / config_.rock.density
                                        : 8 * B.half[3 * b] * B.half[3 * b + 1] * B.half[3 * b + 2];
    for (int p = 0; p < 3; ++p)
      for (int q = p; q < 3; ++q) s[3 * p + q] = s[3 * q + p] = 0.5 * (s[3 * p + q] + s[3 * q + p]) / volume;
  }
  return sigma;
}

std::size_t DemModel::split_blocks(const std::vector<int>& blocks) {
  // Every rank holds the whole block mesh and splits it the same way; it needs the whole state
  // from before: the blocks' from their owners, the joints' from the ranks that book them.
  // The cavity as the faces stand now, after the drift of the step just taken.
  const std::vector<double> cavity_volumes = current_cavity_volumes();
  for (auto* f : {&blocks_.x, &blocks_.v, &blocks_.L, &blocks_.w, &blocks_.f_ext_prev,
                  &blocks_.f_visc_prev, &blocks_.m_ext_prev, &blocks_.m_visc_prev})
    partition_->gather_all(*f, 3);
  partition_->gather_all(blocks_.q, 4);
  partition_->gather_all(blocks_.R, 9);
  partition_->gather_all(peak_surface_speed_, 1);
  const std::vector<double> old_peak = peak_surface_speed_;
  std::vector<double> old_strain, old_active;
  if (volumetric_) {
    old_strain = volumetric_->strain(), old_active = volumetric_->active();
    partition_->gather_all(old_strain, 1);
    partition_->gather_all(old_active, 1);
  }
  io::ExactSum elastic_before = stored_elastic_energy();
  io::ExactSum::sum_over_ranks({&elastic_before}, comm_);
  // New contacts' pairs, all of them, to carry over between blocks that do not split.
  const std::vector<double> old_pairs =
      detection_ ? partition_->gather_records(detection_->export_pairs()) : std::vector<double>();

  // The old state is taken, not copied, and what is built from the contacts is freed before
  // the new mesh is built: a split round's peak memory is the old and the new state side by side.
  const Blocks old = std::move(blocks_);
  blocks_ = Blocks();
  const Contacts old_c = take_all_contacts();
  volumetric_.reset();
  contact_normal_ = std::vector<double>();
  for (auto* v : {&own_i_, &own_j_, &broke_since_check_}) *v = std::vector<std::uint8_t>();
  contact_ids_ = std::vector<int>();
  // Joints only: the children carry their parent's volumetric strain themselves.
  const std::vector<double> old_stress = mean_block_stress(old, old_c, /*joints_only=*/true);
  std::vector<int> origin;
  std::vector<bool> is_child;
  if (voronoi_)
    voronoi_->split(blocks, origin, is_child);
  else
    builder_->split(blocks, origin, is_child);
  set_up_from_builder();
  peak_surface_speed_.resize(blocks_.n);
  for (std::size_t b = 0; b < blocks_.n; ++b) peak_surface_speed_[b] = old_peak[origin[b]];

  // Blocks: an unchanged block keeps its state; a child takes its parent's rigid motion with
  // the spin w' = I_p^-1 L_p consistent with the parent's angular momentum at this orientation.
  Blocks& B = blocks_;
  for (std::size_t b = 0; b < B.n; ++b) {
    const int o = origin[b];
    const double* R = &old.R[9 * o];
    for (int k = 0; k < 4; ++k) B.q[4 * b + k] = old.q[4 * o + k];
    for (int k = 0; k < 9; ++k) B.R[9 * b + k] = R[k];
    const double share = is_child[b] ? B.mass[b] / old.mass[o] : 1.0;
    for (int d = 0; d < 3; ++d) {
      B.f_ext_prev[3 * b + d] = share * old.f_ext_prev[3 * o + d];
      B.f_visc_prev[3 * b + d] = share * old.f_visc_prev[3 * o + d];
      B.m_ext_prev[3 * b + d] = share * old.m_ext_prev[3 * o + d];
      B.m_visc_prev[3 * b + d] = share * old.m_visc_prev[3 * o + d];
    }
    if (!is_child[b]) {
      for (int d = 0; d < 3; ++d) {
        B.x[3 * b + d] = old.x[3 * o + d], B.v[3 * b + d] = old.v[3 * o + d];
        B.L[3 * b + d] = old.L[3 * o + d], B.w[3 * b + d] = old.w[3 * o + d];
      }
      continue;
    }
    const V3 Lb = rotate_back(R, load3(&old.L[3 * o]));
    const auto w_body = times_inverse_inertia(old, std::size_t(o), {Lb.x, Lb.y, Lb.z}, false);
    const V3 w = rotate(R, V3{w_body[0], w_body[1], w_body[2]});
    const V3 r = rotate(R, load3(&B.x0[3 * b]) - load3(&old.x0[3 * o]));
    store3(&B.x[3 * b], load3(&old.x[3 * o]) + r);
    store3(&B.v[3 * b], load3(&old.v[3 * o]) + cross(w, r));
    store3(&B.w[3 * b], w);
    const V3 wb = rotate_back(R, w);
    if (B.inertia_tensor.empty()) {
      store3(&B.L[3 * b], rotate(R, V3{B.inertia[3 * b] * wb.x, B.inertia[3 * b + 1] * wb.y,
                                       B.inertia[3 * b + 2] * wb.z}));
    } else {
      store3(&B.L[3 * b], rotate(R, rotate(&B.inertia_tensor[9 * b], wb)));  // R I wb
    }
  }

  // The gas keeps its volume; the (new) cavity faces sweep on from where they are now.
  for (std::size_t q = 0; q < charges_.size(); ++q) {
    ChargeState& c = charges_[q];
    c.volume = cavity_volumes[q];
    for (std::size_t k = 0; k < c.faces.size(); ++k) {
      const auto& cf = c.faces[k];
      const V3 xf = load3(&B.x[3 * cf.block]) + rotate(&B.R[9 * cf.block], load3(cf.centre.data()));
      store3(&c.face_x0[3 * k], xf);
    }
  }

  // Joints: each new joint on a face that existed before takes, at each lp point, the stress
  // of the nearest old lp point of that face (reference positions). Joints inside a split
  // block start intact with the parent's mean stress, so that the children start in the
  // parent's equilibrium: unloaded, they would be shot inwards by the outer joints' stress.
  // The old joints sorted by their pair of blocks (a block's walls all under (-1, block): the
  // nearest lp point below picks among them).
  using PairJoint = std::pair<std::pair<int, int>, std::size_t>;
  std::vector<PairJoint> by_pair(old_c.n);
  for (std::size_t c = 0; c < old_c.n; ++c)
    by_pair[c] = {{std::min(old_c.i[c], old_c.j[c]), std::max(old_c.i[c], old_c.j[c])}, c};
  std::sort(by_pair.begin(), by_pair.end());
  Contacts& C = contacts_;
  for (std::size_t c = 0; c < C.n; ++c) {
    const int oi = origin[C.i[c]], oj = C.j[c] >= 0 ? origin[C.j[c]] : -1;
    if (oi == oj) {  // inside a split block: a new joint
      const double* s = &old_stress[9 * oi];
      const V3 n = rotate(&B.R[9 * C.i[c]], load3(&C.ni[3 * c]));
      const V3 t{s[0] * n.x + s[1] * n.y + s[2] * n.z, s[3] * n.x + s[4] * n.y + s[5] * n.z,
                 s[6] * n.x + s[7] * n.y + s[8] * n.z};
      const double tn = dot(t, n);
      const V3 fs = (-C.area[c]) * (t - tn * n);  // on j, whose face looks along -n
      for (int k = 0; k < 4; ++k) {
        C.delta[4 * c + k] = tn * C.area[c] / C.kn[c];  // fn = -sigma_nn A (compression +)
        store3(&C.fs[12 * c + 3 * k], fs);
      }
      continue;
    }
    const PairJoint key{{std::min(oi, oj), std::max(oi, oj)}, 0};
    const auto [first, last] = std::equal_range(
        by_pair.begin(), by_pair.end(), key,
        [](const PairJoint& x, const PairJoint& y) { return x.first < y.first; });
    if (first == last) continue;
    for (int k = 0; k < 4; ++k) {
      const V3 p = load3(&B.x0[3 * C.i[c]]) + load3(&C.ci[3 * c]) +
                   lp_sa(k) * load3(&C.a[3 * c]) + lp_sb(k) * load3(&C.b[3 * c]);
      double best = 1e300;
      std::size_t bc = 0;
      int bk = 0;
      for (auto it = first; it != last; ++it)
        for (int ok = 0, oc = int(it->second); ok < 4; ++ok) {
          const V3 q = load3(&old.x0[3 * old_c.i[oc]]) + load3(&old_c.ci[3 * oc]) +
                       lp_sa(ok) * load3(&old_c.a[3 * oc]) + lp_sb(ok) * load3(&old_c.b[3 * oc]);
          const double d2 = dot(p - q, p - q);
          if (d2 < best) best = d2, bc = oc, bk = ok;
        }
      const bool broken = old_c.broken[4 * bc + bk];
      double fn = lp_normal_force(old_c, bc, bk);
      V3 fs_old = load3(&old_c.fs[12 * bc + 3 * bk]);
      if (C.polygons && !old_c.broken[4 * bc]) {
        // A polygon's pieces lie anywhere on the old face: its lp forces at the new point from
        // the linear field through the old 4 points (a rigid motion's is linear), s_a and s_b
        // the point's coordinates in the old face's a, b (held to 2: a little beyond its edge).
        const V3 q0 = load3(&old.x0[3 * old_c.i[bc]]) + load3(&old_c.ci[3 * bc]);
        const V3 oa = load3(&old_c.a[3 * bc]), ob = load3(&old_c.b[3 * bc]);
        const double sa = std::clamp(dot(p - q0, oa) / dot(oa, oa), -2.0, 2.0);
        const double sb = std::clamp(dot(p - q0, ob) / dot(ob, ob), -2.0, 2.0);
        fn = 0, fs_old = V3{0, 0, 0};
        for (int ok = 0; ok < 4; ++ok) {
          const double w = 0.25 * (1 + lp_sa(ok) * sa + lp_sb(ok) * sb);
          fn += w * lp_normal_force(old_c, bc, ok);
          fs_old = fs_old + w * load3(&old_c.fs[12 * bc + 3 * ok]);
        }
      }
      const double scale = C.area[c] / old_c.area[bc];  // same stress on the new lp area
      // The old joint's shear force acts on its j; flip it if the new joint is the other way.
      const double flip = origin[C.i[c]] == old_c.i[bc] ? 1.0 : -1.0;
      const V3 fs = (flip * scale) * fs_old;
      store3(&C.fs[12 * c + 3 * k], fs);
      // The dashpot force of the last step too: the ledger pairs it with the coming drift.
      if (!C.fd.empty())
        store3(&C.fd[12 * c + 3 * k], (flip * scale) * load3(&old_c.fd[12 * bc + 3 * bk]));
      C.broken[4 * c + k] = broken;
      C.delta[4 * c + k] = broken && fn == 0 ? old_c.delta[4 * bc + bk] : -scale * fn / C.kn[c];
      // A released joint stays released (its stale opening must not come back as a joint).
      if (detection_ && old_c.released[bc] && !C.released[c]) {
        C.released[c] = 1;
        const auto pair = joint_pair(c);
        detection_->release(pair[0], pair[1]);
        released_now_.push_back(c);
      }
      // A softening joint's slip is a displacement: each part of the face has slid as far.
      C.slip[c] = std::max(C.slip[c], old_c.slip[bc]);
    }
  }
  // The new contacts between blocks that did not split go on as they were.
  if (detection_) {
    std::vector<int> old_to_new(old.n, -1);
    for (std::size_t b = 0; b < B.n; ++b)
      if (!is_child[b]) old_to_new[origin[b]] = int(b);
    detection_->import_pairs(B, old_pairs, old_to_new);
  }
  // Every block keeps the volumetric strain it (or its parent) had: the children's sum of
  // lambda V theta^2 / 2 is the parent's, and the outer faces' tensions stay as they were.
  if (volumetric_) {
    std::vector<double> target(B.n), active(B.n);
    for (std::size_t b = 0; b < B.n; ++b)
      target[b] = old_strain[origin[b]], active[b] = old_active[origin[b]];
    volumetric_->set_reference(C, *partition_, target, active);
  }
  // The springs' energy now; the step's energy row (taken after this split) must see it, or
  // the change is counted twice, once as breakage and once in the old springs.
  ledger_[kElastic] = stored_elastic_energy();
  io::ExactSum elastic_after = ledger_[kElastic];
  io::ExactSum::sum_over_ranks({&elastic_after}, comm_);
  if (partition_->rank() == 0) ledger_[kSplitting] += elastic_before, ledger_[kSplitting] -= elastic_after;
  ++topology_version_;
  compute_critical_time_step();
  adopt_critical_step();
  energy_step_ = true;
  return B.n;
}

std::size_t DemModel::n_broken_points(bool at_ties_only) const {
  unsigned long long count = 0;
  const Contacts& C = contacts_;
  for (std::size_t c = 0; c < C.n; ++c) {
    if (!own_i_[c]) continue;
    if (at_ties_only && !tie_block_[C.i[c]] && (C.j[c] < 0 || !tie_block_[C.j[c]])) continue;
    for (int k = 0; k < 4; ++k) count += C.broken[4 * c + k] != 0;
  }
  MPI_Allreduce(MPI_IN_PLACE, &count, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, comm_);
  return count;
}

std::vector<double> DemModel::broken_reach() const {
  const std::size_t n = config_.charges.size();
  std::vector<double> reach(n, 0.0);
  const Contacts& C = contacts_;
  for (std::size_t c = 0; c < C.n; ++c) {
    if (!own_i_[c]) continue;
    bool broken = false;
    for (int p = 0; p < 4; ++p) broken = broken || C.broken[4 * c + p] != 0;
    if (!broken) continue;
    const V3 x = load3(&blocks_.x0[3 * C.i[c]]) + load3(&C.ci[3 * c]);
    for (std::size_t k = 0; k < n; ++k) {
      const Charge& q = config_.charges[k];
      const V3 a = load3(q.position.data()), e = q.column ? load3(q.end.data()) : a;
      const double len2 = dot(e - a, e - a);
      const double s = len2 > 0 ? std::min(std::max(dot(x - a, e - a) / len2, 0.0), 1.0) : 0.0;
      const V3 d = x - (a + s * (e - a));
      reach[k] = std::max(reach[k], std::sqrt(dot(d, d)));
    }
  }
  if (n > 0) MPI_Allreduce(MPI_IN_PLACE, reach.data(), int(n), MPI_DOUBLE, MPI_MAX, comm_);
  return reach;
}

void DemModel::fill_snapshot(io::HexCells& cells) const {
  const Blocks& B = blocks_;
  std::vector<int> broken(B.n, 0);
  for (std::size_t c = 0; c < contacts_.n; ++c) {
    int nb = 0;
    for (int k = 0; k < 4; ++k) nb += contacts_.broken[4 * c + k] != 0;
    broken[contacts_.i[c]] += nb;
    if (contacts_.j[c] >= 0) broken[contacts_.j[c]] += nb;
  }
  // The rock pressure of each block, -trace(sigma)/3 of its mean stress (compression positive):
  // the paper's fig. 7. Every joint of an owned block is on this rank.
  const std::vector<double> sigma = mean_block_stress(B, contacts_);
  io::HexCells::Field disp{"displacement", 3, {}}, vel{"velocity", 3, {}};
  io::HexCells::Field brk{"broken_lp_points", 1, {}}, lvl{"level", 1, {}}, rank{"rank", 1, {}};
  io::HexCells::Field pressure{"pressure", 1, {}};
  static const int corner[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                   {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
  for (int b = partition_->begin(); b < partition_->end(); ++b) {
    const double* R = &B.R[9 * b];
    const V3 x = load3(&B.x[3 * b]);
    if (voronoi_) {  // the block's polyhedron, moved with it
      const ConvexPolyhedron& shape = voronoi_->shape(b);
      const V3 x0 = load3(&B.x0[3 * b]);
      for (const V3& v : shape.vertices()) {
        const V3 p = x + rotate(R, v - x0);
        cells.points.push_back({p.x, p.y, p.z});
      }
      cells.polyhedron_points.push_back(int(shape.vertices().size()));
      std::vector<long> faces{long(shape.n_faces())};
      for (std::size_t f = 0; f < shape.n_faces(); ++f) {
        const auto loop = shape.face_loop(f);
        faces.push_back(long(loop.size()));
        faces.insert(faces.end(), loop.begin(), loop.end());
      }
      cells.polyhedron_faces.push_back(std::move(faces));
    } else {
      for (const auto& s : corner) {
        const V3 p = x + rotate(R, V3{s[0] * B.half[3 * b], s[1] * B.half[3 * b + 1],
                                      s[2] * B.half[3 * b + 2]});
        cells.points.push_back({p.x, p.y, p.z});
      }
    }
    for (int d = 0; d < 3; ++d) {
      disp.values.push_back(B.x[3 * b + d] - B.x0[3 * b + d]);
      vel.values.push_back(B.v[3 * b + d]);
    }
    brk.values.push_back(broken[b]);
    pressure.values.push_back(-(sigma[9 * b] + sigma[9 * b + 4] + sigma[9 * b + 8]) / 3);
    lvl.values.push_back(B.level[b]);
    rank.values.push_back(partition_->rank());
  }
  cells.fields = {disp, vel, brk, pressure, lvl, rank};
}

}  // namespace blastfield::dem
