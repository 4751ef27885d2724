"""Per-receiver figures from a velocity record v (T x 3, m/s) sampled at times t (T, s): PPV per
component and of the vector sum, the dominant frequency (FFT and peak half-cycle zero crossing),
peak displacement (integrated, drift removed) and peak acceleration (differentiated).
The methods, and what each figure means, are in docs/report.md section 'Per receiver'."""
import math

import numpy as np
from scipy.integrate import cumulative_trapezoid


def padded_length(m):
    n = 1
    while n < 4 * m:
        n <<= 1
    return n


def spectrum(signal, dt):
    """(frequencies Hz, |FFT|) of the Hann-windowed signal zero-padded to the power of two at or
    above 4x its length: the spectrum receivers.csv's dominant frequency is taken from."""
    m = len(signal)
    n = padded_length(m)
    i = np.arange(m)
    w = 0.5 * (1 - np.cos(2 * np.pi * i / (m - 1)))
    a = np.abs(np.fft.rfft(w * signal, n))
    return np.arange(len(a)) / (n * dt), a


def dominant_frequency_fft(signal, dt):
    """Frequency of the spectrum's peak, zero frequency excluded (the same rule as the run's
    receivers.csv: the first of equal maxima, bins 1 .. n/2-1); 0 for a silent record."""
    if len(signal) < 4 or not dt > 0 or not np.any(signal):
        return 0.0
    f, a = spectrum(signal, dt)
    n = padded_length(len(signal))
    k = 1 + int(np.argmax(a[1:n // 2]))
    return float(f[k])


def _crossing(t, s, j, k):
    """Time where the straight line between samples j and k of s crosses zero."""
    if s[j] == s[k]:
        return float(t[j])
    return float(t[j] + (t[k] - t[j]) * s[j] / (s[j] - s[k]))


def zero_crossing_frequency(t, s):
    """1 / (2 x the duration of the half cycle that holds the peak |s|), the zero crossings on
    either side found by linear interpolation (ISRM suggested method, Dowding 1992). NaN when the
    record does not cross zero on both sides of its peak (a step, or a record cut short)."""
    if not np.any(s):
        return math.nan
    i = int(np.argmax(np.abs(s)))
    sign = s[i]
    left = np.nonzero(s[:i] * sign <= 0)[0]
    right = np.nonzero(s[i + 1:] * sign <= 0)[0]
    if len(left) == 0 or len(right) == 0:
        return math.nan
    j = int(left[-1])
    k = i + 1 + int(right[0])
    t1 = _crossing(t, s, j, j + 1)
    t2 = _crossing(t, s, k - 1, k)
    return 1.0 / (2.0 * (t2 - t1)) if t2 > t1 else math.nan


def displacement(t, v):
    """Displacement (T x 3, m) and the removed drift velocity (3, m/s). The velocity is integrated
    by the trapezoidal rule from u = 0 at the first sample (a run starts at rest). Then the straight
    line through the origin that best fits u in least squares, c (t - t0), is subtracted: this takes
    out a constant velocity offset (the drift of a record cut before the ground is at rest, or a
    permanent set growing through the record) and keeps u = 0 at the start."""
    u = cumulative_trapezoid(v, t, axis=0, initial=0.0)
    s = t - t[0]
    ss = float(np.dot(s, s))
    c = (s @ u) / ss if ss > 0 else np.zeros(v.shape[1])
    return u - np.outer(s, c), c, u


def acceleration(t, v):
    """Acceleration (T x 3, m/s^2): second-order central differences (one-sided at the ends)."""
    if len(t) < 3:
        return np.zeros_like(v)
    return np.gradient(v, t, axis=0, edge_order=2)


def analyse(t, v):
    """Every figure of one receiver, as a dict of plain floats (SI units)."""
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    speed = np.linalg.norm(v, axis=1)
    u, drift, u_raw = displacement(t, v)
    a = acceleration(t, v)
    out = {
        "ppv_m_s": [float(np.max(np.abs(v[:, c]))) for c in range(3)],
        "ppv_vector_m_s": float(np.max(speed)),
        "time_of_ppv_s": float(t[int(np.argmax(speed))]),
        "frequency_fft_hz": [dominant_frequency_fft(v[:, c], dt) for c in range(3)],
        "frequency_zero_crossing_hz": [zero_crossing_frequency(t, v[:, c]) for c in range(3)],
        "peak_displacement_m": [float(np.max(np.abs(u[:, c]))) for c in range(3)],
        "peak_displacement_vector_m": float(np.max(np.linalg.norm(u, axis=1))),
        "peak_displacement_raw_m": [float(np.max(np.abs(u_raw[:, c]))) for c in range(3)],
        "end_displacement_raw_m": [float(u_raw[-1, c]) for c in range(3)],
        "removed_drift_velocity_m_s": [float(x) for x in drift],
        "peak_acceleration_m_s2": [float(np.max(np.abs(a[:, c]))) for c in range(3)],
        "peak_acceleration_vector_m_s2": float(np.max(np.linalg.norm(a, axis=1))),
    }
    c = int(np.argmax(out["ppv_m_s"]))
    out["max_component"] = "xyz"[c]
    out["ppv_max_component_m_s"] = out["ppv_m_s"][c]
    out["dominant_frequency_hz"] = out["frequency_fft_hz"][c]
    out["dominant_frequency_zero_crossing_hz"] = out["frequency_zero_crossing_hz"][c]
    # A spectrum peak below two cycles per record is the record's drift or a step, not an
    # oscillation: flagged in the report (the verdict still uses it, which is conservative).
    T = float(t[-1] - t[0])
    out["record_limited_frequency"] = bool(0 < out["dominant_frequency_hz"] < 2.0 / T) if T > 0 else False
    return out
