// The explosive source (issue 3; paper section 3, eq. 19-22).
#include <gtest/gtest.h>

#include <cmath>

#include "dem/explosive_gas.h"
#include "io/input_error.h"
#include "scene_loader.h"

using blastfield::testing::load_dem;
namespace dem = blastfield::dem;

// Reference: a hand calculation for the paper's explosive (1000 kg/m^3, 4000 m/s, 4180 kJ/kg,
// 0.03 kg, gamma 3 and 4/3):
//   P0 = rho D^2 / (2 (gamma+1)) = 1000 * 4000^2 / 8 = 2.0e9 Pa
//   (gamma-1) Q W / (P0 V0) = 2 * 4.18e6 * 0.03 / (2e9 * 3e-5) = 4.18
//   Pk = P0 [ (1/3)/(5/3) * (4.18 - 1) ]^(3/2) = 2e9 * 0.636^1.5 = 1.014415e9 Pa
//   Vk = V0 (P0/Pk)^(1/3) = 3.761774e-5 m^3
//   P(1e-4 m^3) = Pk (Vk/1e-4)^(4/3) = 2.754689e8 Pa; P(2e-5) = P0 (3/2)^3 = 6.75e9 Pa
TEST(DemCharge, TwoStageAdiabatMatchesHandCalculation) {
  dem::ExplosiveProperties e;
  e.mass = 0.03, e.density = 1000, e.detonation_velocity = 4000, e.heat_of_explosion = 4.18e6;
  const dem::ExplosiveGas gas(e, "Charge/");
  EXPECT_NEAR(gas.charge_volume(), 3e-5, 1e-15);
  EXPECT_NEAR(gas.initial_pressure() / 2.0e9, 1.0, 1e-12);
  EXPECT_NEAR(gas.transition_pressure() / 1.014415015661736e9, 1.0, 1e-12);
  EXPECT_NEAR(gas.transition_volume() / 3.761773969316393e-05, 1.0, 1e-12);
  EXPECT_NEAR(gas.pressure(3e-5) / 2.0e9, 1.0, 1e-12);
  EXPECT_NEAR(gas.pressure(2e-5) / 6.75e9, 1.0, 1e-12);
  EXPECT_NEAR(gas.pressure(3.5e-5) / 1.259475218658892e9, 1.0, 1e-12);
  EXPECT_NEAR(gas.pressure(1e-4) / 2.7546891492509377e8, 1.0, 1e-12);
  // continuous at Vk
  EXPECT_NEAR(gas.pressure(gas.transition_volume() * (1 + 1e-12)) / gas.transition_pressure(),
              1.0, 1e-9);
  // Work: the integral of P dV, checked by the trapezoidal rule.
  double w = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const double a = 3e-5 + (1e-4 - 3e-5) * k / n, b = 3e-5 + (1e-4 - 3e-5) * (k + 1) / n;
    w += 0.5 * (gas.pressure(a) + gas.pressure(b)) * (b - a);
  }
  EXPECT_NEAR(gas.expansion_work(1e-4) / w, 1.0, 1e-8);
  // Eq. 22 chooses Pk so that expanding to infinity releases the heat of explosion Q_w W
  // (125.4 kJ here); at 1e6 m^3 the remainder is below (Vk/V)^(1/3) ~ 3e-4 of it.
  EXPECT_NEAR(gas.expansion_work(1e6) / (4.18e6 * 0.03), 1.0, 1e-3);
}

TEST(DemCharge, ImpossibleExplosiveIsRejected) {
  dem::ExplosiveProperties e;
  e.heat_of_explosion = 1e5;  // far too little energy for this detonation pressure
  EXPECT_THROW(dem::ExplosiveGas(e, "Charge/"), blastfield::io::InputError);
}

// Reference: the gas does work P dV on the rock. On the paper's refined cavity scene, elastic
// and without gravity, the external work in the energy ledger (the forces the gas puts on the
// cavity faces, times their motion) must equal the integral of P dV along the adiabat from the
// initial to the final cavity volume. Tolerance 1%.
TEST(DemCharge, GasWorkEqualsPdV) {
  auto model = load_dem("inputs/paper/cavity_pressure_refined.prm",
                        {"Gravity/Acceleration=0", "Rock/Cohesion=1e12",
                         "Rock/Tensile strength=1e12", "Charge/Gas volume=cavity",
                         "Damping/Contact damping ratio=0"});
  ASSERT_TRUE(model->has_charge());
  EXPECT_EQ(model->n_charge_blocks(), 8);
  EXPECT_NEAR(model->charge_cavity_volume() / std::pow(2.0 / 32, 3), 1.0, 1e-12);
  while (model->time() < 2e-4) model->step();
  model->request_energy();
  model->step();
  const auto e = model->energy();
  const auto* gas = model->gas();
  const double pdv = gas->expansion_work(model->cavity_volume()) -
                     gas->expansion_work(model->charge_cavity_volume());
  EXPECT_GT(model->cavity_volume(), model->charge_cavity_volume());
  EXPECT_NEAR(e.external / pdv, 1.0, 0.01);
  EXPECT_NEAR((e.kinetic + e.elastic + e.boundary) / e.external, 1.0, 0.01);
  std::printf("gas work %.6g J, integral P dV %.6g J, cavity %.4g -> %.4g m^3\n", e.external,
              pdv, model->charge_cavity_volume(), model->cavity_volume());
}

// Reference: the charge's own volume, mass / density. With `Charge blocks = charge volume`
// the cavity grows by whole shells of equally distant blocks while a shell brings it closer to
// that volume, so it ends within half a shell of it: between 0.5 and 1.5 times the charge on
// the seven Table 1 meshes (whose shells are 1 to 3 times the 8-block core). The paper's rule
// (`smallest`) keeps the 8 finest blocks.
TEST(DemCharge, CavitySizedToTheCharge) {
  for (const char* row : {"0.512", "1", "1.728", "3.375", "8", "27", "64"}) {
    const std::string scene = std::string("inputs/paper/crater_") + row + "kg.prm";
    auto sized = load_dem(scene);
    const double charge = sized->gas()->charge_volume();
    EXPECT_GE(sized->charge_cavity_volume(), 0.5 * charge) << scene;
    EXPECT_LE(sized->charge_cavity_volume(), 1.5 * charge) << scene;
    EXPECT_GE(sized->n_charge_blocks(), 8) << scene;
    auto smallest = load_dem(scene, {"Charge/Charge blocks=smallest"});
    EXPECT_EQ(smallest->n_charge_blocks(), 8) << scene;
    EXPECT_LE(smallest->charge_cavity_volume(), sized->charge_cavity_volume()) << scene;
  }
}

// Reference: with `Gas volume = charge blocks` the charge blocks are the explosive: the gas law
// holds rho_e times their volume (for the refined cavity scene, 8 blocks of 1/32 m: 0.244 kg
// instead of the scene's 0.03 kg) and starts at P0 = rho_e D^2 / (2 (gamma + 1)) = 2.0 GPa in
// exactly that volume; Pk does not depend on the mass (eq. 22 with W = rho_e V0).
TEST(DemCharge, ChargeBlocksAreTheExplosive) {
  auto literal = load_dem("inputs/paper/cavity_pressure_refined.prm",
                          {"Charge/Gas volume=charge blocks"});
  auto own = load_dem("inputs/paper/cavity_pressure_refined.prm");
  const double v_blocks = 8 * std::pow(1.0 / 32, 3);
  EXPECT_NEAR(literal->gas()->charge_volume() / v_blocks, 1.0, 1e-12);
  EXPECT_NEAR(literal->charge_cavity_volume() / v_blocks, 1.0, 1e-12);
  EXPECT_NEAR(own->gas()->charge_volume() / (0.03 / 1000), 1.0, 1e-12);
  EXPECT_NEAR(literal->gas()->initial_pressure(), 1000 * 4000.0 * 4000 / 8, 1e-3);
  EXPECT_NEAR(literal->gas()->transition_pressure() / own->gas()->transition_pressure(), 1.0, 1e-12);
  literal->step();
  EXPECT_NEAR(literal->cavity_pressure() / 2e9, 1.0, 1e-6) << "the first step acts at P0";
}
