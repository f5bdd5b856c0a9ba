"""The first-order filters: the band-pass of the backbone's direct band (pure numpy; compiled
step), and the one-pole low-pass of the env's action filter (:func:`low_pass_alpha`).

A high-pass at ``low_hz`` then a low-pass at ``high_hz``, each a first-order filter discretised
at the backbone's rate ``rate_hz`` (backward Euler)::

    h_t = a_h (h_{t-1} + x_t - x_{t-1}),   a_h = tau_h / (tau_h + dt),  tau_h = 1 / (2 pi low_hz)
    y_t = y_{t-1} + a_l (h_t - y_{t-1}),   a_l = dt / (dt + tau_l),     tau_l = 1 / (2 pi high_hz)

Its gain is 0 at DC and close to 1 between the corners (0.97 at the geometric mean of 0.25 and
20 Hz). The first sample after a reset primes the filter: ``x_{-1} = x_0``, output 0, so a
filter started on a constant input never moves.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import checks


def low_pass_alpha(cutoff_hz: float, rate_hz: float) -> float:
    """``alpha`` of the one-pole low-pass ``y_t = y_{t-1} + alpha (x_t - y_{t-1})`` sampled at
    ``rate_hz`` whose gain at ``cutoff_hz`` is exactly ``1 / sqrt(2)`` (-3 dB), Hz both,
    ``0 < cutoff_hz <= rate_hz / 2``.

    With ``w = 2 pi cutoff / rate`` and ``b = 2 - cos w``: ``alpha = 1 - (b - sqrt(b^2 - 1))``,
    the root of ``|alpha / (1 - (1 - alpha) e^{-jw})|^2 = 1/2`` in (0, 1). (The backward-Euler
    form ``dt / (dt + 1 / (2 pi f))`` is -3 dB only for ``f << rate``: -3.9 dB at 4 Hz on 50 Hz.)"""
    rate = checks.positive("rate_hz", rate_hz)
    f = checks.positive("cutoff_hz", cutoff_hz)
    if not (math.isfinite(rate) and f <= rate / 2.0):
        raise ValueError(f"cutoff_hz must be in (0, rate_hz / 2 = {rate / 2:g}], got {cutoff_hz}")
    b = 2.0 - math.cos(2.0 * math.pi * f / rate)
    return 1.0 - (b - math.sqrt(b * b - 1.0))


def band_pass_coefficients(low_hz: float, high_hz: float, rate_hz: float) -> tuple[float, float]:
    """``(a_h, a_l)`` of the band ``[low_hz, high_hz]``, Hz, sampled at ``rate_hz``, Hz.

    ``0 < low_hz < high_hz < rate_hz / 2`` (the low-pass corner below the Nyquist rate), all
    finite; else ``ValueError`` naming the argument."""
    rate = checks.positive("rate_hz", rate_hz)
    low = checks.positive("low_hz", low_hz)
    high = checks.positive("high_hz", high_hz)
    if not math.isfinite(rate):
        raise ValueError(f"rate_hz must be finite, got {rate_hz}")
    if not low < high < rate / 2.0:
        raise ValueError(f"the band must satisfy 0 < low_hz < high_hz < rate_hz / 2, got low_hz={low_hz}, "
                         f"high_hz={high_hz}, rate_hz={rate_hz}")
    dt = 1.0 / rate
    tau_h, tau_l = 1.0 / (2.0 * math.pi * low), 1.0 / (2.0 * math.pi * high)
    return tau_h / (tau_h + dt), dt / (dt + tau_l)


@njit(cache=True, error_model="numpy")
def band_pass_step(x, x_prev, h, y, a_h, a_l):  # pragma: no cover - compiled
    """One sample of the band-pass, elementwise over same-shaped arrays, in place: ``x`` the new
    input; ``x_prev``, ``h`` (high-pass output) and ``y`` (band-pass output) the state, ``y``
    also the result."""
    xf, pf, hf, yf = x.ravel(), x_prev.ravel(), h.ravel(), y.ravel()
    for i in range(xf.shape[0]):
        hf[i] = a_h * (hf[i] + xf[i] - pf[i])
        pf[i] = xf[i]
        yf[i] += a_l * (hf[i] - yf[i])


def band_pass(x: np.ndarray, low_hz: float, high_hz: float, rate_hz: float) -> np.ndarray:
    """The band-pass of a sampled signal ``x`` (k, ...) at ``rate_hz`` (first axis: time), from
    a primed start (module doc). Non-finite samples are a ``ValueError``."""
    a_h, a_l = band_pass_coefficients(low_hz, high_hz, rate_hz)
    x = np.asarray(x, dtype=float)
    if x.ndim < 1 or len(x) == 0:
        raise ValueError(f"x must have at least one sample along its first axis, got shape {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError("x must be finite")
    flat = np.ascontiguousarray(x.reshape(len(x), -1))
    prev, h, y = flat[0].copy(), np.zeros(flat.shape[1]), np.zeros(flat.shape[1])
    out = np.empty_like(flat)
    for t in range(len(flat)):
        band_pass_step(flat[t], prev, h, y, a_h, a_l)
        out[t] = y
    return out.reshape(x.shape)
