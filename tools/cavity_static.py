"""Static cavity pressure of a run's charge if the rock stayed elastic: the gas adiabat
(paper eq. 19-22) balanced against the Lame expansion of a spherical cavity in an infinite
elastic medium, dV/V = 3 p / (4 G). Independent of the C++ code: it reads only the run's
parameters.json and summary.json. Used by tools/plot_cavity.py and tests/verify_cavity_static.py.

The blocky cavity is a cube, not a sphere, and the lattice of springs is not exactly isotropic,
so a few per cent between this and an unbreakable run is expected."""
import json, os
from scipy.optimize import brentq


def _value(params, section, name):
    return float(params[section][name]["value"])


def static_pressure(run_dir):
    """Pressure (Pa) at which the gas of the run's first charge holds an elastic cavity still."""
    params = json.load(open(os.path.join(run_dir, "parameters.json")))
    summary = json.load(open(os.path.join(run_dir, "summary.json")))
    E, nu = _value(params, "Rock", "Young's modulus"), _value(params, "Rock", "Poisson's ratio")
    G = E / (2 * (1 + nu))
    rho, D = _value(params, "Charge", "Density"), _value(params, "Charge", "Detonation velocity")
    Q, W = _value(params, "Charge", "Heat of explosion"), _value(params, "Charge", "Mass")
    g1, g2 = _value(params, "Charge", "First exponent"), _value(params, "Charge", "Second exponent")
    mode = params["Charge"]["Gas volume"]["value"]
    vc = summary["charges"][0]["cavity_volume_m3"]
    if mode == "charge blocks":
        W = rho * vc          # the charge blocks are the explosive
    v0 = W / rho
    p0 = rho * D * D / (2 * (g1 + 1))                                            # eq. 21
    pk = p0 * ((g2 - 1) / (g1 - g2) * ((g1 - 1) * Q * W / (p0 * v0) - 1)) ** (g1 / (g1 - 1))  # eq. 22
    vk = v0 * (p0 / pk) ** (1 / g1)

    def gas(v):
        return p0 * (v0 / v) ** g1 if v <= vk else pk * (vk / v) ** g2    # eq. 19, 20

    def gas_volume(p):
        grown = vc * 3 * p / (4 * G)
        if mode == "charge plus expansion":
            return v0 + grown             # the charge's volume plus what the walls swept
        return max(vc, v0) + grown        # the gas fills the cavity (or the charge blocks)

    return brentq(lambda p: p - gas(gas_volume(p)), 1e-6 * p0, p0)
