"""Every figure of the report, computed once from a loaded run into one JSON-ready dict (written
as report.json and rendered as HTML): the per-receiver analysis, the verdicts, the attenuation
fits, the safe distances, the energy ledger's figures and the stamp of accuracy and cost."""
import math
import os

import numpy as np

from . import analysis, fits
from .errors import ReportError
from .run_data import param, param_vector, verification_record
from .standards import STANDARDS, verdict

Q_RULE = ("Q = the maximum charge per delay: the largest mass of the run's charges that fire "
          "within any 8 ms (USBM RI 8507 / OSM), summary.json max_charge_per_delay_kg")
R_RULE = ("R = distance from the receiver to the nearest charge point: the charge's position, "
          "or the middle of the column for a column charge (as the run's receivers.csv)")


def _finite(x):
    return x if (x is not None and math.isfinite(x)) else None


def receiver_figures(run, stds, standards, default_structure):
    out = []
    for r, name in enumerate(run.names):
        a = analysis.analyse(run.time, run.velocity[r])
        given = run.structures[r].strip()
        kind = given or default_structure
        if given:
            stds.check_structure(given, "receiver '%s' (receivers.h5 /structures, from the "
                                        "stations file's 5th column)" % name)
        rec = {"name": name, "structure": kind,
               "structure_from": "stations file" if given else "--structure default",
               "position_m": [float(x) for x in run.positions[r]]}
        if run.distance is not None:
            R = float(run.distance[r])
            rec["distance_m"] = R
            rec["scaled_distance_cube_root_m_kg13"] = R / run.Q ** (1 / 3)
            rec["scaled_distance_square_root_m_kg12"] = R / run.Q ** 0.5
        rec.update(a)
        rec["frequency_zero_crossing_hz"] = [_finite(x) for x in a["frequency_zero_crossing_hz"]]
        rec["dominant_frequency_zero_crossing_hz"] = _finite(a["dominant_frequency_zero_crossing_hz"])
        if run.ppv_h5 is not None:
            rec["ppv_h5_m_s"] = float(run.ppv_h5[r])
        comps = [(a["ppv_m_s"][c], a["frequency_fft_hz"][c]) for c in range(3)]
        rec["verdicts"] = {s: verdict(stds, s, kind, comps) for s in standards}
        out.append(rec)
    return out


def attenuation(run, receivers):
    """Both laws fitted to the vector-sum PPV of the receivers with R > 0 and PPV > 0."""
    if run.distance is None or not run.Q > 0:
        return None, "the run has no charge (summary.json 'charges' is empty): no scaled distance"
    R = np.array([x["distance_m"] for x in receivers])
    V = np.array([x["ppv_vector_m_s"] for x in receivers])
    keep = (R > 0) & (V > 0)
    if len(np.unique(np.round(R[keep], 12))) < 2:
        return None, ("fewer than two receivers at different distances with a non-zero PPV: "
                      "no law can be fitted")
    used = [x["name"] for x, k in zip(receivers, keep) if k]
    sad = fits.fit_sadovsky(R[keep], V[keep], run.Q)
    sq = fits.fit_square_root(R[keep], V[keep], run.Q)
    for f in (sad, sq):
        f["receivers"] = used
    sad["K_cm_s"] = sad["K_m_s"] * 100
    sad["K_ci_cm_s"] = [k * 100 for k in sad["K_ci_m_s"]] if sad["K_ci_m_s"] else None
    sq["K_mm_s"] = sq["K_m_s"] * 1000
    sq["K_ci_mm_s"] = [k * 1000 for k in sq["K_ci_m_s"]] if sq["K_ci_m_s"] else None
    return {"sadovsky": sad, "square_root": sq, "ppv": "vector sum", "Q_kg": run.Q}, None


def table3(stds, rock_type):
    rows = stds.rock_types["rock_types"]
    chosen = [rock_type] if rock_type else list(rows)
    return [dict(id=k, **rows[k]) for k in chosen]


def safe_distances(stds, standards, laws, f_rep):
    out = []
    for kind in stds.structures:
        for s in standards:
            cat = stds.category(s, kind)
            row = {"structure": kind, "standard": s, "category": cat, "frequency_hz": f_rep}
            if cat is None or laws is None or not f_rep or f_rep <= 0:
                row.update(limit_m_s=None, R_sadovsky_m=None, R_square_root_m=None)
            else:
                lim, up = stds.limit(s, cat, f_rep)
                sad, sq = laws["sadovsky"], laws["square_root"]
                row.update(limit_m_s=lim, upper_m_s=up, band=stds.band_label(s, f_rep),
                           R_sadovsky_m=fits.safe_distance_sadovsky(sad["K_m_s"], sad["alpha"],
                                                                     laws["Q_kg"], lim)
                           if sad["alpha"] > 0 else None,
                           R_square_root_m=fits.safe_distance_square_root(sq["K_m_s"], sq["beta"],
                                                                          laws["Q_kg"], lim)
                           if sq["beta"] > 0 else None)
            out.append(row)
    return out


def stamp(run, root):
    s = run.summary
    p = run.params
    model = s.get("model", param(p, "Model", ""))
    st = {"model": model, "steps": s.get("steps"), "dt_s": s.get("dt_s"),
          "wall_seconds": s.get("wall_seconds"), "wall_seconds_by_part": s.get("wall_seconds_by_part"),
          "peak_memory_mib": s.get("peak_memory_mib"),
          "n_ranks": s.get("n_ranks"), "end_time_s": s.get("end_time_s"),
          "simulated_time_s": s.get("simulated_time_s"), "status": s.get("status"),
          "energy_balance_error": s.get("energy_balance_error")}
    for k in ("finest_block_m", "n_blocks", "n_contacts", "dem_steps", "dt_dem_s", "dt_dem_critical_s",
              "n_fem_dofs", "n_fem_cells", "fem_steps", "dt_fem_s", "dt_fem_critical_s",
              "dem_substeps_per_fem_step", "n_broken_lp_points", "n_broken_lp_points_at_interface"):
        if k in s:
            st[k] = s[k]
    # What the run warned about and noted (check's lines and the run's own): they bound its use.
    st["warnings"] = [w for w in s.get("warnings", []) if isinstance(w, str)]
    if "fem_carried_frequency_hz" in s:  # 5 nodes per S wavelength: coarsest, finest cells
        st["fem_carried_coarsest_hz"], st["fem_carried_finest_hz"] = s["fem_carried_frequency_hz"]
    # What the cavity of blocks adds to the elastic waves (h / 2a, docs/user_guide.md): the worst charge.
    est = [c["cavity_source_error_estimate"] for c in s.get("charges", [])
           if c.get("cavity_source_error_estimate") is not None]
    if est:
        st["cavity_source_error_estimate"] = max(est)
    if "n_fem_dofs" in s:
        st["fem_degree"] = param(p, "Far field/Degree")
        st["fem_mesh"] = param(p, "Far field/Mesh")
        st["fem_maximum_cell_size_m"] = param(p, "Far field/Maximum cell size")
        if model == "coupled":
            lo, hi = param_vector(p, "Blocks/Domain min"), param_vector(p, "Blocks/Domain max")
            sub = param_vector(p, "Blocks/Subdivisions")
            if lo and hi and sub:
                st["fem_finest_cell_m"] = min((b - a) / n for a, b, n in zip(lo, hi, sub))
                st["fem_finest_cell_rule"] = ("the far field's cells at the interface match the "
                                              "DEM's coarse blocks")
    ts = np.diff(run.time)
    st["receiver_interval_s"] = float(ts.mean())
    st["receiver_samples"] = len(run.time)
    st["receiver_sampling_even"] = bool(np.max(np.abs(ts - ts.mean())) <= 1e-6 * ts.mean())
    st["nyquist_hz"] = 0.5 / float(ts.mean())
    st["record_length_s"] = float(run.time[-1] - run.time[0])
    st["verification"] = verification_record(root)
    return st


def compute(run, stds, standards, default_structure, rock_type, root):
    for s in standards:
        if s not in STANDARDS:
            raise ReportError("unknown standard '%s'" % s)
    receivers = receiver_figures(run, stds, standards, default_structure)
    laws, why = attenuation(run, receivers)
    freqs = [x["dominant_frequency_hz"] for x in receivers if x["dominant_frequency_hz"] > 0]
    f_rep = float(np.median(freqs)) if freqs else None
    rep = {
        "report_version": 1,
        "run": {"folder": os.path.basename(os.path.abspath(run.folder)), "scene": run.scene,
                "model": run.summary.get("model"), "status": run.summary.get("status"),
                "end_time_s": run.summary.get("end_time_s"), "n_receivers": len(run.names)},
        "options": {"standards": list(standards), "default_structure": default_structure,
                    "rock_type": rock_type},
        "charges": run.charges,
        "charge_points_m": run.charge_points,
        "Q_kg": run.Q if run.charges else None,
        "Q_rule": Q_RULE,
        "R_rule": R_RULE,
        "receivers": receivers,
        "attenuation": laws,
        "attenuation_missing": why,
        "gb6722_table3": table3(stds, rock_type),
        "representative_frequency_hz": f_rep,
        "representative_frequency_rule": ("median over the receivers of the FFT dominant "
                                          "frequency of each receiver's largest component"),
        "safe_distances": safe_distances(stds, standards, laws, f_rep),
        "energy": run.summary.get("energy"),
        "energy_balance_error": run.summary.get("energy_balance_error"),
        "stamp": stamp(run, root),
        "standards": {s: {"title": stds.tables[s]["title"], "source": stds.tables[s]["source"],
                          "verified": stds.tables[s]["verified"]} for s in standards},
    }
    rep["compliance"] = {}
    for s in standards:
        vs = [x["verdicts"][s] for x in receivers]
        rep["compliance"][s] = {
            "pass": sum(v["verdict"] == "pass" for v in vs),
            "exceeds": sum(v["verdict"] == "exceeds" for v in vs),
            "not_covered": sum(v["verdict"] == "not covered" for v in vs),
            "worst_ratio": max([v["ratio"] for v in vs if v["ratio"] is not None], default=None)}
    return rep
