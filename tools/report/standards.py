"""Vibration limits of the three standards the report checks against (GB 6722-2014, USBM RI 8507 /
OSM 816.67, DIN 4150-3), read from the data files in standards/ beside this file, and the verdict
of a peak particle velocity at a frequency. Limits are returned in m/s whatever the table's unit.
The tables, their sources and the rules used between their points are in docs/report.md."""
import json
import math
import os

from .errors import ReportError

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "standards")
STANDARDS = ("gb6722", "usbm", "din4150")
TO_M_S = {"cm/s": 0.01, "mm/s": 0.001, "in/s": 0.0254}
TO_M = {"in": 0.0254, "mm": 0.001}


def _load(name):
    with open(os.path.join(HERE, name)) as f:
        return json.load(f)


class Standards:
    """Every table, loaded once."""

    def __init__(self):
        self.tables = {s: _load(s + ".json") for s in STANDARDS}
        self.structures = _load("structures.json")["types"]
        self.rock_types = _load("rock_types.json")

    def check_structure(self, kind, where):
        if kind not in self.structures:
            raise ReportError("%s: unknown structure type '%s'; known are: %s. %s" %
                              (where, kind, ", ".join(self.structures),
                               "Use one of them (docs/report.md lists what each means)."))

    def category(self, standard, kind):
        """The standard's category id for a structure type, or None (not covered)."""
        return self.structures[kind][standard]

    def category_name(self, standard, category):
        return self.tables[standard]["categories"][category]["name"]

    def limit(self, standard, category, f_hz):
        """(limit, upper) in m/s at frequency f_hz; upper is the top of GB 6722's range (None for
        the other standards, which give one value)."""
        t = self.tables[standard]
        c = t["categories"][category]
        u = TO_M_S[t["unit"]]
        if standard == "gb6722":
            k = gb6722_band(t["bands"], f_hz)
            lo, hi = c["ranges"][k]
            return lo * u, hi * u
        if standard == "usbm":
            d = TO_M[t["displacement_unit"]]
            w = 2 * math.pi * f_hz
            v = max(min(w * c["d_low"] * d, c["v_mid"] * u), min(w * c["d_high"] * d, c["v_high"] * u))
            return v, None
        return piecewise_linear(c["points"], f_hz) * u, None

    def band_label(self, standard, f_hz):
        if standard != "gb6722":
            return ""
        t = self.tables[standard]
        return t["bands"][gb6722_band(t["bands"], f_hz)]["label"]


def gb6722_band(bands, f_hz):
    """Index of the band holding f: a frequency on an edge belongs to the lower band."""
    for k, b in enumerate(bands):
        if b["f_max_hz"] is None or f_hz <= b["f_max_hz"]:
            return k
    return len(bands) - 1


def piecewise_linear(points, f):
    """Linear between the tabulated (f, V) points; the end values beyond them."""
    if f <= points[0][0]:
        return float(points[0][1])
    for (f0, v0), (f1, v1) in zip(points, points[1:]):
        if f <= f1:
            return v0 + (v1 - v0) * (f - f0) / (f1 - f0)
    return float(points[-1][1])


def verdict(stds, standard, kind, components):
    """Verdict of one receiver: components is a list of (ppv_m_s, f_hz) per component; each is
    checked against the limit at its own frequency, and the receiver passes when every component
    is at or below its limit. Returns a dict (None fields where the standard has no category)."""
    cat = stds.category(standard, kind)
    out = {"standard": standard, "structure": kind, "category": cat, "covered": cat is not None}
    if cat is None:
        out.update(verdict="not covered", ratio=None, limit_m_s=None, upper_m_s=None,
                   frequency_hz=None, component=None, band="")
        return out
    worst = None
    for c, (ppv, f) in enumerate(components):
        lim, up = stds.limit(standard, cat, f)
        ratio = ppv / lim if lim > 0 else math.inf
        if worst is None or ratio > worst[0]:
            worst = (ratio, c, lim, up, f)
    ratio, c, lim, up, f = worst
    out.update(verdict="pass" if ratio <= 1 else "exceeds", ratio=ratio, limit_m_s=lim,
               upper_m_s=up, frequency_hz=f, component="xyz"[c],
               band=stds.band_label(standard, f))
    if up is not None:
        out["within_range"] = ratio > 1 and components[c][0] <= up
    return out
