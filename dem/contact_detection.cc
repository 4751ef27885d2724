#include "dem/contact_detection.h"

#include <algorithm>
#include <cmath>

#include "dem/box_contact.h"
#include "dem/vec3.h"

namespace blastfield::dem {

namespace {
constexpr double pi = 3.14159265358979323846;

std::uint64_t cell_key(long long x, long long y, long long z) {
  // 21 bits per axis, wrapped: a collision only costs a box test.
  const std::uint64_t m = (1u << 21) - 1;
  return ((std::uint64_t(x) & m) << 42) | ((std::uint64_t(y) & m) << 21) | (std::uint64_t(z) & m);
}

// The cell of a coordinate in cell units, clamped (a block flung far, or a NaN that the run's
// checks will stop, must not overflow the index).
int cell_index(double x) {
  if (!(x > -1e9)) return -1000000000;
  if (!(x < 1e9)) return 1000000000;
  return int(std::floor(x));
}

std::uint64_t pair_key(int i, int j) {
  return (std::uint64_t(std::uint32_t(i)) << 32) | std::uint64_t(std::uint32_t(j));
}

// g^T M^-1 g of a unit force e at lever r on block b: 1/m + (r x e)^T I^-1 (r x e), world frame.
double mobility(const Blocks& B, int b, V3 r, V3 e) {
  const V3 t = rotate_back(&B.R[9 * b], cross(r, e));
  const double* I = &B.inertia[3 * b];
  return 1 / B.mass[b] + t.x * t.x / I[0] + t.y * t.y / I[1] + t.z * t.z / I[2];
}

V3 point_velocity(const Blocks& B, int b, V3 p) {
  if (b < 0) return {0, 0, 0};  // a fixed side
  return load3(&B.v[3 * b]) + cross(load3(&B.w[3 * b]), p - load3(&B.x[3 * b]));
}
}  // namespace

ContactDetection::ContactDetection(const DemConfig& config, const Blocks& B,
                                   const Partition& partition,
                                   std::function<std::array<double, 2>(double)> springs)
    : config_(config), partition_(partition), springs_(std::move(springs)) {
  double finest = 1e300;
  int max_level = 0;
  for (std::size_t b = 0; b < B.n; ++b) {
    for (int d = 0; d < 3; ++d) finest = std::min(finest, 2 * B.half[3 * b + d]);
    max_level = std::max(max_level, B.level[b]);
  }
  margin_ = config.contact_detection.margin * finest;
  restitution_xi_ = damping_ratio_for_restitution(config.contact_detection.restitution);
  // Cells of each level hold its blocks' inflated boxes within 2 cells along each axis.
  level_cell_.assign(max_level + 1, 0.0);
  radius_.assign(B.n, 0.0);
  min_half_.assign(B.n, 0.0);
  for (std::size_t b = 0; b < B.n; ++b) {
    const double* h = &B.half[3 * b];
    radius_[b] = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    min_half_[b] = std::min({h[0], h[1], h[2]});
    level_cell_[B.level[b]] = std::max(level_cell_[B.level[b]], 2 * radius_[b] + 2 * margin_);
  }
  grid_.resize(max_level + 1);
  loose_.assign(B.n, 0);
  bound_k_.assign(B.n, 0.0);
  bound_c_.assign(B.n, 0.0);
  send_.resize(partition.n_ranks()), recv_.resize(partition.n_ranks());
}

void ContactDetection::set_joints(const std::vector<std::array<int, 2>>& joints) {
  joints_.clear();
  for (const auto& p : joints) joints_.push_back(pair_key(p[0], p[1]));
  std::sort(joints_.begin(), joints_.end());
  joints_.erase(std::unique(joints_.begin(), joints_.end()), joints_.end());
}

void ContactDetection::release(int i, int j, bool placed) {
  released_.insert(pair_key(i, j));
  if (placed) placed_.insert(pair_key(i, j));
  for (int b : {i, j})
    if (b >= 0 && partition_.owns(b) && !loose_[b]) loose_[b] = 1, newly_loose_.push_back(b);
  released_since_rebuild_ = true;
}

bool ContactDetection::joined(int i, int j) const {
  const std::uint64_t key = pair_key(i, j);
  return std::binary_search(joints_.begin(), joints_.end(), key) && !released_.count(key);
}

double ContactDetection::travel(int b, const Blocks& B, const double* xr, const double* qr) const {
  // Translation plus the corners' travel by the rotation since (xr, qr): with c = |q . qr|
  // = cos(angle / 2), angle^2 <= 2 pi^2 (1 - c) (an upper bound: no trigonometry per block).
  const double* x = &B.x[3 * b];
  const double dx = x[0] - xr[0], dy = x[1] - xr[1], dz = x[2] - xr[2];
  const double* q = &B.q[4 * b];
  const double c = std::fabs(q[0] * qr[0] + q[1] * qr[1] + q[2] * qr[2] + q[3] * qr[3]);
  return std::sqrt(dx * dx + dy * dy + dz * dz) +
         radius_[b] * std::sqrt(2 * pi * pi * std::max(0.0, 1 - c));
}

double ContactDetection::moved(int b, const Blocks& B) const {
  return travel(b, B, &bin_x_[3 * b], &bin_q_[4 * b]);  // since it was binned
}

double ContactDetection::travelled(int b, const Blocks& B) const {
  static const double unrotated[4] = {1, 0, 0, 0};
  return travel(b, B, &B.x0[3 * b], unrotated);  // from where it started
}

void ContactDetection::bin(int b, const Blocks& B) {
  for (int d = 0; d < 3; ++d) bin_x_[3 * b + d] = B.x[3 * b + d];
  for (int d = 0; d < 4; ++d) bin_q_[4 * b + d] = B.q[4 * b + d];
  const double* R = &B.R[9 * b];
  const double* h = &B.half[3 * b];
  CellRange& range = cells_of_[b];
  range.level = B.level[b];
  const double cell = level_cell_[range.level];
  for (int d = 0; d < 3; ++d) {
    const double ext = std::fabs(R[3 * d]) * h[0] + std::fabs(R[3 * d + 1]) * h[1] +
                       std::fabs(R[3 * d + 2]) * h[2] + margin_;
    box_[6 * b + d] = B.x[3 * b + d] - ext;
    box_[6 * b + 3 + d] = B.x[3 * b + d] + ext;
    range.lo[d] = cell_index(box_[6 * b + d] / cell);
    range.hi[d] = cell_index(box_[6 * b + 3 + d] / cell);
  }
  auto& cells = grid_[range.level];
  for (int x = range.lo[0]; x <= range.hi[0]; ++x)
    for (int y = range.lo[1]; y <= range.hi[1]; ++y)
      for (int z = range.lo[2]; z <= range.hi[2]; ++z) cells[cell_key(x, y, z)].push_back(b);
}

void ContactDetection::unbin(int b) {
  const CellRange& range = cells_of_[b];
  auto& cells = grid_[range.level];
  for (int x = range.lo[0]; x <= range.hi[0]; ++x)
    for (int y = range.lo[1]; y <= range.hi[1]; ++y)
      for (int z = range.lo[2]; z <= range.hi[2]; ++z) {
        auto it = cells.find(cell_key(x, y, z));
        if (it == cells.end()) continue;
        auto& v = it->second;
        const auto pos = std::find(v.begin(), v.end(), b);
        if (pos != v.end()) *pos = v.back(), v.pop_back();
        if (v.empty()) cells.erase(it);
      }
}

void ContactDetection::build_grid(Blocks& B) {
  // Every rank needs every block where it is now (once: after this, moved blocks only).
  partition_.gather_all(B.x, 3);
  partition_.gather_all(B.q, 4);
  partition_.gather_all(B.R, 9);
  bin_x_.assign(3 * B.n, 0.0);
  bin_q_.assign(4 * B.n, 0.0);
  box_.assign(6 * B.n, 0.0);
  cells_of_.assign(B.n, CellRange{});
  for (std::size_t b = 0; b < B.n; ++b) bin(int(b), B);
  built_ = true;
  for (int b = partition_.begin(); b < partition_.end(); ++b)
    if (!loose_[b] && travelled(b, B) > min_half_[b]) loose_[b] = 1, newly_loose_.push_back(b);
}

ContactSprings ContactDetection::springs_of(const Blocks& B, int i, int j) const {
  // The joint stiffness across a face of the smaller block, times the factor; the dashpot from
  // the restitution on the pair's reduced mass (a fixed side: the block's).
  double s = 1e300;
  for (int b : {i, j})
    if (b >= 0)
      for (int d = 0; d < 3; ++d) s = std::min(s, 2 * B.half[3 * b + d]);
  const auto K = springs_(s);
  const double f = config_.contact_detection.stiffness_factor;
  ContactSprings k;
  k.kn = f * K[0] * s * s;
  k.ks = f * K[1] * s * s;
  const double m = j >= 0 ? B.mass[i] * B.mass[j] / (B.mass[i] + B.mass[j]) : B.mass[i];
  k.cn = 2 * restitution_xi_ * std::sqrt(k.kn * m);
  k.tan_friction = std::tan(config_.rock.residual_friction_angle * pi / 180);
  return k;
}

void ContactDetection::find_candidates(const Blocks& B) {
  // Every loose block (all ranks know them) against the grid; a rank keeps the pairs of its own
  // blocks. Both boxes are inflated by the margin: a superset of what can touch before the next
  // rebuild.
  std::vector<std::uint64_t> keys;
  auto overlap = [&](int a, int b) {
    for (int d = 0; d < 3; ++d)
      if (box_[6 * a + d] > box_[6 * b + 3 + d] || box_[6 * b + d] > box_[6 * a + 3 + d])
        return false;
    return true;
  };
  for (int a : loose_list_) {
    for (std::size_t l = 0; l < grid_.size(); ++l) {
      if (grid_[l].empty()) continue;
      const double cell = level_cell_[l];
      int lo[3], hi[3];
      for (int d = 0; d < 3; ++d)
        lo[d] = cell_index(box_[6 * a + d] / cell), hi[d] = cell_index(box_[6 * a + 3 + d] / cell);
      for (int x = lo[0]; x <= hi[0]; ++x)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int z = lo[2]; z <= hi[2]; ++z) {
            const auto it = grid_[l].find(cell_key(x, y, z));
            if (it == grid_[l].end()) continue;
            for (int b : it->second) {
              if (b == a || (loose_[b] && b < a)) continue;  // a loose pair: found from the lower
              if (!partition_.owns(a) && !partition_.owns(b)) continue;
              const int i = std::min(a, b), j = std::max(a, b);
              if (overlap(a, b) && !joined(i, j)) keys.push_back(pair_key(i, j));
            }
          }
    }
    if (!partition_.owns(a)) continue;
    for (int s = 0; s < 6; ++s) {
      if (config_.sides[s] != SideType::fixed) continue;
      const int axis = s / 2;
      const bool crosses = s % 2 == 0 ? box_[6 * a + axis] < config_.domain_min[axis]
                                      : box_[6 * a + 3 + axis] > config_.domain_max[axis];
      if (crosses && !joined(a, -1 - s)) keys.push_back(pair_key(a, -1 - s));
    }
  }
  // Global order: by i, then j (fixed sides, negative, first).
  std::sort(keys.begin(), keys.end(), [](std::uint64_t p, std::uint64_t q) {
    const int pi_ = int(p >> 32), qi = int(q >> 32);
    if (pi_ != qi) return pi_ < qi;
    return int(std::uint32_t(p)) < int(std::uint32_t(q));
  });
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  // Pairs that stay keep their state.
  std::unordered_map<std::uint64_t, std::size_t> old;
  for (std::size_t k = 0; k < pairs_.size(); ++k) old[pair_key(pairs_[k].i, pairs_[k].j)] = k;
  std::vector<Pair> pairs;
  pairs.reserve(keys.size());
  for (const std::uint64_t key : keys) {
    const auto it = old.find(key);
    if (it != old.end()) {
      pairs.push_back(pairs_[it->second]);
      continue;
    }
    Pair p{};
    p.i = int(key >> 32), p.j = int(std::uint32_t(key));
    p.springs = springs_of(B, p.i, p.j);
    p.placed = placed_.count(key) > 0;
    pairs.push_back(p);
  }
  pairs_ = std::move(pairs);
  // The partners this rank needs every step, and those it sends.
  const int me = partition_.rank();
  for (auto& v : send_) v.clear();
  for (auto& v : recv_) v.clear();
  for (const Pair& p : pairs_) {
    if (p.j < 0) continue;
    const int oi = partition_.owner(p.i), oj = partition_.owner(p.j);
    if (oi == oj) continue;
    if (oi == me) send_[oj].push_back(p.i), recv_[oj].push_back(p.j);
    if (oj == me) send_[oi].push_back(p.j), recv_[oi].push_back(p.i);
  }
  for (auto* lists : {&send_, &recv_})
    for (auto& v : *lists) {
      std::sort(v.begin(), v.end());
      v.erase(std::unique(v.begin(), v.end()), v.end());
    }
}

void ContactDetection::exchange_partners(Blocks& B) {
  partition_.exchange(send_, recv_, {{&B.x, 3}, {&B.v, 3}, {&B.w, 3}, {&B.R, 9}});
}

template <bool with_energy>
void ContactDetection::add_forces(Blocks& B, double dt, Energy e) {
  for (Pair& p : pairs_) {
    // A is the lower block or the fixed side, B the other: the normal points from A to B.
    const bool wall = p.j < 0;
    const int a = wall ? -1 : p.i, b = wall ? p.i : p.j;
    const Box box_b{load3(&B.x[3 * b]), &B.R[9 * b], load3(&B.half[3 * b])};
    BoxContact bc;
    bool hit;
    if (wall) {
      const int s = -1 - p.j, axis = s / 2;
      V3 n_out{0, 0, 0}, point{0, 0, 0};
      (&n_out.x)[axis] = s % 2 == 0 ? 1.0 : -1.0;
      (&point.x)[axis] = s % 2 == 0 ? config_.domain_min[axis] : config_.domain_max[axis];
      hit = box_wall_contact(box_b, point, n_out, bc);
    } else {
      const Box box_a{load3(&B.x[3 * a]), &B.R[9 * a], load3(&B.half[3 * a])};
      hit = box_box_contact(box_a, box_b, bc);
    }
    if (!p.seen) {
      p.seen = true;
      p.offset = hit && !p.placed ? bc.depth : 0.0;
      if (p.offset > 0 && partition_.owns(p.i))
        ++n_overlapping_, max_overlap_ = std::max(max_overlap_, bc.depth);
    }
    if (!hit) p.offset = 0;  // truly parted: a later touch is a new contact
    if (hit && p.offset > 0) {
      // Only what goes beyond the first overlap counts, and the offset follows the overlap down.
      p.offset = std::min(p.offset, bc.depth);
      int kept = 0;
      for (int k = 0; k < bc.n_points; ++k) {
        const double d = bc.points[k].depth - p.offset;
        if (d > 0) bc.points[kept] = bc.points[k], bc.points[kept++].depth = d;
      }
      bc.n_points = kept;
      hit = kept > 0;
    }
    if (!hit && !p.touching) {
      p.elastic = 0;
      continue;
    }
    const bool own_a = a >= 0 && partition_.owns(a), own_b = partition_.owns(b);
    const bool books = partition_.owns(p.i);
    ContactMotion m{};
    m.n = bc.n;
    m.n_points = hit ? bc.n_points : 0;
    V3 centroid{0, 0, 0};
    for (int k = 0; k < m.n_points; ++k) {
      const V3 x = bc.points[k].p;
      m.depth[k] = bc.points[k].depth;
      m.vn[k] = dot(point_velocity(B, b, x) - point_velocity(B, a, x), m.n);
      centroid = centroid + x;
      // The kick spans [t_n - dt/2, t_n + dt/2]; the contact began depth / speed before t_n.
      if (!p.touching && m.vn[k] < 0)
        m.onset[k] = std::min(1.5, (m.depth[k] / -m.vn[k] + 0.5 * dt) / dt);
    }
    if (m.n_points > 0) {
      centroid = (1.0 / m.n_points) * centroid;
      const V3 vc = point_velocity(B, b, centroid) - point_velocity(B, a, centroid);
      m.du_t = dt * (vc - dot(vc, m.n) * m.n);
      const V3 wa = a >= 0 ? load3(&B.w[3 * a]) : V3{0, 0, 0};
      m.twist = 0.5 * dt * dot(wa + load3(&B.w[3 * b]), m.n);
    }
    const ContactResponse r = contact_law(p.springs, m, p.shear);
    // Forces on B (on A: minus), at the points and the centroid; the dashpot's share kept apart
    // for the ledger (its work, as the leapfrog pairs it, is the trapezoid over the last drift).
    V3 f_b{0, 0, 0}, m_b{0, 0, 0}, m_a{0, 0, 0}, fd_b{0, 0, 0}, md_b{0, 0, 0}, md_a{0, 0, 0};
    const V3 xb = load3(&B.x[3 * b]), xa = a >= 0 ? load3(&B.x[3 * a]) : V3{0, 0, 0};
    for (int k = 0; k < m.n_points; ++k) {
      const V3 x = bc.points[k].p;
      const V3 f = r.fn[k] * m.n, fd = r.fdash[k] * m.n;
      f_b = f_b + f, m_b = m_b + cross(x - xb, f), m_a = m_a + cross(x - xa, f);
      fd_b = fd_b + fd, md_b = md_b + cross(x - xb, fd), md_a = md_a + cross(x - xa, fd);
    }
    if (m.n_points > 0) {
      f_b = f_b + r.fs;
      m_b = m_b + cross(centroid - xb, r.fs), m_a = m_a + cross(centroid - xa, r.fs);
    }
    if (own_b) add3(&B.f[3 * b], f_b), add3(&B.m[3 * b], m_b);
    if (own_a) add3(&B.f[3 * a], -1.0 * f_b), add3(&B.m[3 * a], -1.0 * m_a);
    // The step's dissipation: -1/2 (Q_(n-1) + Q_n) . dq over the drift x_(n-1) -> x_n.
    const double q_now[12] = {fd_b.x, fd_b.y, fd_b.z, md_b.x, md_b.y, md_b.z,
                              -fd_b.x, -fd_b.y, -fd_b.z, -md_a.x, -md_a.y, -md_a.z};
    if (books) {
      double work = 0;
      for (int d = 0; d < 3; ++d) {
        work += (p.q_prev[d] + q_now[d]) * B.v[3 * b + d] +
                (p.q_prev[3 + d] + q_now[3 + d]) * B.w[3 * b + d];
        if (a >= 0)
          work += (p.q_prev[6 + d] + q_now[6 + d]) * B.v[3 * a + d] +
                  (p.q_prev[9 + d] + q_now[9 + d]) * B.w[3 * a + d];
      }
      e.damping.add(p.i, -0.5 * dt * work);
      e.friction.add(p.i, r.friction);
      if (with_energy) e.elastic.add(p.i, r.elastic);
    }
    std::copy(q_now, q_now + 12, p.q_prev);
    p.touching = m.n_points > 0;
    p.elastic = r.elastic;
    // Rates for the time step: Weyl's sum over the springs at their levers (docs/theory/dem.md 13c).
    if (m.n_points == 0) continue;
    V3 t1 = std::fabs(m.n.x) < 0.9 ? cross(m.n, V3{1, 0, 0}) : cross(m.n, V3{0, 1, 0});
    t1 = (1 / std::sqrt(dot(t1, t1))) * t1;
    const V3 t2 = cross(m.n, t1);
    for (int body : {a, b}) {
      if (body < 0 || !partition_.owns(body)) continue;
      const V3 xc = load3(&B.x[3 * body]);
      double k = 0, c = 0;
      for (int q = 0; q < m.n_points; ++q) {
        const double g = mobility(B, body, bc.points[q].p - xc, m.n);
        k += 0.25 * p.springs.kn * g, c += 0.25 * p.springs.cn * g;
      }
      k += p.springs.ks * (mobility(B, body, centroid - xc, t1) + mobility(B, body, centroid - xc, t2));
      if (bound_k_[body] == 0 && bound_c_[body] == 0) bound_blocks_.push_back(body);
      bound_k_[body] += k, bound_c_[body] += c;
    }
  }
}
template void ContactDetection::add_forces<true>(Blocks&, double, Energy);
template void ContactDetection::add_forces<false>(Blocks&, double, Energy);

ContactDetection::StepBound ContactDetection::end_step(Blocks& B,
                                                       const std::vector<double>& joint_bound) {
  exchange_partners(B);
  double v[4] = {0, released_since_rebuild_ ? 1.0 : 0.0, 0, 0};
  if (built_)
    for (int b = partition_.begin(); b < partition_.end(); ++b) {
      v[0] = std::max(v[0], moved(b, B));
      // A block carried off with rock still joined to it (a thrown cluster, its free faces
      // outwards) meets others too: once it has travelled half its size it is loose as well.
      if (!loose_[b] && travelled(b, B) > min_half_[b]) {
        loose_[b] = 1, newly_loose_.push_back(b);
        v[1] = 1;
      }
    }
  for (int b : bound_blocks_) {
    v[2] = std::max(v[2], joint_bound[2 * b] + bound_k_[b]);
    v[3] = std::max(v[3], joint_bound[2 * b + 1] + bound_c_[b]);
    bound_k_[b] = bound_c_[b] = 0;
  }
  bound_blocks_.clear();
  MPI_Allreduce(MPI_IN_PLACE, v, 4, MPI_DOUBLE, MPI_MAX, partition_.comm());
  if (v[1] > 0 || v[0] > 0.5 * margin_) {
    if (!built_) {
      build_grid(B);
      std::vector<double> mine(newly_loose_.begin(), newly_loose_.end());
      for (double b : partition_.gather_records(mine)) loose_[int(b)] = 1;
    } else {
      // Records of the owned blocks that moved a quarter of the margin or came loose: every
      // rank bins them again.
      std::vector<double> mine;
      std::vector<std::uint8_t> fresh(B.n, 0);
      for (int b : newly_loose_) fresh[b] = 1;
      for (int b = partition_.begin(); b < partition_.end(); ++b) {
        if (!fresh[b] && moved(b, B) <= 0.25 * margin_) continue;
        mine.push_back(b);
        for (int d = 0; d < 3; ++d) mine.push_back(B.x[3 * b + d]);
        for (int d = 0; d < 9; ++d) mine.push_back(B.R[9 * b + d]);
        for (int d = 0; d < 4; ++d) mine.push_back(B.q[4 * b + d]);
        mine.push_back(loose_[b]);
      }
      const std::vector<double> all = partition_.gather_records(mine);
      constexpr int stride = 18;
      for (std::size_t r = 0; r + stride <= all.size(); r += stride) {
        const int b = int(all[r]);
        if (!partition_.owns(b)) {
          for (int d = 0; d < 3; ++d) B.x[3 * b + d] = all[r + 1 + d];
          for (int d = 0; d < 9; ++d) B.R[9 * b + d] = all[r + 4 + d];
          for (int d = 0; d < 4; ++d) B.q[4 * b + d] = all[r + 13 + d];
        }
        loose_[b] = std::uint8_t(all[r + 17]);
        unbin(b);
        bin(b, B);
      }
    }
    newly_loose_.clear();
    loose_list_.clear();
    for (std::size_t b = 0; b < B.n; ++b)
      if (loose_[b]) loose_list_.push_back(int(b));
    find_candidates(B);
    exchange_partners(B);
    released_since_rebuild_ = false;
    ++n_rebuilds_;
  }
  return {v[2], v[3]};
}

std::size_t ContactDetection::n_touching() const {
  std::size_t n = 0;
  for (const Pair& p : pairs_) n += p.touching;
  return n;
}

namespace {
constexpr int pair_record = 24;  // i, j, fs 3, q_prev 12, touching, seen, placed, offset, elastic, 2 spare
}

std::vector<double> ContactDetection::export_pairs() const {
  std::vector<double> out;
  for (const Pair& p : pairs_) {
    if (!partition_.owns(p.i)) continue;
    const double head[2] = {double(p.i), double(p.j)};
    out.insert(out.end(), head, head + 2);
    out.insert(out.end(), {p.shear.fs.x, p.shear.fs.y, p.shear.fs.z});
    out.insert(out.end(), p.q_prev, p.q_prev + 12);
    out.insert(out.end(), {double(p.touching), double(p.seen), double(p.placed), p.offset,
                           p.elastic, 0.0, 0.0});
  }
  return out;
}

void ContactDetection::import_pairs(const Blocks& B, const std::vector<double>& records,
                                    const std::vector<int>& old_to_new) {
  pairs_.clear();
  for (std::size_t r = 0; r + pair_record <= records.size(); r += pair_record) {
    const double* d = &records[r];
    int i = old_to_new[int(d[0])], j = int(d[1]);
    if (i < 0) continue;
    if (j >= 0 && (j = old_to_new[j]) < 0) continue;
    if (!partition_.owns(i) && !(j >= 0 && partition_.owns(j))) continue;
    Pair p{};
    V3 fs{d[2], d[3], d[4]};
    double q[12];
    std::copy(d + 5, d + 17, q);
    if (j >= 0 && j < i) {
      // The new numbering swaps A and B: the force on B becomes the force on A.
      std::swap(i, j);
      fs = -1.0 * fs;
      for (int k = 0; k < 6; ++k) std::swap(q[k], q[6 + k]);
    }
    p.i = i, p.j = j;
    p.springs = springs_of(B, i, j);
    p.shear.fs = fs;
    std::copy(q, q + 12, p.q_prev);
    p.touching = d[17] != 0, p.seen = d[18] != 0, p.placed = d[19] != 0;
    p.offset = d[20], p.elastic = d[21];
    pairs_.push_back(p);
  }
  std::sort(pairs_.begin(), pairs_.end(), [](const Pair& a, const Pair& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
  // The grid is built at the end of the next step (on every rank, if any rank carries a pair);
  // the pairs keep their state by key there.
  int any = !pairs_.empty();
  MPI_Allreduce(MPI_IN_PLACE, &any, 1, MPI_INT, MPI_MAX, partition_.comm());
  if (any) released_since_rebuild_ = true;
}

void ContactDetection::add_stored_energy(TiledSum& e) const {
  for (const Pair& p : pairs_)
    if (partition_.owns(p.i)) e.add(p.i, p.elastic);
}

std::pair<unsigned long, double> ContactDetection::initial_overlaps() const {
  unsigned long n = n_overlapping_;
  double deepest = max_overlap_;
  MPI_Allreduce(MPI_IN_PLACE, &n, 1, MPI_UNSIGNED_LONG, MPI_SUM, partition_.comm());
  MPI_Allreduce(MPI_IN_PLACE, &deepest, 1, MPI_DOUBLE, MPI_MAX, partition_.comm());
  return {n, deepest};
}

unsigned long ContactDetection::n_touching_total() const {
  unsigned long n = 0;
  for (const Pair& p : pairs_) n += p.touching && partition_.owns(p.i);
  MPI_Allreduce(MPI_IN_PLACE, &n, 1, MPI_UNSIGNED_LONG, MPI_SUM, partition_.comm());
  return n;
}

double ContactDetection::memory_bytes() const {
  double cells = 0;
  for (const auto& g : grid_) cells += double(g.size()) * 48;
  return double(loose_.size()) * (1 + 8 * 3 + 4 * 8 + 6 * 8 + 8 + 28 + 16) + cells +
         double(pairs_.size()) * sizeof(Pair);
}

}  // namespace blastfield::dem
