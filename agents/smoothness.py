"""How much a policy's actions move: pure functions of one episode's actions, numpy in, numpy out.

``actions`` is the ``(steps, n_a)`` array of the actions an env received, one row per policy
step (a 1-D array is one action entry). Both measures are in the action's own units, before
the env scales them (a HumanoidBalance set point moves ``action_scale`` times the action, rad).
:mod:`agents.evaluate` and :mod:`agents.chatter` report them; issue 19's targets are a chatter
<= 0.03 and < 20 % of the action power above 5 Hz; :func:`high_freq_rms` gives that motion's size.
"""

from __future__ import annotations

import numpy as np

HIGH_FREQ_HZ = 5.0
"""Where "high frequency" starts (Hz): :func:`high_freq_power` counts the power strictly above it."""

MIN_SPECTRUM_STEPS = 4
"""Fewer actions than this have no spectrum worth the name: :func:`high_freq_power` is NaN."""


def _steps(actions: np.ndarray) -> np.ndarray:
    a = np.asarray(actions, dtype=float)
    return a[:, None] if a.ndim == 1 else a.reshape(len(a), -1)


def chatter(actions: np.ndarray) -> float:
    """Mean ``|a_t - a_{t-1}|`` over the steps and the action entries (action units per policy
    step); 0 for a single step."""
    a = _steps(actions)
    return float(np.abs(np.diff(a, axis=0)).mean()) if len(a) > 1 else 0.0


def _power_above(actions: np.ndarray, rate_hz: float, cutoff_hz: float) -> tuple[float, float, int, int] | None:
    """``(power above cutoff_hz, total power, steps, entries)`` of the mean-removed actions'
    one-sided spectrum (the bins between DC and Nyquist counted twice, summed over the entries);
    ``(0, 0, ., .)`` for a constant signal (exactly: the mean removed would leave rounding); None for
    fewer than :data:`MIN_SPECTRUM_STEPS` steps. ``ValueError`` for a rate that is not > 0."""
    if not rate_hz > 0:
        raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
    a = _steps(actions)
    n = len(a)
    if n < MIN_SPECTRUM_STEPS:
        return None
    if not np.ptp(a, axis=0).any():
        return 0.0, 0.0, n, a.shape[1]
    power = np.abs(np.fft.rfft(a - a.mean(axis=0), axis=0)) ** 2
    weight = np.full(len(power), 2.0)
    weight[0] = 1.0
    if n % 2 == 0:
        weight[-1] = 1.0  # the Nyquist bin has no mirror image
    power = (power * weight[:, None]).sum(axis=1)
    return float(power[np.fft.rfftfreq(n, d=1.0 / rate_hz) > cutoff_hz].sum()), float(power.sum()), n, a.shape[1]


def high_freq_power(actions: np.ndarray, rate_hz: float, cutoff_hz: float = HIGH_FREQ_HZ) -> float:
    """The fraction (0-1) of the actions' power above ``cutoff_hz``, the actions sampled at the
    policy rate ``rate_hz`` (``1 / env.dt``, Hz).

    Per action entry, the one-sided power spectrum of the mean-removed signal (``numpy.fft.rfft``;
    the bins between DC and Nyquist counted twice, as a one-sided spectrum does); the power in the
    bins at frequencies ``> cutoff_hz`` over the total power, both summed over the entries (so an
    entry that moves more weighs more). 0 for a constant signal (no power at all); NaN for fewer
    than :data:`MIN_SPECTRUM_STEPS` steps (a spectrum of 1-3 samples resolves nothing). With
    ``cutoff_hz`` at or above Nyquist (``rate_hz / 2``) it is 0.
    """
    spectrum = _power_above(actions, rate_hz, cutoff_hz)
    if spectrum is None:
        return float("nan")
    high, total, _, _ = spectrum
    return high / total if total else 0.0  # constant: no power to divide


def high_freq_rms(actions: np.ndarray, rate_hz: float, cutoff_hz: float = HIGH_FREQ_HZ) -> float:
    """The size of the actions' motion above ``cutoff_hz``: the RMS over the steps and the action
    entries of their part at frequencies ``> cutoff_hz`` (action units; x ``action_scale`` in rad
    of set point), by Parseval from the spectrum :func:`high_freq_power` uses. Unlike that
    share it does not grow when the slow part of the motion shrinks (issue 19: pricing a policy's
    constant offset raised the share from 6 to 27 % while this fell from 0.012 to 0.009). 0 for
    a constant signal; NaN for fewer than :data:`MIN_SPECTRUM_STEPS` steps."""
    spectrum = _power_above(actions, rate_hz, cutoff_hz)
    if spectrum is None:
        return float("nan")
    high, _, n, entries = spectrum
    return float(np.sqrt(high / (n * n * entries)))  # Parseval: sum_k |X_k|^2 = n sum_t x_t^2
