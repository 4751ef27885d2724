#include "dem/explosive_gas.h"

#include <cmath>
#include <cstdio>

#include "io/input_error.h"

namespace blastfield::dem {

ExplosiveGas::ExplosiveGas(const ExplosiveProperties& e, const std::string& section) : e_(e) {
  const double g = e.gamma, g2 = e.gamma2;
  if (!(g > g2 && g2 > 1))
    throw io::InputError(section + "Second exponent", std::to_string(g2),
                         "must satisfy 1 < gamma' < gamma (" + std::to_string(g) + ")",
                         "The paper uses gamma = 3 and gamma' = 4/3.");
  v0_ = e.mass / e.density;
  p0_ = e.density * e.detonation_velocity * e.detonation_velocity / (2 * (g + 1));  // eq. 21
  const double bracket = (g2 - 1) / (g - g2) * ((g - 1) * e.heat_of_explosion * e.mass / (p0_ * v0_) - 1);
  if (!(bracket > 0)) {
    char v[64];
    std::snprintf(v, sizeof v, "%g", e.heat_of_explosion);
    throw io::InputError(section + "Heat of explosion", v,
                         "eq. 22 needs (gamma-1) Q_w W > P0 V0, i.e. Q_w > rho_e D^2 / "
                         "(2 (gamma^2 - 1))",
                         "Check the heat of explosion [J/kg] and the detonation velocity.");
  }
  pk_ = p0_ * std::pow(bracket, g / (g - 1));  // eq. 22
  vk_ = v0_ * std::pow(p0_ / pk_, 1 / g);
}

double ExplosiveGas::pressure(double v) const {
  if (!(v > 0)) return p0_;
  if (v <= vk_) return p0_ * std::pow(v0_ / v, e_.gamma);   // eq. 19
  return pk_ * std::pow(vk_ / v, e_.gamma2);                 // eq. 20
}

double ExplosiveGas::expansion_work(double v) const {
  // integral of P dV from V0 to V along the two adiabats
  auto adiabat = [](double p_a, double v_a, double g, double v_b) {
    return p_a * v_a / (g - 1) * (1 - std::pow(v_a / v_b, g - 1));
  };
  const double g = e_.gamma, g2 = e_.gamma2;
  if (v <= vk_) return adiabat(p0_, v0_, g, v);
  return adiabat(p0_, v0_, g, vk_) + adiabat(pk_, vk_, g2, v);
}

}  // namespace blastfield::dem
