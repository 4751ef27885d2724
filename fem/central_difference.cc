// The explicit central-difference step of the far field (REFERENCES 4.3: dashpots and mass
// damping time-centred, stiffness damping lagged) and its energy ledger.
#include "fem/fem_model_impl.h"

#include <stdexcept>
#include <type_traits>

namespace blastfield::fem {

namespace {

// The update v(n+1/2) = a v(n-1/2) - b (r + beta K v), u(n+1) = u(n) + dt v(n+1/2) of the dofs
// without dashpots (theirs are overwritten after), with the ledger's terms per dof: on an energy
// step (Row) the kinetic term m v(n-1/2) v(n+1/2) / 2 and the elastic (u - u0) . r / 2 into exact
// sums; with Rayleigh damping (Mass: alpha M, Stiff: beta K) each dof's damping work into
// damp_work.
// The damping forces are paired as the leapfrog's kinetic term pairs them, 1/2 dt v(n-1/2) .
// (f_d(n-1) + f_d(n)): the mass part f_d(n) = -alpha M (v(n-1/2) + v(n+1/2)) / 2 (time-centred),
// the stiffness part f_d(n) = -beta K v(n-1/2) (lagged). The terms of step n+1 that step n's
// velocities fix (1/2 dt v(n+1/2) . f_d(n)) go in now (`ahead`), so that no per-dof state is
// kept from step to step; the first step pairs f_d(n) with itself (first = 1).
struct UpdateTerms {
  double* __restrict u;
  double* __restrict v;
  const double* __restrict r;
  const double* __restrict kv;
  const double* __restrict u0;
  const double* __restrict m;
  const double* __restrict a;
  const double* __restrict b;
  double* __restrict work;
  double dt, c_mass, c_stiff, first;  // c_mass = dt alpha / 4, c_stiff = dt / 2
};

template <bool Row, bool Mass, bool Stiff, bool Pre>
void update(const UpdateTerms& p, unsigned n, io::ExactSum& kin, io::ExactSum& el,
            io::ExactSum& ahead) {
  for (unsigned i = 0; i < n; ++i) {
    const double vo = p.v[i], ri = p.r[i], kvi = Stiff ? p.kv[i] : 0.0;
    const double vn = p.a[i] * vo - p.b[i] * (ri + kvi);
    const double mi = p.a[i] != 0 ? p.m[i] : 0.0;
    if (Row) {
      kin.add(0.5 * mi * vo * vn);
      el.add(0.5 * (p.u[i] - (Pre ? p.u0[i] : 0.0)) * ri);
    }
    if (Mass || Stiff) {
      double w = 0, w_ahead = 0;
      if (Mass) {
        w += p.c_mass * mi * vo * ((2 + p.first) * vn + 2 * vo);
        w_ahead += p.c_mass * mi * vo * vn;
      }
      if (Stiff) {
        w += p.c_stiff * kvi * ((1 + p.first) * vo + vn);
        w_ahead += p.c_stiff * vn * kvi;
      }
      p.work[i] += w;
      if (Row) ahead.add(w_ahead);
    }
    p.u[i] += p.dt * vn;
    p.v[i] = vn;
  }
}

template <bool Row, bool Mass, bool Stiff>
void update(const UpdateTerms& p, unsigned n, bool pre, io::ExactSum& kin, io::ExactSum& el,
            io::ExactSum& ahead) {
  if (pre)
    update<Row, Mass, Stiff, true>(p, n, kin, el, ahead);
  else
    update<Row, Mass, Stiff, false>(p, n, kin, el, ahead);
}

}  // namespace

void FemModel::Impl::step() {
  const unsigned n_owned = owned.n_elements();
  const double beta_r = cfg.rayleigh_beta(), alpha_r = cfg.rayleigh_alpha();
  const bool stiff = beta_r > 0, mass_damp = alpha_r > 0;
  const bool fused = stiff && !cfg.damping_mu_only;
  if (book_initial && n_steps > 0 && (mass_damp || stiff))
    throw std::logic_error("FemModel::set_initial_state after steps with Rayleigh damping: the "
                           "damping work already holds the next step's share");
  if (fused && ku_step + 1 == n_steps && ku_dt == dt) {
    // With s = K u(n-1) from the last step and u(n) = u(n-1) + dt v(n-1/2), one product
    // r = K (u(n) + beta v(n-1/2)) = s + (dt + beta) K v(n-1/2) gives both: beta K v =
    // beta (r - s) / (dt + beta), K u(n) = r - beta K v. (An error in s shrinks by
    // beta / (dt + beta) each step.)
    tmp.equ(1.0, u);
    tmp.add(beta_r, v);
    K.vmult(r, tmp);
    const double c = beta_r / (dt + beta_r);
    for (unsigned i = 0; i < n_owned; ++i) {
      const double kb = c * (r.local_element(i) - ku.local_element(i));
      kv.local_element(i) = kb;
      r.local_element(i) -= kb;
      ku.local_element(i) = r.local_element(i);
    }
  } else {
    K.vmult(r, u);
    if (stiff) {
      tmp.equ(beta_r, v);
      K.vmult(kv, tmp, !cfg.damping_mu_only);
    }
    if (fused) ku = r;
  }
  if (fused) ku_step = n_steps, ku_dt = dt;
  // Pre-stress: r <- K u - f_static; the energies are those of w = u - u0.
  if (prestressed) r -= f_static;

  const bool row = energy_step || book_initial;
  const bool first = n_steps == 0 || book_initial;
  io::ExactSum kin, el, ahead, ext_u;
  io::ExactSum external_before, boundary_before;  // for booking an initial state
  if (book_initial) external_before = external_x, boundary_before = boundary_x;
  // External forces f_ext(t_n): r <- K u - f_ext. Their work over the step from n-1 to n, paired
  // as the leapfrog's kinetic term 1/2 v(n-1/2).M.v(n+1/2) needs it: 1/2 dt v(n-1/2).(f(n-1) +
  // f(n)); ext_u: f . (u - u0), which turns (u - u0) . r into the strain energy.
  for (const auto& src : sources) {
    const double h = src.history.value(t);
    const double h_prev = n_steps > 0 ? src.history.value(t - dt) : h;
    if (h == 0 && h_prev == 0) continue;
    for (const auto& [i, g] : src.entries) {
      r.local_element(i) -= h * g;
      external_x.add(dt * 0.5 * (h + h_prev) * g * v.local_element(i));
      if (row)
        ext_u.add(0.5 * h * g * (u.local_element(i) - (prestressed ? u0.local_element(i) : 0.0)));
    }
  }
  // Tie forces of a coupled interface at t_n (set for this step by set_tie_forces): applied like
  // the sources, their work booked apart (tie_work: what crosses the interface, not a load),
  // 1/2 dt v(n-1/2).(F(n-1) + F(n)) as the sources are paired.
  if (has_tie_force) {
    io::ExactSum now;
    for (const unsigned i : tie_dofs) {
      const double f = tie_force.local_element(i);
      r.local_element(i) -= f;
      now.add(0.5 * dt * f * v.local_element(i));
      if (row) ext_u.add(0.5 * f * (u.local_element(i) - (prestressed ? u0.local_element(i) : 0.0)));
    }
    tie_work += now;
    tie_work += first ? now : tie_ahead;
  }
  // Dashpot nodes: v(n+1/2) = P (Q v(n-1/2) - dt (r + beta K v)); their work from n-1 to n is
  // 1/2 dt v(n-1/2).(f(n-1) + f(n)) with the dashpot force f(n) = -C (v(n-1/2) + v(n+1/2)) / 2.
  const double c_mass = 0.25 * dt * alpha_r, c_stiff = 0.5 * dt;
  if ((mass_damp || stiff) && damp_work.size() != n_owned) damp_work.assign(n_owned, 0.0);
  for (auto& d : dash) {
    Eigen::Vector3d vo, f;
    for (unsigned c = 0; c < 3; ++c) {
      const unsigned i = d.idx[c];
      vo[c] = v.local_element(i);
      f[c] = -r.local_element(i) - (stiff ? kv.local_element(i) : 0.0);
    }
    d.v_new = d.P * (d.Q * vo + dt * f);
    if (row) kin.add(0.5 * d.m * vo.dot(d.v_new));
    const Eigen::Vector3d f_dash = -(d.C * (0.5 * (vo + d.v_new)));
    boundary_x.add(-0.5 * dt * vo.dot(d.f_prev + f_dash));
    d.f_prev = f_dash;
    if (mass_damp)
      for (unsigned c = 0; c < 3; ++c) {
        damp_work[d.idx[c]] += c_mass * d.m * vo[c] * ((2 + first) * d.v_new[c] + 2 * vo[c]);
        if (row) ahead.add(c_mass * d.m * vo[c] * d.v_new[c]);
      }
  }
  // Everything else (the dashpot dofs have a = b = 0 there, and their values come after).
  UpdateTerms p{u.begin(), v.begin(), r.begin(), stiff ? kv.begin() : nullptr,
                prestressed ? u0.begin() : nullptr, mass.begin(), a_coef.data(), b_coef.data(),
                damp_work.empty() ? nullptr : damp_work.data(), dt, c_mass, c_stiff,
                first ? 1.0 : 0.0};
  auto run = [&](auto row_c, auto mass_c) {
    constexpr bool R = decltype(row_c)::value, M = decltype(mass_c)::value;
    if (stiff)
      update<R, M, true>(p, n_owned, prestressed, kin, el, ahead);
    else
      update<R, M, false>(p, n_owned, prestressed, kin, el, ahead);
  };
  using T = std::true_type;
  using F = std::false_type;
  if (row)
    mass_damp ? run(T{}, T{}) : run(T{}, F{});
  else
    mass_damp ? run(F{}, T{}) : run(F{}, F{});
  for (const auto& d : dash)
    for (unsigned c = 0; c < 3; ++c) {
      const unsigned i = d.idx[c];
      v.local_element(i) = d.v_new[c];
      u.local_element(i) += dt * d.v_new[c];
      if (stiff) {
        const double w = c_stiff * d.v_new[c] * kv.local_element(i);
        damp_work[i] += w;
        if (row) ahead.add(w);
      }
    }
  if (has_tie_force) {
    tie_ahead = io::ExactSum();
    for (const unsigned i : tie_dofs)
      tie_ahead.add(0.5 * dt * tie_force.local_element(i) * v.local_element(i));
  }
  if (row) {
    // (u - u0).(K u - f_static - f_ext) + f_ext.(u - u0) = (u - u0).K.(u - u0) (K u0 = f_static).
    el += ext_u;
    kinetic_x = kin, elastic_x = el, damp_ahead_x = ahead;
  }
  // The initial state (set_initial_state) is booked as the energy that balances its first step:
  // the external work becomes what it was plus the step's kinetic, elastic, damping and boundary
  // terms (which hold the sources' work of the step). Damping: all there is (the first step).
  if (book_initial) {
    external_x = external_before;
    external_x += kinetic_x;
    external_x += elastic_x;
    external_x += damping_this_rank();
    external_x += boundary_x;
    external_x -= boundary_before;
    book_initial = false;
  }
  row_ready = row;
  energy_step = false;
  update_ppv();
  t += dt;
  ++n_steps;
}

io::ExactSum FemModel::Impl::damping_this_rank() const {
  io::ExactSum damp;
  for (const double w : damp_work) damp.add(w);
  damp -= damp_ahead_x;
  return damp;
}

void FemModel::Impl::update_ppv() {
  for (std::size_t k = 0; k < surface_nodes.size(); ++k) {
    const auto& n = surface_nodes[k];
    const double a = v.local_element(n[0]), b = v.local_element(n[1]), c = v.local_element(n[2]);
    surface_ppv[k] = std::max(surface_ppv[k], std::sqrt(a * a + b * b + c * c));
  }
}


}  // namespace blastfield::fem
