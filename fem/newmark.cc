// The implicit Newmark (average acceleration) step of the far field, and the assembled operator
// M, K, C it solves with (PETSc CG + BoomerAMG); also used by the geostatic static solve.
#include "fem/fem_model_impl.h"

namespace blastfield::fem {

// A = cm M + ck K + cc C_dash (M the Gauss-Lobatto lumped mass, K on Gauss-Lobatto points as the
// matrix-free operator, C_dash the Lysmer dashpots as in the explicit scheme), condensed with
// `cons` (constrained rows get a diagonal entry).
void FemModel::Impl::assemble_operator(const AffineConstraints<double>& cons, double cm, double ck,
                                       double cc, PETScWrappers::MPI::SparseMatrix& A) const {
  DynamicSparsityPattern dsp(relevant);
  DoFTools::make_sparsity_pattern(dof, dsp, cons, false);
  SparsityTools::distribute_sparsity_pattern(dsp, owned, comm, relevant);
  A.reinit(owned, owned, dsp, comm);
  const unsigned p = cfg.degree, dpc = fe->n_dofs_per_cell();
  FEValues<3> fv(*mapping, *fe, QGaussLobatto<3>(p + 1),
                 update_values | update_gradients | update_JxW_values);
  FEFaceValues<3> ff(*mapping, *fe, QGaussLobatto<2>(p + 1),
                     update_values | update_normal_vectors | update_JxW_values);
  FullMatrix<double> cmat(dpc, dpc);
  std::vector<types::global_dof_index> dofs(dpc);
  std::vector<unsigned> comp(dpc);
  for (unsigned i = 0; i < dpc; ++i) comp[i] = fe->system_to_component_index(i).first;
  std::vector<Tensor<1, 3>> grad(dpc);
  std::vector<double> val(dpc);
  for (const auto& cell : dof.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    cmat = 0;
    const unsigned ci = cell->active_cell_index();
    const double l = cell_lambda[ci], mu = cell_mu[ci], rho = cell_rho[ci];
    for (unsigned q = 0; q < fv.n_quadrature_points; ++q) {
      const double w = fv.JxW(q);
      for (unsigned i = 0; i < dpc; ++i) {
        grad[i] = fv.shape_grad_component(i, q, comp[i]);
        val[i] = fv.shape_value_component(i, q, comp[i]);
      }
      for (unsigned i = 0; i < dpc; ++i) {
        const unsigned a = comp[i];
        for (unsigned j = 0; j < dpc; ++j) {
          const unsigned b = comp[j];
          double kij = l * grad[i][a] * grad[j][b] + mu * grad[i][b] * grad[j][a];
          if (a == b) kij += mu * (grad[i] * grad[j]);
          double mij = a == b ? rho * val[i] * val[j] : 0.0;
          cmat(i, j) += (ck * kij + cm * mij) * w;
        }
      }
    }
    if (cc != 0 && cell->at_boundary())
      for (unsigned f = 0; f < GeometryInfo<3>::faces_per_cell; ++f) {
        if (!cell->face(f)->at_boundary() ||
            boundary_type(cell->face(f)->boundary_id()) != BoundaryType::absorbing)
          continue;
        ff.reinit(cell, f);
        const double cp = cell_cp[ci], cs = cell_cs[ci];
        for (unsigned q = 0; q < ff.n_quadrature_points; ++q) {
          const Tensor<1, 3> n = ff.normal_vector(q);
          for (unsigned i = 0; i < dpc; ++i) {
            if (!fe->has_support_on_face(i, f)) continue;
            const double Ni = ff.shape_value_component(i, q, comp[i]);
            if (std::abs(Ni) < 1e-12) continue;
            for (unsigned j = 0; j < dpc; ++j) {
              if (!fe->has_support_on_face(j, f)) continue;
              const double Nj = ff.shape_value_component(j, q, comp[j]);
              if (std::abs(Nj) < 1e-12) continue;
              const unsigned a = comp[i], b = comp[j];
              cmat(i, j) += cc * Ni * Nj * ff.JxW(q) * rho *
                            (cp * n[a] * n[b] + cs * ((a == b ? 1.0 : 0.0) - n[a] * n[b]));
            }
          }
        }
      }
    cell->get_dof_indices(dofs);
    cons.distribute_local_to_global(cmat, dofs, A);
  }
  A.compress(VectorOperation::add);
}

void FemModel::Impl::add_sources(double time, Vector& f) const {
  for (const auto& s : sources) {
    const double h = s.history.value(time);
    if (h == 0) continue;
    for (const auto& [i, g] : s.entries) f.local_element(i) += h * g;
  }
}

void FemModel::Impl::add_dashpots(const Vector& x, Vector& y, double scale) const {
  for (const auto& d : dash) {
    Eigen::Vector3d xv;
    for (unsigned c = 0; c < 3; ++c) xv[c] = x.local_element(d.idx[c]);
    const Eigen::Vector3d cx = d.C * xv;
    for (unsigned c = 0; c < 3; ++c) y.local_element(d.idx[c]) += scale * cx[c];
  }
}

// Average acceleration: M a(n+1) + C v(n+1) + K u(n+1) = f(n+1) with
// u(n+1) = u(n) + dt v(n) + dt^2/4 (a(n) + a(n+1)), v(n+1) = v(n) + dt/2 (a(n) + a(n+1)),
// C = alpha M + beta_R K + C_dash. Exact discrete balance: Delta(1/2 v.M.v + 1/2 u.K.u) =
// dt vbar.(fbar - C vbar), vbar = (v(n) + v(n+1))/2.
void FemModel::Impl::step_newmark() {
  const unsigned n_owned = owned.n_elements();
  const double gam = 0.5, bet = 0.25;
  const double al = cfg.rayleigh_alpha(), br = cfg.rayleigh_beta();
  if (!nm) {
    nm = std::make_unique<PetscSolve>();
    for (auto* x : {&vn, &an, &up, &vp, &rhs, &fo, &fnew}) x->reinit(u);
    vn = v;
    have_a = false;
  }
  if (nm->built_for != dt) {
    assemble_operator(constraints, 1 + gam * dt * al, bet * dt * dt + gam * dt * br, gam * dt,
                      nm->A);
    nm->x.reinit(owned, comm), nm->b.reinit(owned, comm);
    nm->init_preconditioner();
    nm->built_for = dt;
  }
  // Forces at t_n (dynamic sources, plus the constant pre-stress loads).
  fo = 0;
  add_sources(t, fo);
  if (!have_a) {
    // a(n) = M^-1 (f - K (u + beta_R v) - alpha M v - C_dash v); the initial energy.
    tmp.equ(br, vn);
    tmp += u;
    K.vmult(r, tmp);
    rhs = fo;
    if (prestressed) rhs += f_static;
    rhs -= r;
    add_dashpots(vn, rhs, -1);
    for (unsigned i = 0; i < n_owned; ++i)
      an.local_element(i) = free_dof[i] ? rhs.local_element(i) / mass.local_element(i) -
                                              al * vn.local_element(i)
                                        : 0.0;
    have_a = true;
    if (book_initial) {
      tmp = u;
      if (prestressed) tmp -= u0;
      K.vmult(r, tmp);
      double e = 0.5 * local_dot(tmp, r);
      for (unsigned i = 0; i < n_owned; ++i)
        e += 0.5 * mass.local_element(i) * vn.local_element(i) * vn.local_element(i);
      external += e;
      book_initial = false;
    }
  }
  // Predictors and the right-hand side.
  for (unsigned i = 0; i < n_owned; ++i) {
    const double ui = u.local_element(i), vi = vn.local_element(i), ai = an.local_element(i);
    up.local_element(i) = ui + dt * vi + dt * dt * (0.5 - bet) * ai;
    vp.local_element(i) = vi + dt * (1 - gam) * ai;
  }
  tmp.equ(br, vp);
  tmp += up;
  K.vmult(r, tmp);
  fnew = 0;
  add_sources(t + dt, fnew);
  for (unsigned i = 0; i < n_owned; ++i)
    rhs.local_element(i) =
        free_dof[i] ? fnew.local_element(i) + (prestressed ? f_static.local_element(i) : 0.0) -
                          r.local_element(i) - al * mass.local_element(i) * vp.local_element(i)
                    : 0.0;
  add_dashpots(vp, rhs, -1);
  Vector& a_new = tmp;
  a_new = an;
  last_iters = nm->solve(rhs, a_new, cfg.solver_tolerance, comm);
  total_iters += last_iters;
  // Update; vbar into v.
  double bnd = 0, damp = 0, ext = 0, kin = 0;
  for (unsigned i = 0; i < n_owned; ++i) {
    const double ai = a_new.local_element(i);
    const double un = up.local_element(i) + bet * dt * dt * ai;
    const double vnew = vp.local_element(i) + gam * dt * ai;
    const double vbar = 0.5 * (vn.local_element(i) + vnew);
    ext += dt * vbar * 0.5 * (fo.local_element(i) + fnew.local_element(i));
    damp += dt * al * mass.local_element(i) * vbar * vbar;
    kin += 0.5 * mass.local_element(i) * vnew * vnew;
    v.local_element(i) = vbar;
    u.local_element(i) = un;
    vn.local_element(i) = vnew;
    an.local_element(i) = ai;
  }
  // Dashpot and stiffness-damping dissipation of vbar.
  for (const auto& d : dash) {
    Eigen::Vector3d vb;
    for (unsigned c = 0; c < 3; ++c) vb[c] = v.local_element(d.idx[c]);
    bnd += dt * vb.dot(d.C * vb);
  }
  if (br > 0) {
    K.vmult(r, v);
    damp += dt * br * local_dot(v, r);
  }
  // Elastic energy 1/2 w.K.w, w = u - u0.
  tmp = u;
  if (prestressed) tmp -= u0;
  K.vmult(r, tmp);
  elastic = 0.5 * local_dot(tmp, r);
  kinetic = kin;
  boundary += bnd;
  damping += damp;
  external += ext;
  update_ppv();
  t += dt;
  ++n_steps;
}


}  // namespace blastfield::fem
