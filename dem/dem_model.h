// The block DEM of the paper's section 2: rigid box blocks joined by face contacts with 4 lp
// points (eq. 1), incremental relative displacement from velocities and spins (eq. 6-8) in the
// contact's local frame (eq. 9-11), forces and moments summed to the centroids (eq. 12-15),
// Mohr-Coulomb with tension cut-off (eq. 17-18), mass and contact damping (eq. 2-3), viscous
// boundaries (eq. 16), geostatic initial state, face loads. Leapfrog (central difference) in time,
// rotations by quaternion with angular momentum as the integrated variable, so that large
// rotations stay correct and a free body conserves angular momentum exactly.
#pragma once

#include <mpi.h>

#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "dem/block_mesh.h"
#include "dem/block_model.h"
#include "dem/contact_detection.h"
#include "dem/crater.h"
#include "dem/dem_config.h"
#include "dem/explosive_gas.h"
#include "dem/partition.h"
#include "dem/tiled_sum.h"
#include "dem/volumetric_coupling.h"
#include "dem/voronoi_mesh.h"
#include "io/energy.h"
#include "io/exact_sum.h"

namespace blastfield::io {
struct HexCells;
}

namespace blastfield::dem {

class DemModel {
 public:
  DemModel(const DemConfig& config, MPI_Comm comm);

  // Set-up figures.
  std::size_t n_blocks() const { return blocks_.n; }
  std::size_t n_contacts() const { return n_global_contacts_; }
  std::size_t n_lp_points() const { return 4 * n_global_contacts_; }
  double critical_time_step() const { return dt_critical_; }
  double time_step() const { return dt_; }
  // Length of the step just taken (it differs from time_step() right after a split).
  double last_step() const { return last_drift(); }
  // Throws io::InputError if dt exceeds the critical step.
  void set_time_step(double dt);
  double finest_block_size() const;
  // Wave speeds of the block lattice along the block axes (= the rock's when calibrated), m/s.
  double lattice_p_wave_speed() const { return c_p_eff_; }
  double lattice_s_wave_speed() const { return c_s_eff_; }
  double memory_bytes() const;
  const DemConfig& config() const { return config_; }

  // One leapfrog step: t -> t + dt. Collective.
  void step();
  double time() const { return time_; }
  unsigned long steps() const { return steps_; }

  // Energy ledger up to now, summed over ranks (collective). The kinetic term is the one of the
  // last completed step, 1/2 v_(n-1/2) M v_(n+1/2).
  io::EnergyRow energy() const;
  // True if any owned block state is NaN/inf (collective).
  bool has_non_finite() const;

  // Receivers: the block that contains p at t = 0 (-1 if none), and the velocity of the
  // material point p of that block now, rotation included. Only on the owning rank.
  int locate(const std::array<double, 3>& p) const;
  bool owns(int block) const { return partition_->owns(block); }
  std::array<double, 3> point_velocity(int block, const std::array<double, 3>& p0) const;

  // Blocks owned by this rank as hexahedra with displacement, velocity, broken lp count, rock
  // pressure (from the mean block stress), level and rank.
  void fill_snapshot(io::HexCells& cells) const;

  // The charges (paper section 3), k in the order of config().charges.
  std::size_t n_charges() const { return charges_.size(); }
  bool has_charge() const { return !charges_.empty(); }
  const ExplosiveGas* gas(std::size_t k = 0) const { return charges_.at(k).gas.get(); }
  double charge_cavity_volume(std::size_t k = 0) const { return charges_.at(k).volume0; }  // t = 0, m^3
  double cavity_volume(std::size_t k = 0) const { return charges_.at(k).volume; }  // last step, m^3
  double cavity_pressure(std::size_t k = 0) const { return charges_.at(k).pressure; }  // last step, Pa
  int n_charge_blocks(std::size_t k = 0) const { return charges_.at(k).n_blocks; }
  // Thickness of the blocks on the cavity's wall (area-weighted over its faces), m.
  double cavity_wall_block(std::size_t k = 0) const { return charges_.at(k).wall_block; }
  // Radius a of the sphere of the cavity's volume at t = 0, m.
  double cavity_sphere_radius(std::size_t k = 0) const {
    return std::cbrt(3 * charges_.at(k).volume0 / (4 * M_PI));
  }
  // How much harder a point cavity of blocks drives the elastic far field than the sphere of its
  // volume: about h / (2a), measured at four resolutions (coupled.sharpe_convergence).
  double cavity_source_excess(std::size_t k = 0) const {
    return cavity_wall_block(k) / (2 * cavity_sphere_radius(k));
  }
  // Highest frequency the gas springs alone allow, rad/s (0 without a charge).
  double gas_frequency() const { return std::sqrt(gas_stiffness_bound_); }

  // The blocks of the top surface (zmax) now, gathered on every rank (collective).
  std::vector<SurfaceBlock> surface_blocks() const;

  // Splits the given blocks into 8 similar children each (eq. 4-5), and neighbours where the
  // level rule needs it. Collective: every rank splits the same blocks. The children take the
  // parent's rigid motion, so mass, momentum and angular momentum are conserved to round-off;
  // joints on the parent's faces pass their stresses to the children's joints; the new inner
  // joints start intact with the parent's mean stress. The elastic energy this changes is
  // booked as splitting (the re-meshing, either sign). Returns the new block count.
  std::size_t split_blocks(const std::vector<int>& blocks);
  // Blocks that Self splitting would split now (collective).
  std::vector<int> blocks_to_split();
  // Mean stress of every block (9 per block, row-major, tension positive) from the forces of
  // its joints and of the gas on its cavity faces: sigma = (1/V) sum r (x) f, symmetrised.
  // With the isotropic rock, the volumetric forces on its faces count too unless joints_only.
  std::vector<double> mean_block_stress(const Blocks& blocks, const Contacts& contacts,
                                        bool joints_only = false) const;
  // The owned blocks' mean stress now, everything included (the same layout).
  std::vector<double> block_stress() const { return mean_block_stress(blocks_, contacts_); }
  // Incremented by every split: block indices from before are no longer valid.
  unsigned topology_version() const { return topology_version_; }

  // ---- Ties to the far field (sides of type coupled). Each lp point of a face on a coupled
  // side is a wall contact of the joint law whose wall moves with the far field: it takes the
  // far field's velocity at its point and hands back its force. Tie points are numbered
  // 4 t + k (face t in the block mesh's face order, lp point k), the same on every rank.
  struct TiePoint {
    std::array<double, 3> position;  // world, t = 0, m
    std::array<double, 3> normal;    // from the block towards the far field
    double kn, ks;                   // spring stiffness K A_s, N/m
    std::array<double, 3> force;     // on the far field at t = 0 (geostatic joint force), N
  };
  std::size_t n_tie_points() const { return 4 * n_tie_faces_; }
  std::vector<TiePoint> tie_points() const;  // collective; the same on all ranks
  // The far field's velocity at every tie point (3 per point, world, m/s) for the next steps.
  void set_tie_velocities(const std::vector<double>& v) { tie_velocity_ = v; }
  // Forces of the ties on the far field at the start of the last step (3 per point, N): this
  // rank's ties only, zeros elsewhere (sum over ranks for all of them).
  const std::vector<double>& tie_forces() const { return tie_force_; }
  // Work of the ties' forces less their t = 0 values on the far field as this model's steps
  // see it: each step's wall motion dt v times the mean of the forces at the step's two ends, J.
  // Collective.
  double tie_work() const;
  // The step this model would take by itself (Time step, or safety factor x critical), s.
  double automatic_time_step() const {
    return config_.time_step > 0 ? config_.time_step : config_.safety_factor * dt_critical_;
  }

  // Blocks/Geometry = voronoi: block b's polyhedron at t = 0 (world).
  bool polyhedral() const { return voronoi_ != nullptr; }
  const ConvexPolyhedron& block_shape(std::size_t b) const { return voronoi_->shape(b); }
  // The isotropic rock's volumetric coupling (null for the lattice), for tests.
  const VolumetricCoupling* volumetric() const { return volumetric_.get(); }
  // Contact detection (null when off): its figures for summary.json and tests.
  const ContactDetection* contact_detection() const { return detection_.get(); }
  // Breaks and releases every joint between blocks (and at fixed walls if walls): loose blocks
  // that meet only through contact detection (tests of the contact law; blocks may then be
  // placed anywhere). The candidates are found at once. Collective.
  void release_all_joints(bool walls);

  // For tests and diagnostics.
  const Blocks& blocks() const { return blocks_; }
  Blocks& blocks() { return blocks_; }
  const Contacts& contacts() const { return contacts_; }
  Contacts& contacts() { return contacts_; }
  const std::vector<int>& global_contact_ids() const { return contact_ids_; }
  const Partition& partition() const { return *partition_; }
  // Collective. With at_ties_only: those of the joints (and ties) of blocks tied to the far field.
  std::size_t n_broken_points(bool at_ties_only = false) const;
  // Per charge, the largest distance from it (the nearest point of its column) to a joint with
  // a broken lp point, at the joints' start positions, m (0 if none). Collective.
  std::vector<double> broken_reach() const;
  // Resultant force that contact c (local index) applies on block j, world frame, N.
  std::array<double, 3> contact_force(std::size_t c) const;

 private:
  void set_up(const BlockMesh& mesh);
  void set_up_blocks(const BlockMesh& mesh);
  void set_up_contacts(const BlockMesh& mesh);
  void set_up_boundaries(const BlockMesh& mesh);
  void set_up_geostatic_state();
  io::ExactSum stored_elastic_energy() const;  // of the joints this rank books
  // Every joint's state (what a split reads), on every rank; contacts_ is left empty
  // (collective).
  Contacts take_all_contacts();
  void compute_critical_time_step();
  // The step bound for the rates omega^2 / 2 (max over blocks of lambda_max(M^-1/2 K_bb M^-1/2),
  // with what the coupling and the gas add) and of the dashpots.
  double critical_step_for(double rate, double damping_rate) const;
  // Lowers the step to the safety factor x the (new, lower) critical step if it must.
  void adopt_critical_step();
  // Joint stiffness per unit area K_n, K_s across a joint of centroid distance L (wave-speed
  // calibration, or the manual values), Pa/m.
  struct JointStiffness {
    double kn, ks;
  };
  JointStiffness joint_stiffness(double spacing) const;
  // P and S speeds of the block lattice along the axes for blocks of size h, m/s.
  std::array<double, 2> lattice_speeds(double h) const;
  // Contact c's pair for contact detection: (min, max) of its blocks, or (i, -1 - side) at a wall.
  std::array<int, 2> joint_pair(std::size_t c) const;
  template <bool with_energy, bool polygons>
  void contact_forces();
  // The isotropic rock's volumetric forces of this step (after the joints'), on blocks and ties.
  void volumetric_forces();
  void external_forces();
  template <bool with_energy>
  void integrate();

  DemConfig config_;
  MPI_Comm comm_;
  std::unique_ptr<BlockMeshBuilder> builder_;
  std::unique_ptr<VoronoiMeshBuilder> voronoi_;  // Blocks/Geometry = voronoi (then builder_ gave
                                                 // only the seeds)
  void set_up_from_builder();  // set_up() with the builder's mesh now
  std::unique_ptr<Partition> partition_;
  Blocks blocks_;
  Contacts contacts_;  // the contacts this rank computes, in global order
  std::vector<int> contact_ids_;
  std::vector<std::uint8_t> own_i_, own_j_;
  // Joints that broke since the last self-splitting check: they passed the split threshold
  // inside a step, so they mark their blocks too (else the split would depend on the step).
  std::vector<std::uint8_t> broke_since_check_;
  std::size_t n_global_contacts_ = 0;
  Strength strength_;
  // The isotropic rock's volumetric coupling (null for the paper's lattice), and the contact
  // normals of the step (world) that its forces act along.
  std::unique_ptr<VolumetricCoupling> volumetric_;
  std::unique_ptr<ContactDetection> detection_;
  // Per owned block, lambda_max of its joints' M^-1/2 K_bb M^-1/2 and of their dashpots (2 per
  // block); their maxima over all blocks; what the coupling and the gas add (omega^2 / 2).
  std::vector<double> joint_rate_;
  double joint_rate_max_[2] = {0, 0};
  double extra_rate_ = 0;
  // Joints released in this step, and each block's contacts (built at the first release), to
  // compute the released blocks' joint rates again.
  std::vector<std::size_t> released_now_;
  std::vector<int> block_contacts_start_, block_contacts_;
  void update_joint_rates();
  std::vector<double> contact_normal_;
  std::vector<BoundaryFace> boundary_faces_;
  struct LoadedFace {
    int block;
    int load;
    std::array<double, 3> centre, normal;  // body frame
    double area;
  };
  std::vector<LoadedFace> loaded_faces_;
  // One charge's gas on its cavity.
  struct ChargeState {
    std::unique_ptr<ExplosiveGas> gas;
    std::vector<LoadedFace> faces;  // owned blocks' faces on the cavity
    std::vector<double> fire_time;  // when the detonation front reaches each face, s
    // Until then the face carries the geostatic force of the charge it borders (world, N, N m):
    // a hole that has not fired holds the rock as its charge does, so nothing creeps into it.
    std::vector<double> hold_force, hold_moment;
    std::vector<double> face_x0;    // their centres at the last update (world), m
    double volume0 = 0, volume = 0, pressure = 0;  // m^3, m^3, Pa
    double wall_block = 0;  // thickness of the blocks on its wall (area-weighted), m
    int n_blocks = 0;
  };
  std::vector<ChargeState> charges_;
  // Top-surface (zmax) faces of owned blocks, and per block the largest speed its top-face centre
  // has reached (the surface PPV map, surface.csv), m/s.
  std::vector<std::pair<int, std::array<double, 3>>> top_faces_;
  std::vector<double> peak_surface_speed_;
  void track_surface_speed();
  double gas_stiffness_bound_ = 0;  // omega^2 of the gas springs, 1/s^2
  // Ties (coupled sides): face number by face centre (kept through splits), which blocks carry
  // one, the far field's velocity and the ties' forces per tie point.
  std::map<std::array<long long, 3>, int> tie_numbers_;
  std::size_t n_tie_faces_ = 0;
  std::vector<std::uint8_t> tie_block_;
  std::vector<double> tie_velocity_, tie_force_;
  std::vector<double> tie_last_, tie_force_start_;  // tie_force_ of the step before, at t = 0
  std::vector<int> tie_booked_by_;  // per tie, its block if this rank books it, else -1
  unsigned topology_version_ = 0;
  // Every cavity's volume now (collective); advances the faces' last positions.
  std::vector<double> current_cavity_volumes();
  std::vector<double> f_load_;  // per block, this step's face-load force (world)
  std::vector<double> m_load_;
  std::vector<int> loaded_blocks_;

  double dt_ = 0, dt_critical_ = 0;
  double dt_drift_ = 0;  // length of the last drift x_n - x_(n-1) (0 before the first step)
  double dt_resume_ = 0;  // the step to go on with after a shortened first step after a split
  double last_drift() const { return dt_drift_ > 0 ? dt_drift_ : dt_; }
  double time_ = 0;
  unsigned long steps_ = 0;
  double c_p_eff_ = 0, c_s_eff_ = 0;
  // The ledger, this rank's part: each term summed exactly (io/exact_sum.h) from this step's
  // sums per tile of blocks (dem/tiled_sum.h), so that energy() and tie_work() are the same
  // bits on any number of ranks. Dissipation and work: since t = 0; kinetic, elastic and
  // tie_elastic (the ties' springs, booked as interface): at the last energy step.
  enum Term : int {
    kKinetic, kElastic, kTieElastic, kDamping, kFriction, kBreakage, kBoundary, kExternal,
    kSplitting, kTieWork, kTerms
  };
  std::array<TiledSum, kTerms> step_sums_;
  std::array<io::ExactSum, kTerms> ledger_;
  // The step's tile sums into the ledger (the energy-step terms only on an energy step).
  void book_step_sums(bool energy_step);
  // The ledger's terms summed over the ranks. Collective.
  std::array<io::ExactSum, kTerms> ledger_over_ranks() const;
  bool energy_step_ = true;     // compute kinetic/elastic on this step
 public:
  // Ask for the kinetic and elastic terms to be computed during the next step.
  void request_energy() { energy_step_ = true; }
};

}  // namespace blastfield::dem
