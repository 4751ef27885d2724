// The explosive source of the paper's section 3: detonation gas filling the charge volume at
// once, then expanding adiabatically in two stages (eq. 19-22):
//   P V^gamma = P0 V0^gamma        for P >= Pk  (gamma = 3)
//   P V^gamma' = Pk Vk^gamma'       for P <  Pk  (gamma' = 4/3)
//   P0 = rho_e D^2 / (2 (gamma + 1))                                               (eq. 21)
//   Pk = P0 { (gamma'-1)/(gamma-gamma') [ (gamma-1) Q_w W / (P0 V0) - 1 ] }^(gamma/(gamma-1))  (eq. 22)
// A cavity larger than the charge (decoupled charge) is reached along the same adiabat: the gas
// expands from (P0, V0) to the cavity volume before it pushes on the rock.
#pragma once

#include <string>

namespace blastfield::dem {

struct ExplosiveProperties {
  double mass = 1;                 // W, kg
  double density = 1000;           // rho_e, kg/m^3
  double detonation_velocity = 4000;  // D, m/s
  double heat_of_explosion = 4.18e6;  // Q_w, J/kg
  double gamma = 3;                // first adiabatic exponent
  double gamma2 = 4.0 / 3.0;       // second adiabatic exponent (gamma')
};

class ExplosiveGas {
 public:
  // Throws io::InputError (parameters under `section`) if the two-stage law has no solution.
  ExplosiveGas(const ExplosiveProperties& e, const std::string& section);
  double initial_pressure() const { return p0_; }      // P0, Pa
  double transition_pressure() const { return pk_; }   // Pk, Pa
  double charge_volume() const { return v0_; }         // V0 = W / rho_e, m^3
  double mass() const { return e_.mass; }              // W the gas law holds, kg
  double transition_volume() const { return vk_; }     // Vk, m^3
  double pressure(double volume) const;                // P(V), Pa
  // Work the gas does expanding from V0 to V (J): the source of the energy ledger's input.
  double expansion_work(double volume) const;

 private:
  ExplosiveProperties e_;
  double p0_, pk_, v0_, vk_;
};

}  // namespace blastfield::dem
