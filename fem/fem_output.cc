// ParaView output of the far field: snapshots of displacement, velocity and stress, and the
// surface PPV map.
#include "fem/fem_model_impl.h"

namespace blastfield::fem {

namespace {

class StressPostprocessor : public DataPostprocessor<3> {
 public:
  StressPostprocessor(const std::vector<double>& lambda, const std::vector<double>& mu)
      : lambda_(lambda), mu_(mu) {}
  void evaluate_vector_field(const DataPostprocessorInputs::Vector<3>& in,
                             std::vector<dealii::Vector<double>>& out) const override {
    const auto cell = in.template get_cell<3>();
    const double l = lambda_[cell->active_cell_index()], m = mu_[cell->active_cell_index()];
    for (unsigned q = 0; q < in.solution_gradients.size(); ++q) {
      double e[3][3];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          e[i][j] = 0.5 * (in.solution_gradients[q][i][j] + in.solution_gradients[q][j][i]);
      const double tr = e[0][0] + e[1][1] + e[2][2];
      double s[3][3];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) s[i][j] = 2 * m * e[i][j] + (i == j ? l * tr : 0.0);
      const double mean = (s[0][0] + s[1][1] + s[2][2]) / 3;
      double j2 = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          const double d = s[i][j] - (i == j ? mean : 0.0);
          j2 += 0.5 * d * d;
        }
      out[q](0) = mean;
      out[q](1) = std::sqrt(3 * j2);
    }
  }
  std::vector<std::string> get_names() const override {
    return {"mean_stress", "von_mises_stress"};
  }
  std::vector<DataComponentInterpretation::DataComponentInterpretation>
  get_data_component_interpretation() const override {
    return {DataComponentInterpretation::component_is_scalar,
            DataComponentInterpretation::component_is_scalar};
  }
  UpdateFlags get_needed_update_flags() const override { return update_gradients; }

 private:
  const std::vector<double>& lambda_;
  const std::vector<double>& mu_;
};

class FirstComponent : public DataPostprocessorScalar<3> {
 public:
  explicit FirstComponent(const std::string& name) : DataPostprocessorScalar<3>(name, update_values) {}
  void evaluate_vector_field(const DataPostprocessorInputs::Vector<3>& in,
                             std::vector<dealii::Vector<double>>& out) const override {
    for (unsigned q = 0; q < in.solution_values.size(); ++q) out[q](0) = in.solution_values[q](0);
  }
};

// DataOutFaces restricted to the boundary faces (of owned cells) with the given ids.
class SelectedFaces : public DataOutFaces<3> {
 public:
  explicit SelectedFaces(std::vector<types::boundary_id> ids) : DataOutFaces<3>(true), ids_(ids) {}
  FaceDescriptor first_face() override { return next_after(this->triangulation->begin_active(), 0); }
  FaceDescriptor next_face(const FaceDescriptor& f) override {
    return next_after(f.first, f.second + 1);
  }

 private:
  FaceDescriptor next_after(cell_iterator cell, unsigned face) {
    for (; cell != this->triangulation->end(); ++cell, face = 0) {
      if (!cell->is_active() || !cell->is_locally_owned()) continue;
      for (; face < GeometryInfo<3>::faces_per_cell; ++face)
        if (cell->face(face)->at_boundary() &&
            std::find(ids_.begin(), ids_.end(), cell->face(face)->boundary_id()) != ids_.end())
          return FaceDescriptor(cell, face);
    }
    return FaceDescriptor();
  }
  std::vector<types::boundary_id> ids_;
};


// One .vtu piece per rank and, on rank 0, the .pvtu record that joins them.
// Compressed for speed: zlib at its best ratio took most of a snapshot's time (seconds for a
// million-DoF field), for files some 20% smaller.
template <int patch_dim>
void write_pieces(DataOutInterface<patch_dim, 3>& out, const std::string& dir,
                  const std::string& stem, int rank, int n_ranks) {
  DataOutBase::VtkFlags flags;
  flags.compression_level = DataOutBase::VtkFlags::best_speed;
  out.set_flags(flags);
  std::ofstream f(dir + "/" + stem + "." + std::to_string(rank) + ".vtu");
  out.write_vtu(f);
  if (rank != 0) return;
  std::vector<std::string> pieces;
  for (int r = 0; r < n_ranks; ++r) pieces.push_back(stem + "." + std::to_string(r) + ".vtu");
  std::ofstream pf(dir + "/" + stem + ".pvtu");
  out.write_pvtu_record(pf, pieces);
}

}  // namespace

std::string FemModel::write_snapshot(const std::string& dir, const std::string& stem) const {
  auto& m = *impl_;
  m.constraints.distribute(m.u);
  m.constraints.distribute(m.v);
  m.u.update_ghost_values();
  m.v.update_ghost_values();
  StressPostprocessor stress(m.cell_lambda, m.cell_mu);
  {
    DataOut<3> out;
    out.attach_dof_handler(m.dof);
    const std::vector<DataComponentInterpretation::DataComponentInterpretation> vec(
        3, DataComponentInterpretation::component_is_part_of_vector);
    out.add_data_vector(m.u, std::vector<std::string>(3, "displacement"),
                        DataOut<3>::type_dof_data, vec);
    out.add_data_vector(m.v, std::vector<std::string>(3, "velocity"), DataOut<3>::type_dof_data,
                        vec);
    out.add_data_vector(m.u, stress);
    out.build_patches(*m.mapping, m.cfg.snapshot_at_vertices ? 1 : m.cfg.degree);
    write_pieces(out, dir, stem, m.rank, m.n_ranks);
  }
  m.u.zero_out_ghost_values();
  m.v.zero_out_ghost_values();
  return stem + ".pvtu";
}

void FemModel::write_surface_ppv(const std::string& dir) const {
  auto& m = *impl_;
  m.tmp = 0;
  for (std::size_t k = 0; k < m.surface_nodes.size(); ++k)
    for (unsigned c = 0; c < 3; ++c) m.tmp.local_element(m.surface_nodes[k][c]) = m.surface_ppv[k];
  m.tmp.update_ghost_values();
  FirstComponent ppv("ppv");
  SelectedFaces out(m.surface_ids);
  out.attach_dof_handler(m.dof);
  out.add_data_vector(m.tmp, ppv);
  out.build_patches(*m.mapping, m.cfg.degree);
  write_pieces(out, dir, "surface_ppv", m.rank, m.n_ranks);
  m.tmp.zero_out_ghost_values();
  m.tmp = 0;
}


}  // namespace blastfield::fem
