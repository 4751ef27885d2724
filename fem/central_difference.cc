// The explicit central-difference step of the far field (REFERENCES 4.3: dashpots and mass
// damping time-centred, stiffness damping lagged) and its energy ledger.
#include "fem/fem_model_impl.h"

namespace blastfield::fem {

void FemModel::Impl::step() {
  const unsigned n_owned = owned.n_elements();
  const double beta_r = cfg.rayleigh_beta(), alpha_r = cfg.rayleigh_alpha();
  double el_stiff = 0;
  const bool fused = beta_r > 0 && !cfg.damping_mu_only;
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
    }
  } else {
    K.vmult(r, u);
    if (beta_r > 0) {
      tmp.equ(beta_r, v);
      K.vmult(kv, tmp, !cfg.damping_mu_only);
    }
  }
  if (fused) {
    for (unsigned i = 0; i < n_owned; ++i) ku.local_element(i) = r.local_element(i);
    ku_step = n_steps, ku_dt = dt;
  }
  // Pre-stress: r <- K u - f_static; the energies are those of w = u - u0, and el0 = u0.r
  // below turns u.r into w.r.
  double el0 = 0;
  if (prestressed) {
    r -= f_static;
    el0 = local_dot(u0, r);
  }
  if (beta_r > 0) {
    // The elastic energy from K u alone (r gets beta K v below).
    for (unsigned i = 0; i < n_owned; ++i) el_stiff += u.local_element(i) * r.local_element(i);
    el_stiff -= el0;
  }
  // External forces f_ext(t_n): r <- K u - f_ext.
  // Work of the sources over the step from n-1 to n, paired as the leapfrog's kinetic term
  // 1/2 v(n-1/2).M.v(n+1/2) needs it: 1/2 dt v(n-1/2).(f(n-1) + f(n)).
  double ext_step = 0, ext_u = 0;
  for (const auto& s : sources) {
    const double h = s.history.value(t);
    const double h_prev = n_steps > 0 ? s.history.value(t - dt) : h;
    if (h == 0 && h_prev == 0) continue;
    for (const auto& [i, g] : s.entries) {
      r.local_element(i) -= h * g;
      ext_step += 0.5 * (h + h_prev) * g * v.local_element(i);
      ext_u += h * g * (u.local_element(i) - (prestressed ? u0.local_element(i) : 0.0));
    }
  }
  // Tie forces of a coupled interface at t_n (set for this step by set_tie_forces): applied like
  // the sources, their work booked apart (tie_work: what crosses the interface, not a load).
  double tie_now = 0;
  if (has_tie_force)
    for (const unsigned i : tie_dofs) {
      const double f = tie_force.local_element(i);
      r.local_element(i) -= f;
      tie_now += f * v.local_element(i);
      ext_u += f * (u.local_element(i) - (prestressed ? u0.local_element(i) : 0.0));
    }
  if (prestressed) el0 = local_dot(u0, r);
  double damp_stiff = 0;
  if (beta_r > 0) {
    // kv = K (beta v): dissipation ~ v.beta K v, then add into r.
    for (unsigned i = 0; i < n_owned; ++i) {
      damp_stiff += v.local_element(i) * kv.local_element(i);
      r.local_element(i) += kv.local_element(i);
    }
  }
  // Dashpot nodes: v(n+1/2) = P (Q v(n-1/2) - dt r).
  // Rayleigh work, paired as the leapfrog's kinetic term 1/2 v(n-1/2).M.v(n+1/2) needs it (as
  // the sources and dashpots are): 1/2 dt v(n-1/2).(f_d(n-1) + f_d(n)), with the mass part
  // f_d(n) = -alpha M (v(n-1/2) + v(n+1/2))/2 (time-centred) and the stiffness part
  // f_d(n) = -beta K v(n-1/2) (lagged); vv = v(n-1/2).M.v(n-1/2). The first step (or the first
  // after set_initial_state) takes f_d(n-1) = f_d(n), as the sources do.
  const bool first = n_steps == 0 || book_initial;
  double kin = 0, bnd = 0, damp = 0, el = 0, vv = 0;
  for (auto& d : dash) {
    Eigen::Vector3d vo, f;
    for (unsigned c = 0; c < 3; ++c) vo[c] = v.local_element(d.idx[c]), f[c] = -r.local_element(d.idx[c]);
    d.v_new = d.P * (d.Q * vo + dt * f);
    kin += d.m * vo.dot(d.v_new);
    const Eigen::Vector3d vm = 0.5 * (vo + d.v_new);
    // Dashpot force at n is -C vm; its work from n-1 to n is 1/2 dt v(n-1/2).(f(n-1) + f(n)).
    const Eigen::Vector3d f_dash = -(d.C * vm);
    bnd -= 0.5 * dt * vo.dot(d.f_prev + f_dash);
    d.f_prev = f_dash;
    vv += d.m * vo.squaredNorm();
  }
  // Everything else: v(n+1/2) = a v(n-1/2) - b r, u(n+1) = u(n) + dt v(n+1/2).
  double* __restrict up = u.begin();
  double* __restrict vp = v.begin();
  const double* __restrict rp = r.begin();
  const double* __restrict mp = mass.begin();
  const double* __restrict ap = a_coef.data();
  const double* __restrict bp = b_coef.data();
  const double h = dt;
  if (alpha_r > 0) {
    for (unsigned i = 0; i < n_owned; ++i) {
      const double vo = vp[i], vn = ap[i] * vo - bp[i] * rp[i];
      const double mi = ap[i] != 0 ? mp[i] : 0;
      kin += mi * vo * vn;
      vv += mi * vo * vo;
      el += up[i] * rp[i];
      up[i] += h * vn;
      vp[i] = vn;
    }
  } else {
    for (unsigned i = 0; i < n_owned; ++i) {
      const double vo = vp[i], vn = ap[i] * vo - bp[i] * rp[i];
      kin += (ap[i] != 0 ? mp[i] : 0.0) * vo * vn;
      el += up[i] * rp[i];
      up[i] += h * vn;
      vp[i] = vn;
    }
  }
  for (const auto& d : dash)
    for (unsigned c = 0; c < 3; ++c) {
      v.local_element(d.idx[c]) = d.v_new[c];
      u.local_element(d.idx[c]) += dt * d.v_new[c];
    }
  // el summed u.(K u - f_ext [+ beta K v]); restore 1/2 u.K.u.
  elastic = beta_r > 0 ? 0.5 * el_stiff : 0.5 * (el - el0 + ext_u);
  kinetic = 0.5 * kin;
  if (alpha_r > 0) damp = 0.25 * dt * alpha_r * (kin + 2 * vv + (first ? kin : damp_mass_prev));
  if (beta_r > 0) {
    damp += 0.5 * dt * (damp_stiff + (first ? damp_stiff : damp_stiff_prev));
    damp_stiff_prev = 0;  // v(n+1/2).K beta v(n-1/2), for the next step
    for (unsigned i = 0; i < n_owned; ++i) damp_stiff_prev += v.local_element(i) * kv.local_element(i);
  }
  damp_mass_prev = kin;
  // The initial state (set_initial_state) is booked as the energy that balances its first step.
  if (book_initial) external += kinetic + elastic + damp + bnd - dt * ext_step, book_initial = false;
  boundary += bnd;
  damping += damp;
  external += dt * ext_step;
  if (has_tie_force) {
    // 1/2 dt v(n-1/2).(F(n-1) + F(n)), as the sources are paired.
    tie_work.add(0.5 * dt * (tie_now + (first ? tie_now : tie_work_prev)));
    tie_work_prev = 0;
    for (const unsigned i : tie_dofs) tie_work_prev += tie_force.local_element(i) * v.local_element(i);
  }
  update_ppv();
  t += dt;
  ++n_steps;
}

void FemModel::Impl::update_ppv() {
  for (std::size_t k = 0; k < surface_nodes.size(); ++k) {
    const auto& n = surface_nodes[k];
    const double a = v.local_element(n[0]), b = v.local_element(n[1]), c = v.local_element(n[2]);
    surface_ppv[k] = std::max(surface_ppv[k], std::sqrt(a * a + b * b + c * c));
  }
}


}  // namespace blastfield::fem
