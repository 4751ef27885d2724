"""The report as one self-contained HTML document: figures embedded as base64 PNG, styles inline,
no script and no external link. Every number in a table cell carries its exact value in SI units
in data-value (Python's shortest round-trip repr) and its display scale in data-scale, so a
script (and the tests) can check the text against the run's files."""
import base64
import datetime
import html
import math

from . import figures

CSS = """
@page { size: A4; margin: 14mm 12mm; }
body { font-family: "DejaVu Sans", Arial, sans-serif; font-size: 10pt; color: #111; margin: 18px;
       max-width: 1100px; }
h1 { font-size: 17pt; margin: 0 0 4px 0; }
h2 { font-size: 13pt; margin: 22px 0 6px 0; border-bottom: 2px solid #345; padding-bottom: 2px;
     break-after: avoid; }
h3 { font-size: 11pt; margin: 14px 0 4px 0; break-after: avoid; }
p, li { line-height: 1.35; }
table { border-collapse: collapse; margin: 6px 0 10px 0; font-size: 8.5pt; }
th, td { border: 1px solid #999; padding: 2px 5px; }
th { background: #dde4ec; text-align: center; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr { break-inside: avoid; }
.pass { background: #d6f0d6; font-weight: bold; }
.exceeds { background: #f6c9c9; font-weight: bold; }
.nc { color: #666; }
tr.best td { background: #d6f0d6; font-weight: bold; }
.box { border: 1px solid #345; background: #f3f6f9; padding: 6px 10px; margin: 8px 0; }
.warn { border: 1px solid #a33; background: #fbeaea; padding: 6px 10px; margin: 8px 0; }
.small { font-size: 8.5pt; color: #333; }
figure { margin: 6px 0 12px 0; break-inside: avoid; }
figure img { max-width: 100%; }
figcaption { font-size: 8.5pt; color: #333; }
"""
NAMES = {"gb6722": "GB 6722-2014", "usbm": "USBM RI 8507 / OSM", "din4150": "DIN 4150-3"}
DASH = "&mdash;"


def esc(x):
    return html.escape(str(x), quote=True)


def g(x, digits=4):
    """x with `digits` significant digits, or a dash."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return DASH
    return "%.*g" % (digits, x)


def num(value, scale=1.0, key="", digits=4, mark=""):
    """A numeric cell: shows value * scale to `digits` significant digits (a mark, if any, in a
    <sup> of its own after the number)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '<td class="num" data-key="%s">%s</td>' % (esc(key), DASH)
    return ('<td class="num" data-key="%s" data-value="%r" data-scale="%r">%s%s</td>' %
            (esc(key), float(value), float(scale), g(value * scale, digits),
             "<sup>%s</sup>" % mark if mark else ""))


def img(png, alt, caption):
    b64 = base64.b64encode(png).decode()
    return ('<figure><img alt="%s" src="data:image/png;base64,%s"><figcaption>%s</figcaption>'
            '</figure>' % (esc(alt), b64, caption))


def table(head, rows, ident=""):
    out = ['<table%s>' % (' id="%s"' % ident if ident else ""), "<thead><tr>"]
    out += ["<th>%s</th>" % h for h in head]
    out.append("</tr></thead><tbody>")
    out += rows
    out.append("</tbody></table>")
    return "\n".join(out)


def verdict_cell(v, key):
    if v["verdict"] == "not covered":
        return '<td class="nc" data-key="%s" data-verdict="not covered">not covered</td>' % esc(key)
    cls = "pass" if v["verdict"] == "pass" else "exceeds"
    extra = ""
    if v.get("within_range"):
        extra = " (within range)"
    return '<td class="%s" data-key="%s" data-verdict="%s">%s%s</td>' % (
        cls, esc(key), v["verdict"], v["verdict"], extra)


def delay_section(add, d, png):
    """The delay design of `./blastfield delays` (its delays.json), when the report is made on
    its output folder: the patterns compared, the one named best, the superposition's check."""
    add("<h3>Delay design by superposition</h3>")
    add("<p>This report is on the blast as designed; <code>blastfield delays</code> also ran each "
        "hole alone and combined the hole runs for every pattern below, v(t) = sum of v_h(t - "
        "(p_h - d_h)) (docs/report.md, Delay design). Judged at <b>%s</b> by the %s. "
        "<b>Lowest PPV: %s</b> (%s mm/s).</p>" % (esc(d["judged_at"]), esc(d["criterion"]),
                                                 esc(d["best_pattern"]), g(1e3 * d["best_ppv_m_s"])))
    holes = [h["name"] for h in d["holes"]]
    mc = any("monte_carlo" in r for r in d["patterns"])
    head = ["pattern"] + ["%s (ms)" % esc(h) for h in holes] + ["PPV at structure (mm/s)"]
    if mc:
        head += ["scatter mean (mm/s)", "std (mm/s)", "95% (mm/s)"]
    rows = []
    for r in d["patterns"][:60]:
        cells = "<td>%s</td>" % esc(r["pattern"]) + "".join(
            num(r["delays_ms"][h], key="delay_ms") for h in holes)
        cells += num(r["ppv_at_structure_m_s"], 1e3, key="ppv_at_structure")
        if mc:
            m = r["monte_carlo"]
            cells += "".join(num(m[k], 1e3, key=k) for k in ("mean_m_s", "std_m_s", "p95_m_s"))
        style = ' class="best"' if r["pattern"] == d["best_pattern"] else ""
        rows.append("<tr%s>%s</tr>" % (style, cells))
    add(table(head, rows, "delay_patterns"))
    c = d["superposition_check"]
    rows = ["<tr><td>%s</td>%s%s%s</tr>" % (esc(n), num(a, 1e3, key="ppv_design_run"),
                                           num(b, 1e3, key="ppv_superposed"),
                                           num(x, 100, key="difference_percent", digits=3))
            for n, a, b, x in zip(c["receivers"], c["ppv_design_run_m_s"], c["ppv_superposed_m_s"],
                                  c["relative_difference"])]
    add("<p>The superposition's own check on this scene: the design pattern's sum against the "
        "run of the design (largest difference %s%%). Breakage reach per hole (its own run): %s.%s</p>"
        % (g(100 * c["max_relative_difference"], 3),
           esc(", ".join("%s %s m" % (k, g(v, 3)) for k, v in d["breakage_reach_m"].items())),
           (" <b>Overlapping breakage zones: %s: superposition does not hold there.</b>" %
            esc("; ".join(" and ".join(o["holes"]) for o in d["overlapping_breakage_zones"])))
           if d["overlapping_breakage_zones"] else " The zones do not overlap."))
    add(table(["receiver", "design run PPV (mm/s)", "sum of hole runs (mm/s)", "difference (%)"],
              rows, "superposition_check"))
    if png:
        add(img(png, "delay patterns", "Figure 1a. PPV at %s for the delay patterns."
                % esc(d["judged_at"])))


def render(rep, run, stds):
    s = rep["run"]
    parts = ['<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">',
             "<title>Blast vibration report: %s</title><style>%s</style></head><body>" %
             (esc(s["scene"]), CSS)]
    add = parts.append
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    add("<h1>Blast vibration report: %s</h1>" % esc(s["scene"]))
    add('<p class="small">Run folder <b>%s</b>, model <b>%s</b>, status <b>%s</b>; report made %s '
        "by <code>blastfield report</code>. Every figure below is computed from the run's "
        "receivers.h5 and summary.json; report.json beside this file holds them all.</p>" %
        (esc(s["folder"]), esc(s["model"]), esc(s["status"]), now))
    if s["status"] != "completed":
        add('<div class="warn">The run did not complete (status <b>%s</b>): its results are not '
            "valid and this report is for diagnosis only.</div>" % esc(s["status"]))
    # Summary box.
    recs = rep["receivers"]
    top = max(recs, key=lambda r: r["ppv_vector_m_s"])
    lines = ["<b>%d receivers</b>; largest PPV %s mm/s (vector sum) at <b>%s</b>." %
             (len(recs), g(top["ppv_vector_m_s"] * 1e3), esc(top["name"]))]
    for std, c in rep["compliance"].items():
        lines.append("%s: <b>%d pass</b>, <b>%d exceed</b> the limit, %d not covered%s." %
                     (NAMES[std], c["pass"], c["exceeds"], c["not_covered"],
                      "; largest PPV / limit %s" % g(c["worst_ratio"], 3) if c["worst_ratio"] is not None else ""))
    lines.append("Receivers without a structure type in the stations file are taken as "
                 "<b>%s</b> (<code>--structure</code>)." % esc(rep["options"]["default_structure"]))
    add('<div class="box">%s</div>' % "<br>".join(lines))
    said = rep["stamp"].get("warnings", [])
    warned = [w for w in said if w.startswith("warning")]
    if said:
        # The run's own warnings and notes (summary.json `warnings`): what limits these figures.
        add('<div class="%s">What the run %s (its log and summary.json):<ul>%s</ul></div>' %
            ("warn" if warned else "box small", "warned about" if warned else "noted",
             "".join("<li>%s</li>" % esc(w) for w in said)))
    unverified = [NAMES[k] for k, v in rep["standards"].items() if not v["verified"]]
    if unverified:
        add('<div class="warn small">The limit values of %s are taken from the project\'s reference '
            "notes, where they are marked as quoted from memory: verify them against the standard "
            "before this report is used for compliance (docs/report.md).</div>" % ", ".join(unverified))

    # 1. Receivers.
    add("<h2>1. Receivers</h2>")
    add('<p class="small">PPV: the largest |v| of each component and of the vector sum over the '
        "record. Frequency: FFT = peak of the Hann-windowed, zero-padded spectrum of the largest "
        "component (as receivers.csv); ZC = 1/(2 x duration of that component's half cycle holding "
        "its peak). Displacement: the velocity integrated (trapezoidal, from rest) with the "
        "best-fitting drift c (t - t0) removed; acceleration: central differences of the velocity. "
        "Peak displacement and acceleration are of the vector sum. Values are shown to 4 "
        "significant digits.</p>")
    have_r = run.distance is not None
    head = ["receiver", "structure", "x (m)", "y (m)", "z (m)"]
    if have_r:
        head += ["R (m)", "R/Q<sup>1/3</sup>"]
    head += ["PPV x (mm/s)", "PPV y (mm/s)", "PPV z (mm/s)", "PPV vector (mm/s)", "largest",
             "f FFT (Hz)", "f ZC (Hz)", "peak displ. (mm)", "peak accel. (m/s&sup2;)"]
    rows = []
    for r in recs:
        cells = ["<td>%s</td>" % esc(r["name"]),
                 '<td title="%s">%s%s</td>' % (esc(r["structure_from"]), esc(r["structure"]),
                                               "*" if r["structure_from"] != "stations file" else "")]
        cells += [num(r["position_m"][k], key="xyz"[k] + "_m") for k in range(3)]
        if have_r:
            cells += [num(r["distance_m"], key="distance_m"),
                      num(r["scaled_distance_cube_root_m_kg13"], key="scaled_distance_cube_root_m_kg13")]
        cells += [num(r["ppv_m_s"][k], 1e3, "ppv_%s_m_s" % "xyz"[k]) for k in range(3)]
        cells += [num(r["ppv_vector_m_s"], 1e3, "ppv_vector_m_s"), "<td>%s</td>" % r["max_component"],
                  num(r["dominant_frequency_hz"], key="dominant_frequency_hz",
                      mark="&dagger;" if r["record_limited_frequency"] else ""),
                  num(r["dominant_frequency_zero_crossing_hz"], key="dominant_frequency_zero_crossing_hz"),
                  num(r["peak_displacement_vector_m"], 1e3, "peak_displacement_vector_m"),
                  num(r["peak_acceleration_vector_m_s2"], key="peak_acceleration_vector_m_s2")]
        rows.append('<tr data-receiver="%s">%s</tr>' % (esc(r["name"]), "".join(cells)))
    add(table(head, rows, "receivers"))
    add('<p class="small">* structure type not given in the stations file: the <code>--structure</code> '
        "default.%s</p>" % (" &dagger; spectrum peak below two cycles per record (%s Hz): the record's "
                            "drift or a step, not an oscillation; the zero-crossing frequency is the "
                            "better guide, the verdicts still use the FFT value (a lower frequency "
                            "has the lower limit)." % g(2.0 / rep["stamp"]["record_length_s"])
                            if any(r["record_limited_frequency"] for r in recs) else ""))

    # 2. Compliance.
    add("<h2>2. Compliance with vibration limits</h2>")
    add('<p class="small">Each component\'s PPV is checked against the limit at its own FFT dominant '
        "frequency; the table shows the governing component (the largest PPV / limit). A receiver "
        "passes when every component is at or below its limit (PPV = limit passes). GB 6722 gives a "
        "range per frequency band: the limit is its lower bound (conservative), the upper bound is "
        "shown beside it; 'exceeds (within range)' means above the lower but not the upper bound. "
        "Receivers are treated as foundation measurements.</p>")
    stds_used = rep["options"]["standards"]
    for sd in stds_used:
        add("<h3>%s</h3>" % NAMES[sd])
        head = ["receiver", "structure", "category", "governing comp.", "f (Hz)"] + \
            (["band", "limit = lower bound (mm/s)", "upper bound (mm/s)"] if sd == "gb6722" else ["limit (mm/s)"]) + \
            ["PPV of comp. (mm/s)", "PPV / limit", "verdict"]
        rows = []
        for r in recs:
            v = r["verdicts"][sd]
            cells = ["<td>%s</td>" % esc(r["name"]), "<td>%s</td>" % esc(r["structure"]),
                     '<td class="small">%s</td>' % (esc(stds.category_name(sd, v["category"]))
                                                    if v["category"] else DASH),
                     "<td>%s</td>" % (v["component"] or DASH),
                     num(v["frequency_hz"], key="frequency_hz")]
            if sd == "gb6722":
                cells.append("<td>%s</td>" % (esc(v["band"]) or DASH))
            cells.append(num(v["limit_m_s"], 1e3, "limit_m_s"))
            if sd == "gb6722":
                cells.append(num(v["upper_m_s"], 1e3, "upper_m_s"))
            comp_ppv = r["ppv_m_s"]["xyz".index(v["component"])] if v["component"] else None
            cells.append(num(comp_ppv, 1e3, "ppv_component_m_s"))
            cells.append(num(v["ratio"], key="ratio", digits=3))
            cells.append(verdict_cell(v, "verdict"))
            rows.append('<tr data-receiver="%s">%s</tr>' % (esc(r["name"]), "".join(cells)))
        add(table(head, rows, "compliance_" + sd))

    # 3. Scene and charges.
    add("<h2>3. Scene and charges</h2>")
    p = run.params
    rock = p.get("Rock", {})
    def pv(sec, key):
        return rock.get(key, {}).get("value", "") if sec == "Rock" else ""
    add("<p>Scene <b>%s</b>, model <b>%s</b> (dem: block DEM only; fem: far field only; coupled: "
        "DEM box inside the far field), end time %s s. Rock: density %s kg/m&sup3;, Young's "
        "modulus %s Pa, Poisson's ratio %s, tensile strength %s Pa.</p>" %
        (esc(s["scene"]), esc(s["model"]), g(s["end_time_s"], 6), esc(pv("Rock", "Density")),
         esc(pv("Rock", "Young's modulus")), esc(pv("Rock", "Poisson's ratio")),
         esc(pv("Rock", "Tensile strength"))))
    if rep["charges"]:
        rows = []
        # older runs: the shape and the column's end from the parameters
        shape0 = p.get("Charge", {}).get("Shape", {}).get("value", "")
        end0 = p.get("Charge", {}).get("End", {}).get("value", "") if shape0 == "column" else ""
        for k, c in enumerate(rep["charges"]):
            q = c["position_m"]
            shape = c.get("shape", shape0)
            end = ", ".join("%g" % x for x in c["end_m"]) if "end_m" in c else end0
            fires = c.get("fires", True)
            rows.append("<tr><td>%s</td>%s%s%s%s%s<td>%s</td>%s</tr>" % (
                esc(c.get("name", str(k + 1))), num(q[0], key="x_m"), num(q[1], key="y_m"),
                num(q[2], key="z_m"), num(c["mass_kg"], key="mass_kg", digits=6),
                num(c.get("fire_time_s"), key="fire_time_s") if fires else "<td>does not fire</td>",
                esc(shape) + (" from the primer here to (%s) m" % esc(end) if end else ""),
                num(c.get("cavity_volume_m3"), key="cavity_volume_m3")))
        add(table(["charge", "x (m)", "y (m)", "z (m)", "mass (kg)", "fire time (s)", "shape",
                   "cavity volume (m&sup3;)"], rows, "charges"))
        delays = run.summary.get("charge_per_delay", [])
        if len(delays) > 1:
            rows = ["<tr>%s%s<td>%s</td></tr>" % (num(1e3 * d["fire_time_s"], key="delay_ms"),
                                                  num(d["mass_kg"], key="mass_kg", digits=6),
                                                  esc(" ".join(d["charges"]))) for d in delays]
            add(table(["delay (ms)", "charge (kg)", "charges"], rows, "charge_per_delay"))
        add("<p>%s: <b>Q = %s kg</b>. %s.</p>" % (esc(rep["Q_rule"]), g(rep["Q_kg"], 6), esc(rep["R_rule"])))
    else:
        add("<p>The run has no charge: no distances, scaled distances or attenuation laws.</p>")
    add(img(figures.plan_view(run), "plan view", "Figure 1. Plan view of the charges and receivers."))
    surface = figures.read_surface_ppv(run.folder)
    if surface is not None:
        add(img(figures.surface_ppv_map(run, surface), "surface PPV map",
                "Figure 1b. Surface PPV map: the largest speed of each DEM top-surface block's top "
                "face centre during the run (surface.csv, ppv_m_s); %d blocks, largest %s mm/s."
                % (len(surface[2]), g(1e3 * surface[2].max()))))
    if rep.get("delays"):
        delay_section(add, rep["delays"], rep.get("delays_png"))

    # 4. Attenuation.
    add("<h2>4. Attenuation laws</h2>")
    laws = rep["attenuation"]
    if laws is None:
        add("<p>No attenuation law: %s.</p>" % esc(rep["attenuation_missing"]))
    else:
        sad, sq = laws["sadovsky"], laws["square_root"]
        add("<p>Fitted by least squares to ln(PPV) of the vector sum against ln(scaled distance) "
            "over %d receivers, Q = %s kg. Intervals: 95%% confidence from the regression's "
            "standard errors (Student t, n - 2 = %d degrees of freedom); K's interval is that of "
            "ln K, exponentiated. R&sup2; of the log-log fit. With one charge mass Q in the run "
            "both laws are the same straight line in ln R: &beta; = &alpha; and only K differs; "
            "they predict differently for other charges.</p>" % (sad["n"], g(laws["Q_kg"], 6), sad["n"] - 2))
        def ci(c, scale=1.0, d=4):
            return "%s &ndash; %s" % (g(c[0] * scale, d), g(c[1] * scale, d)) if c else "(n = 2: none)"
        rows = ['<tr><td>Sadovsky V = K (Q<sup>1/3</sup>/R)<sup>&alpha;</sup></td>%s<td>%s</td>%s'
                "<td>%s</td>%s%s</tr>" % (num(sad["K_m_s"], 100, "sadovsky_K_m_s"), ci(sad["K_ci_m_s"], 100),
                                          num(sad["alpha"], key="sadovsky_alpha"), ci(sad["alpha_ci"]),
                                          num(sad["r2"], key="sadovsky_r2"), "<td>%d</td>" % sad["n"]),
                '<tr><td>square root V = K (R/Q<sup>1/2</sup>)<sup>-&beta;</sup></td>%s<td>%s</td>%s'
                "<td>%s</td>%s%s</tr>" % (num(sq["K_m_s"], 100, "square_root_K_m_s"), ci(sq["K_ci_m_s"], 100),
                                          num(sq["beta"], key="square_root_beta"), ci(sq["beta_ci"]),
                                          num(sq["r2"], key="square_root_r2"), "<td>%d</td>" % sq["n"])]
        add(table(["law", "K (cm/s)", "K 95% interval (cm/s)", "exponent (&alpha; or &beta;)",
                   "exponent 95% interval", "R&sup2;", "n"], rows, "fits"))
        rows = []
        for t3 in rep["gb6722_table3"]:
            inside = (t3["K"][0] <= sad["K_cm_s"] <= t3["K"][1], t3["alpha"][0] <= sad["alpha"] <= t3["alpha"][1])
            rows.append("<tr><td>%s</td><td>%g &ndash; %g</td><td>%s</td><td>%g &ndash; %g</td><td>%s</td></tr>" %
                        (esc(t3["name"]), t3["K"][0], t3["K"][1], "inside" if inside[0] else "outside",
                         t3["alpha"][0], t3["alpha"][1], "inside" if inside[1] else "outside"))
        add("<h3>The fitted Sadovsky K = %s cm/s and &alpha; = %s beside GB 6722 Table 3</h3>" %
            (g(sad["K_cm_s"]), g(sad["alpha"])))
        add(table(["rock (GB 6722 Table 3)", "K (cm/s)", "fitted K", "&alpha;", "fitted &alpha;"], rows, "table3"))
        limits = []
        kind = rep["options"]["default_structure"]
        f_rep = rep["representative_frequency_hz"]
        for sd in stds_used:
            cat = stds.category(sd, kind)
            if cat and f_rep:
                lim, _ = stds.limit(sd, cat, f_rep)
                limits.append(("%s limit, %s, at %.3g Hz: %.4g mm/s" % (NAMES[sd], kind, f_rep, lim * 1e3), lim))
        add(img(figures.attenuation(rep, "sadovsky", limits), "PPV against cube-root scaled distance",
                "Figure 2. Vector-sum PPV against R/Q<sup>1/3</sup>: the fitted Sadovsky law, the 95% "
                "confidence band of its mean, GB 6722 Table 3's range for each rock type shown, and the "
                "limits of the default structure type at the representative frequency."))
        add(img(figures.attenuation(rep, "square_root", limits), "PPV against square-root scaled distance",
                "Figure 3. The same against R/Q<sup>1/2</sup> with the square-root scaled-distance law."))
        add("<h3>Safe distances</h3>")
        add("<p>R = Q<sup>1/3</sup> (K/V<sub>limit</sub>)<sup>1/&alpha;</sup> (Sadovsky) and R = "
            "Q<sup>1/2</sup> (K/V<sub>limit</sub>)<sup>1/&beta;</sup> (square root) with the fitted K, "
            "&alpha;, &beta; and Q = %s kg, V<sub>limit</sub> at the representative frequency %s Hz "
            "(%s). The fit is to the vector sum, which is at least every component: the distances "
            "are on the safe side of the component limits.</p>" %
            (g(laws["Q_kg"], 6), g(f_rep), esc(rep["representative_frequency_rule"])))
        rows = []
        for row in rep["safe_distances"]:
            if row["category"] is None:
                continue
            rows.append("<tr><td>%s</td><td>%s</td><td class=\"small\">%s</td>%s%s%s</tr>" % (
                esc(row["structure"]), NAMES[row["standard"]], esc(stds.category_name(row["standard"], row["category"])),
                num(row["limit_m_s"], 1e3, "limit_m_s"), num(row["R_sadovsky_m"], key="R_sadovsky_m"),
                num(row["R_square_root_m"], key="R_square_root_m")))
        add(table(["structure", "standard", "category", "limit (mm/s)", "R Sadovsky (m)", "R square root (m)"],
                  rows, "safe_distances"))

    # 5. Waveforms.
    add("<h2>5. Waveforms and spectra</h2>")
    per = 5
    for k in range(0, len(recs), per):
        last = min(k + per, len(recs))
        add(img(figures.waveforms(run, recs, k, last), "waveforms",
                "Figure %d. Velocity components (x blue, y orange, z green) and their amplitude "
                "spectra; the dotted line is the FFT dominant frequency of the largest component."
                % (4 + k // per)))

    # 6. Energy.
    add("<h2>6. Energy ledger</h2>")
    e = rep["energy"]
    if run.energy is not None:
        add(img(figures.energy(run.energy), "energy ledger",
                "Energy ledger over time and its balance error (docs/user_guide.md, energy.csv)."))
    else:
        add("<p>energy.csv is missing or unreadable: no ledger plot.</p>")
    if e:
        rows = ["<tr><td>%s</td>%s</tr>" % (esc(k), num(v, key=k, digits=6)) for k, v in e.items()]
        add(table(["last ledger row (summary.json energy)", "value (J; time in s)"], rows, "energy"))
    add("<p>Largest relative balance error of the run: <b>%s</b>.</p>" % g(rep["energy_balance_error"], 3))

    # 7. Stamp.
    add("<h2>7. Accuracy and cost</h2>")
    st = rep["stamp"]
    rows = []
    def row(label, value, key, digits=4, unit=""):
        rows.append("<tr><td>%s</td>%s<td>%s</td></tr>" % (label, num(value, key=key, digits=digits), unit))
    if "finest_block_m" in st:
        row("finest DEM block", st["finest_block_m"], "finest_block_m", unit="m")
        row("DEM blocks", st.get("n_blocks"), "n_blocks", 8)
        row("DEM time step", st.get("dt_dem_s"), "dt_dem_s", unit="s")
        row("DEM critical step", st.get("dt_dem_critical_s"), "dt_dem_critical_s", unit="s")
    if "cavity_source_error_estimate" in st:
        rows.append("<tr><td>charge cavity of blocks: its elastic waves above those of the sphere of "
                    "its volume (h / 2a, h its wall blocks; the worst charge)</td>%s<td>%%</td></tr>" %
                    num(st["cavity_source_error_estimate"], 100.0, "cavity_source_error_estimate", 2))
    if "n_fem_dofs" in st:
        rows.append("<tr><td>far-field elements</td><td>Q%s, %s mesh</td><td></td></tr>" %
                    (esc(st.get("fem_degree")), esc(st.get("fem_mesh"))))
        if "fem_finest_cell_m" in st:
            row("finest far-field cell (%s)" % esc(st["fem_finest_cell_rule"]), st["fem_finest_cell_m"],
                "fem_finest_cell_m", unit="m")
        rows.append("<tr><td>largest far-field cell (Maximum cell size)</td><td class=\"num\">%s</td><td>m</td></tr>" %
                    esc(st.get("fem_maximum_cell_size_m")))
        row("far-field cells", st.get("n_fem_cells"), "n_fem_cells", 9)
        row("far-field DoFs", st.get("n_fem_dofs"), "n_fem_dofs", 9)
        row("far-field time step", st.get("dt_fem_s"), "dt_fem_s", unit="s")
        row("far-field critical step", st.get("dt_fem_critical_s"), "dt_fem_critical_s", unit="s")
        if "fem_carried_coarsest_hz" in st:
            row("far field carries (5 nodes per S wavelength), coarsest cells",
                st["fem_carried_coarsest_hz"], "fem_carried_coarsest_hz", 3, unit="Hz")
            row("&nbsp;&nbsp;finest cells", st["fem_carried_finest_hz"], "fem_carried_finest_hz", 3, unit="Hz")
    row("time steps (summary.json steps)", st.get("steps"), "steps", 9)
    row("time step dt (summary.json dt_s)", st.get("dt_s"), "dt_s", unit="s")
    row("receiver sampling interval", st["receiver_interval_s"], "receiver_interval_s", unit="s")
    row("Nyquist frequency of the receivers", st["nyquist_hz"], "nyquist_hz", unit="Hz")
    row("record length", st["record_length_s"], "record_length_s", unit="s")
    row("wall time", st.get("wall_seconds"), "wall_seconds", unit="s")
    for part, v in (st.get("wall_seconds_by_part") or {}).items():
        row("&nbsp;&nbsp;of which %s" % esc(part), v, "wall_" + part, unit="s")
    if st.get("peak_memory_mib") is not None:
        row("peak memory of a rank", st["peak_memory_mib"], "peak_memory_mib", 3, unit="MiB")
    row("MPI ranks", st.get("n_ranks"), "n_ranks", 3)
    if "n_broken_lp_points_at_interface" in st:
        row("lp points broken on the joints of the blocks tied to the far field (0: the DEM box "
            "holds the breakage)", st["n_broken_lp_points_at_interface"],
            "n_broken_lp_points_at_interface", 9)
    add(table(["", "value", "unit"], rows, "stamp"))
    ver = st["verification"]
    if ver is None:
        add("<p>Verification cases passed by this build: <b>not recorded</b> (no "
            "build/Testing/Temporary/LastTest.log: run <code>./blastfield test</code>).</p>")
    else:
        lab = ver["labels"]
        vp = [n for n in ver["passed"] if "verification" in lab.get(n, [])]
        vf = [n for n in ver["failed"] if "verification" in lab.get(n, [])]
        nv = sum("verification" in v for v in lab.values())
        add("<p>Verification cases this build passed in its last test run (%s, %s; %d tests in that "
            "run, %d passed, %d failed): <b>%d of the build's %d verification tests passed</b>, "
            "the others were not run then%s%s.</p>" %
            (esc(ver["log"]), esc(ver["date"]), len(ver["passed"]) + len(ver["failed"]),
             len(ver["passed"]), len(ver["failed"]), len(vp), nv,
             (": " + esc(", ".join(vp))) if vp else "",
             ("; <b>failed</b>: " + esc(", ".join(vf))) if vf else ""))
    # 8. Sources.
    add("<h2>8. Standards and sources</h2><ul>")
    for sd in stds_used:
        t = stds.tables[sd]
        add("<li><b>%s</b>: %s. %s</li>" % (NAMES[sd], esc(t["title"]), esc(t["source"])))
    add("<li><b>GB 6722 Table 3</b>: %s</li>" % esc(stds.rock_types["source"]))
    add("</ul>")
    if run.summary.get("model") in ("dem", "coupled"):
        add('<p class="small">The block DEM radiates more along its block axes than along the '
            "diagonals (about 2x at nu = 0.25, docs/theory/dem.md section 13): PPV near the charge "
            "depends on the receiver's direction.</p>")
    add("</body></html>")
    return "\n".join(parts)
