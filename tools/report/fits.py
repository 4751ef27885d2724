"""Attenuation laws fitted to PPV against distance by least squares in log-log, with 95%
confidence intervals from the regression's standard errors (Student t with n - 2 degrees of
freedom) and R^2 of the log-log fit:
  Sadovsky (GB 6722 13.2.4):      V = K (Q^(1/3)/R)^alpha      ln V = ln K + alpha ln(Q^(1/3)/R)
  square-root scaled distance:    V = K (R/Q^(1/2))^(-beta)    ln V = ln K - beta ln(R/Q^(1/2))
V in m/s, R in m, Q in kg (the maximum charge per delay). Safe distances invert the laws."""
import math

import numpy as np
from scipy import stats


def loglog_regression(x, y, level=0.95):
    """Ordinary least squares y = a + b x. Returns a, b, their standard errors and confidence
    intervals at `level`, R^2 and n. With n = 2 the line is exact and there is no interval."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    n = len(x)
    xm, ym = x.mean(), y.mean()
    sxx = float(np.sum((x - xm) ** 2))
    b = float(np.sum((x - xm) * (y - ym)) / sxx)
    a = float(ym - b * xm)
    resid = y - (a + b * x)
    ssr = float(np.sum(resid ** 2))
    sst = float(np.sum((y - ym) ** 2))
    out = {"n": n, "intercept": a, "slope": b, "r2": 1 - ssr / sst if sst > 0 else 1.0,
           "x_mean": float(xm), "sxx": sxx, "level": level}
    if n > 2:
        s = math.sqrt(ssr / (n - 2))
        tq = float(stats.t.ppf(0.5 + level / 2, n - 2))
        se_b = s / math.sqrt(sxx)
        se_a = s * math.sqrt(1.0 / n + xm * xm / sxx)
        out.update(residual_std=s, t_quantile=tq, se_slope=se_b, se_intercept=se_a,
                   slope_ci=[b - tq * se_b, b + tq * se_b],
                   intercept_ci=[a - tq * se_a, a + tq * se_a])
    else:
        out.update(residual_std=0.0, t_quantile=None, se_slope=None, se_intercept=None,
                   slope_ci=None, intercept_ci=None)
    return out


def mean_band(reg, x):
    """The confidence band of the fitted mean ln V at x (for plots): (lower, upper)."""
    y = reg["intercept"] + reg["slope"] * np.asarray(x)
    if reg["t_quantile"] is None:
        return y, y
    h = reg["t_quantile"] * reg["residual_std"] * np.sqrt(1.0 / reg["n"] +
                                                          (np.asarray(x) - reg["x_mean"]) ** 2 / reg["sxx"])
    return y - h, y + h


def fit_sadovsky(R, V, Q):
    """K (m/s) and alpha of V = K (Q^(1/3)/R)^alpha."""
    reg = loglog_regression(np.log(Q ** (1 / 3) / np.asarray(R)), np.log(V))
    out = {"law": "sadovsky", "K_m_s": math.exp(reg["intercept"]), "alpha": reg["slope"],
           "K_ci_m_s": [math.exp(c) for c in reg["intercept_ci"]] if reg["intercept_ci"] else None,
           "alpha_ci": reg["slope_ci"], "r2": reg["r2"], "n": reg["n"], "regression": reg}
    return out


def fit_square_root(R, V, Q):
    """K (m/s) and beta of V = K (R/Q^(1/2))^(-beta)."""
    reg = loglog_regression(np.log(np.asarray(R) / Q ** 0.5), np.log(V))
    ci = reg["slope_ci"]
    out = {"law": "square_root", "K_m_s": math.exp(reg["intercept"]), "beta": -reg["slope"],
           "K_ci_m_s": [math.exp(c) for c in reg["intercept_ci"]] if reg["intercept_ci"] else None,
           "beta_ci": [-ci[1], -ci[0]] if ci else None, "r2": reg["r2"], "n": reg["n"],
           "regression": reg}
    return out


def safe_distance_sadovsky(K, alpha, Q, v_limit):
    """R = Q^(1/3) (K/V)^(1/alpha), m."""
    return Q ** (1 / 3) * (K / v_limit) ** (1 / alpha)


def safe_distance_square_root(K, beta, Q, v_limit):
    """R = Q^(1/2) (K/V)^(1/beta), m."""
    return Q ** 0.5 * (K / v_limit) ** (1 / beta)
