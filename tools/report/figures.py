"""The report's figures, drawn with matplotlib (Agg) and returned as PNG bytes: the plan view of
charges and receivers, waveforms with spectra, PPV against scaled distance with the fitted laws,
and the energy ledger."""
import io

import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from . import analysis, fits  # noqa: E402
from .run_data import param_vector  # noqa: E402

DPI = 110
COLORS = {"x": "tab:blue", "y": "tab:orange", "z": "tab:green"}


def _png(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    plt.close(fig)
    return buf.getvalue()


def _box(ax, lo, hi, **kw):
    if lo and hi:
        ax.plot([lo[0], hi[0], hi[0], lo[0], lo[0]], [lo[1], lo[1], hi[1], hi[1], lo[1]], **kw)


def plan_view(run):
    fig, ax = plt.subplots(figsize=(7.2, 5.2))
    p = run.params
    model = run.summary.get("model", "")
    if model in ("dem", "coupled"):
        _box(ax, param_vector(p, "Blocks/Domain min"), param_vector(p, "Blocks/Domain max"),
             color="0.45", lw=1, ls="--", label="DEM box")
    if model in ("fem", "coupled") and (p.get("Far field", {}).get("Mesh", {}).get("value") == "box"):
        _box(ax, param_vector(p, "Far field/Domain min"), param_vector(p, "Far field/Domain max"),
             color="0.7", lw=1, label="far-field box")
    pos = run.positions
    ax.plot(pos[:, 0], pos[:, 1], "^", color="tab:blue", ms=7, label="receivers")
    for n, q in zip(run.names, pos):
        ax.annotate(n, (q[0], q[1]), fontsize=7, xytext=(4, 4), textcoords="offset points")
    many = len(run.charges) > 12
    for k, c in enumerate(run.charges):
        q = c["position_m"]
        ax.plot(q[0], q[1], "*", color="tab:red", ms=8 if many else 14,
                label="charge" if k == 0 else None)
        if not many:
            label = "%g kg" % c["mass_kg"]
            if "name" in c and len(run.charges) > 1:
                label = "%s %s, %g ms" % (c["name"], label, 1e3 * float(c.get("fire_time_s", 0)))
            ax.annotate(label, (q[0], q[1]), fontsize=8, color="tab:red",
                        xytext=(6, -12), textcoords="offset points")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("plan view (z up; receivers at their x, y)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    return _png(fig)


def read_surface_ppv(folder):
    """The DEM top surface's PPV per block from surface.csv (x0, y0, ppv, block width), or None
    when the run has none (no charge, or a run older than the ppv_m_s column)."""
    import os
    path = os.path.join(folder, "surface.csv")
    if not os.path.isfile(path):
        return None
    try:
        a = np.genfromtxt(path, delimiter=",", names=True, skip_header=1)
        if a.size == 0 or "ppv_m_s" not in a.dtype.names:
            return None
        a = np.atleast_1d(a)
        if not np.all(np.isfinite(a["ppv_m_s"])):
            return None
        return a["x0_m"], a["y0_m"], a["ppv_m_s"], np.sqrt(a["area_m2"])
    except (ValueError, OSError):
        return None


def surface_ppv_map(run, surface):
    """Each top-surface block as a square of its width coloured by its PPV (log scale), with the
    charges and the receivers."""
    from matplotlib.colors import LogNorm
    from matplotlib.patches import Rectangle
    from matplotlib.collections import PatchCollection
    from mpl_toolkits.axes_grid1 import make_axes_locatable
    x, y, ppv, w = surface
    span_x = (x + w / 2).max() - (x - w / 2).min()
    span_y = (y + w / 2).max() - (y - w / 2).min()
    fig, ax = plt.subplots(figsize=(8.0, min(8.0, max(3.0, 7.0 * span_y / span_x + 1.2))))
    mm = np.maximum(1e3 * ppv, 1e-3)
    patches = [Rectangle((a - h / 2, b - h / 2), h, h) for a, b, h in zip(x, y, w)]
    pc = PatchCollection(patches, cmap="inferno_r", norm=LogNorm(vmin=max(mm.min(), mm.max() * 1e-3),
                                                                  vmax=mm.max()))
    pc.set_array(mm)
    ax.add_collection(pc)
    cax = make_axes_locatable(ax).append_axes("right", size="3%", pad=0.1)
    fig.colorbar(pc, cax=cax, label="PPV (mm/s)")
    for k, c in enumerate(run.charges):
        q = c["position_m"]
        ax.plot(q[0], q[1], "*", color="tab:cyan", mec="k", ms=12, label="charge" if k == 0 else None)
    pos = run.positions
    ax.plot(pos[:, 0], pos[:, 1], "^", color="tab:blue", mec="w", ms=7, label="receivers")
    ax.set_xlim((x - w / 2).min(), (x + w / 2).max())
    ax.set_ylim((y - w / 2).min(), (y + w / 2).max())
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("surface PPV map (DEM top surface)")
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    return _png(fig)


def spectrum_range(run, first, last):
    """Upper frequency of the spectra: 3 x the frequency below which 99.9% of the largest
    component's spectral power lies (beyond it the spectrum is flat leakage), at least 3 x the
    dominant frequencies, at most the Nyquist frequency."""
    dt = float(run.time[1] - run.time[0])
    top = 0.0
    for r in range(first, last):
        for c in range(3):
            f, a = analysis.spectrum(run.velocity[r, :, c], dt)
            cum = np.cumsum(a ** 2)
            if cum[-1] > 0:
                top = max(top, f[int(np.searchsorted(cum, 0.999 * cum[-1]))],
                          f[1 + int(np.argmax(a[1:]))])
    return min(3 * top, 0.5 / dt) if top > 0 else 0.5 / dt


def waveforms(run, rows, first, last):
    """Receivers first..last-1: velocity components against time, and their spectra."""
    n = last - first
    fig, axes = plt.subplots(n, 2, figsize=(7.6, 1.75 * n + 0.5), squeeze=False,
                             gridspec_kw={"width_ratios": [1.6, 1]})
    t = run.time
    dt = float(t[1] - t[0])
    fmax = spectrum_range(run, first, last)
    for i, r in enumerate(range(first, last)):
        rec = rows[r]
        aw, asp = axes[i]
        for c, comp in enumerate("xyz"):
            aw.plot(t * 1e3, run.velocity[r, :, c] * 1e3, lw=0.7, color=COLORS[comp], label="v" + comp)
            f, a = analysis.spectrum(run.velocity[r, :, c], dt)
            asp.plot(f[1:], a[1:] * 1e3 * dt, lw=0.7, color=COLORS[comp])
        aw.set_ylabel("%s\nmm/s" % rec["name"], fontsize=8)
        aw.text(0.99, 0.93, "PPV %.4g mm/s" % (rec["ppv_vector_m_s"] * 1e3), transform=aw.transAxes,
                ha="right", va="top", fontsize=7)
        fd = rec["dominant_frequency_hz"]
        if fd > 0:
            asp.axvline(fd, color="k", lw=0.6, ls=":")
            asp.text(0.98, 0.93, "%.4g Hz (%s)" % (fd, rec["max_component"]), transform=asp.transAxes,
                     ha="right", va="top", fontsize=7)
        asp.set_xlim(0, fmax)
        for ax in (aw, asp):
            ax.tick_params(labelsize=7)
            ax.grid(True, alpha=0.3)
        if i == 0:
            aw.legend(ncol=3, fontsize=6, loc="lower right")
            asp.set_title("amplitude spectrum (Hann), mm/s/Hz", fontsize=8)
            aw.set_title("velocity", fontsize=8)
    axes[-1, 0].set_xlabel("time (ms)", fontsize=8)
    axes[-1, 1].set_xlabel("frequency (Hz)", fontsize=8)
    fig.tight_layout(h_pad=0.4)
    return _png(fig)


def attenuation(rep, law, limits):
    """PPV (vector sum) against scaled distance with the fitted law, its 95% band, GB 6722
    Table 3's range (Sadovsky) and the default structure's limits as horizontal lines."""
    laws = rep["attenuation"]
    recs = rep["receivers"]
    Q = laws["Q_kg"]
    if law == "sadovsky":
        key, xlabel = "scaled_distance_cube_root_m_kg13", "scaled distance R / Q$^{1/3}$ (m/kg$^{1/3}$)"
    else:
        key, xlabel = "scaled_distance_square_root_m_kg12", "scaled distance R / Q$^{1/2}$ (m/kg$^{1/2}$)"
    fit = laws[law]
    used = set(fit["receivers"])
    sd = np.array([r[key] for r in recs if r["name"] in used])
    v = np.array([r["ppv_vector_m_s"] for r in recs if r["name"] in used])
    names = [r["name"] for r in recs if r["name"] in used]
    fig, ax = plt.subplots(figsize=(10.5, 4.9))
    lo, hi = sd.min() / 1.3, sd.max() * 1.3
    xs = np.geomspace(lo, hi, 100)
    if law == "sadovsky":
        for row, col in zip(rep["gb6722_table3"], ("0.85", "0.75", "0.65")):
            grid = [K * 0.01 * (1 / xs) ** a for K in row["K"] for a in row["alpha"]]
            ax.fill_between(xs * 1, np.min(grid, axis=0) * 1e3, np.max(grid, axis=0) * 1e3,
                            color=col, alpha=0.35, lw=0,
                            label="GB 6722 Table 3, %s: K %g-%g cm/s, $\\alpha$ %g-%g" %
                            (row["name"], row["K"][0], row["K"][1], row["alpha"][0], row["alpha"][1]))
        X = np.log(1 / xs)
        line = fit["K_m_s"] * (1 / xs) ** fit["alpha"]
        lab = "fit: V = %.4g (Q$^{1/3}$/R)$^{%.4g}$ m/s, R$^2$ = %.4f" % (fit["K_m_s"], fit["alpha"], fit["r2"])
    else:
        X = np.log(xs)
        line = fit["K_m_s"] * xs ** (-fit["beta"])
        lab = "fit: V = %.4g (R/Q$^{1/2}$)$^{-%.4g}$ m/s, R$^2$ = %.4f" % (fit["K_m_s"], fit["beta"], fit["r2"])
    ax.loglog(xs, line * 1e3, "k-", lw=1.2, label=lab)
    b0, b1 = fits.mean_band(fit["regression"], X)
    if fit["regression"]["t_quantile"] is not None:
        ax.fill_between(xs, np.exp(b0) * 1e3, np.exp(b1) * 1e3, color="tab:blue", alpha=0.18, lw=0,
                        label="95% confidence band of the fitted mean")
    ax.loglog(sd, v * 1e3, "o", color="tab:blue", ms=5, label="receivers (vector-sum PPV)")
    for n, x, y in zip(names, sd, v):
        ax.annotate(n, (x, y * 1e3), fontsize=7, xytext=(3, 3), textcoords="offset points")
    styles = ["--", "-.", ":"]
    for (label, value), ls in zip(limits, styles):
        ax.axhline(value * 1e3, color="tab:red", lw=1, ls=ls, label=label)
    ax.set_xlabel(xlabel + ", Q = %g kg" % Q)
    ax.set_ylabel("PPV, mm/s")
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    ax.set_title(("Sadovsky law" if law == "sadovsky" else "square-root scaled distance law"),
                 fontsize=10)
    fig.tight_layout()
    return _png(fig)


LEDGER = [("kinetic_J", "kinetic"), ("elastic_J", "elastic"), ("interface_J", "interface"),
          ("damping_J", "damping"), ("friction_J", "friction"), ("breakage_J", "breakage"),
          ("splitting_J", "splitting"), ("subcycling_J", "subcycling (interface)"),
          ("boundary_J", "boundary (absorbed)"),
          ("external_J", "external work")]


def energy(ledger):
    fig, (ax, ae) = plt.subplots(2, 1, figsize=(9.0, 5.0), sharex=True,
                                 gridspec_kw={"height_ratios": [3, 1]})
    t = ledger["time_s"] * 1e3
    for k, lab in LEDGER:
        if k in ledger and np.any(ledger[k] != 0):
            ax.plot(t, ledger[k], lw=1, label=lab, ls="--" if k == "external_J" else "-")
    ax.set_ylabel("energy (J)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    ax.set_title("energy ledger (energy.csv)", fontsize=10)
    if "balance_error" in ledger:
        ae.semilogy(t, np.maximum(ledger["balance_error"], 1e-17), "k", lw=0.8)
    ae.set_ylabel("balance error", fontsize=8)
    ae.set_xlabel("time (ms)")
    ae.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return _png(fig)
