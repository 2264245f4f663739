"""Rotary limit-cycle, instability and divergence detection over one tank's slosh history.

Input: the slosh-mass displacement ``(y, z)`` (m) and velocity ``(ydot, zdot)`` (m/s) in the
tank's lateral plane, sampled at times ``t`` (s, uniform), and the tank radius ``a`` (m).
Everything is a pure function of those arrays (the per-window sums compiled, in
:mod:`delta_sim.analysis.windows`), so a run's flags depend on its own history only (never on
the batch it was flown in).

The history is cut into windows of ``window_s`` (a few slosh periods) advanced by a quarter
window. In each window ``W`` the displacement is taken about the window's mean position
``(dy, dz) = (y - mean y, z - mean z)`` (a quasi-steady offset of the slosh mass under a
steady lateral acceleration is not slosh motion; about the tank axis otherwise), ``rho =
|(dy, dz)|``, and:

* **swirl** ``S = sum(dy zdot - dz ydot) / sum(rho |v|)``, the angular momentum of the slosh
  mass about the tank axis normalised by its largest possible value for the same radius
  and speed. ``S = +1`` is circular motion counter-clockwise seen from the nose (+x, from
  +y toward +z), ``-1`` clockwise, ``0`` planar motion through the axis. It is the
  time-average form of the angular-momentum measure ``y zdot - z ydot`` the paper's
  rotary branch VI carries (Sec 2.3), robust where ``r`` or ``|v|`` pass through zero.
  Same sign convention as ``delta_sim.analysis.regime.swirl_number``, which normalises by
  the forcing frequency instead (a flight has none).
* **axis ratio** ``q = sqrt(lambda_min / lambda_max)`` of the covariance matrix of
  ``(y, z)`` over the window (as ``delta_sim.analysis.regime.axis_ratio``): 1 for a circle, 0 for a line (a planar wave); the
  "slightly elliptical" rotary response of the Ritz analysis has ``q`` near 1.
* **amplitude steadiness** ``c = |rho_W - rho_W'| / max(rho_W, rho_W')``, the relative
  change of the RMS radius ``sqrt(mean(rho^2))`` from the window ``W'`` one window
  length earlier: a stable limit cycle has a constant radial amplitude (the paper's Figs
  4 and 6), the chaotic response of Fig 5 does not. (The spread of ``r`` *within* a window
  is not used: an ellipse of axis ratio ``q`` has it without any unsteadiness.)
* **amplitude** ``mean(rho)``, compared with the floor ``min_amplitude_rel * a``.

A window is *rotary* when ``|S| >= swirl_min``, ``q >= axis_ratio_min``, ``c <=
amplitude_change_max`` and ``mean(rho) >= min_amplitude_rel * a``. A **rotary limit cycle** is a
run of consecutive rotary windows of one swirl sign lasting at least ``min_duration_s``
(from the first window's start to the last window's end). The first such episode gives
the onset time, duration, mean radial amplitude and direction.

**Instability** (growing amplitude): the envelope ``max r`` over each window is fitted as
``ln env = c + sigma t`` by least squares over every span of ``growth_window_s``; the run
is unstable when some fit has ``sigma >= growth_rate_min_1_s``, is a good exponential
(``R^2 >= growth_fit_r2_min`` for ``ln env`` against ``t``), over a span whose envelope
stays above its own floor ``growth_min_amplitude_rel * a`` throughout (higher than the
rotary floor: a slosh mode starting from rest rises steeply in ``ln env`` after lift-off
and after every guidance kick, which is forced response, not instability) and is still growing at the span's end (its
last envelope is its largest). The growth of numerical noise, the rise of a forced
response from rest (steep in ``ln env`` only while the amplitude is tiny) or a transient
that peaks and decays inside the span (a guidance kick) is not a flag; a sustained
exponential growth at a visible amplitude is. For a linear mode
with damping ratio ``zeta < 0`` the fit returns ``-zeta omega``.

**Divergence**: a non-finite sample, or ``r > divergence_rel * a`` (the slosh mass outside
the tank, where no mechanical analog is valid).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from delta_sim.analysis.windows import envelope_fits, window_measures


@dataclass(frozen=True)
class Thresholds:
    """Detector thresholds (the ``detection`` section of a campaign), SI units."""

    window_s: float = 4.0
    min_duration_s: float = 10.0
    swirl_min: float = 0.8
    axis_ratio_min: float = 0.6
    amplitude_change_max: float = 0.1
    min_amplitude_rel: float = 0.001
    growth_window_s: float = 8.0
    growth_rate_min_1_s: float = 0.05
    growth_fit_r2_min: float = 0.9
    growth_min_amplitude_rel: float = 0.005
    divergence_rel: float = 1.0

    @classmethod
    def from_options(cls, opts) -> "Thresholds":
        return cls(**{k: float(getattr(opts, k)) for k in cls.__dataclass_fields__})


@dataclass(frozen=True)
class TankFlags:
    """What the detector found in one tank's history (NaN where not applicable)."""

    rotary: bool
    rotary_onset_s: float  #: start of the first rotary limit-cycle episode, s
    rotary_duration_s: float  #: its duration, s
    rotary_amplitude_m: float  #: its mean radial amplitude of the slosh mass, m
    rotary_direction: int  #: +1 counter-clockwise seen from the nose (y toward z), -1 clockwise, 0 none
    max_amplitude_m: float  #: largest radial displacement of the slosh mass, m
    max_abs_swirl: float  #: largest |S| over windows above the amplitude floor (0 if none)
    unstable: bool
    growth_rate_1_s: float  #: largest fitted envelope growth rate above the floor, 1/s (NaN: never above)
    unstable_onset_s: float  #: start of the first fit span over the threshold, s
    diverged: bool
    diverged_s: float  #: first sample non-finite or beyond the divergence radius, s

    def as_dict(self) -> dict:
        # the fields are plain numbers: a shallow dict (dataclasses.asdict copies recursively,
        # 15 us a call against 2.6, four calls a draw)
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: Column names and dtypes of :class:`TankFlags`, as stored per tank ("<tank>.<name>").
FLAG_DTYPES = {
    "rotary": "bool",
    "rotary_onset_s": "float64",
    "rotary_duration_s": "float64",
    "rotary_amplitude_m": "float64",
    "rotary_direction": "int8",
    "max_amplitude_m": "float64",
    "max_abs_swirl": "float64",
    "unstable": "bool",
    "growth_rate_1_s": "float64",
    "unstable_onset_s": "float64",
    "diverged": "bool",
    "diverged_s": "float64",
}


@dataclass(frozen=True)
class WindowMetrics:
    """Per-window measures (arrays of the number of windows); ``t_s`` is each window's start."""

    t_s: np.ndarray
    t_end_s: np.ndarray
    swirl: np.ndarray
    axis_ratio: np.ndarray
    amplitude_change: np.ndarray  #: relative change of the RMS radius over one window (inf: first window)
    mean_amplitude_m: np.ndarray  #: mean distance from the window's mean position, m
    envelope_m: np.ndarray  #: largest distance from the tank axis, m


def _window_geometry(t: np.ndarray, window_s: float) -> tuple[int, int]:
    dt = float(t[1] - t[0]) if len(t) > 1 else 1.0
    n_w = max(int(round(window_s / dt)), 4)
    hop = max(n_w // 4, 1)
    return n_w, hop


def _readonly(a) -> np.ndarray:
    """A contiguous float64 read-only view of ``a`` (a flight's channels are read-only views:
    one compiled specialisation of the window kernels for every caller, not two)."""
    v = np.ascontiguousarray(a, dtype=float).view()
    v.flags.writeable = False
    return v


def window_metrics(t, y, z, ydot, zdot, window_s: float) -> WindowMetrics:
    """Swirl, axis ratio, amplitude steadiness and envelope over sliding windows.

    Windows of ``window_s`` advanced by a quarter window; arrays must be finite (ValueError
    otherwise: the compiled sums would not propagate a NaN).
    """
    if not all(np.isfinite(np.asarray(a, dtype=float)).all() for a in (y, z, ydot, zdot)):
        raise ValueError("window_metrics: y, z, ydot and zdot must be finite")
    return _window_metrics(t, y, z, ydot, zdot, np.hypot(y, z), window_s)


def _window_metrics(t, y, z, ydot, zdot, r, window_s: float) -> WindowMetrics:
    """:func:`window_metrics` of finite arrays (detect_tank's history, cut at its first
    non-finite sample), unchecked; ``r = hypot(y, z)``, which detect_tank has already."""
    t = np.asarray(t, dtype=float)
    n_w, hop = _window_geometry(t, window_s)
    if len(t) < n_w:
        e = np.empty(0)
        return WindowMetrics(e, e, e, e, e, e, e)
    y, z, yd, zd, r = (_readonly(a) for a in (y, z, ydot, zdot, r))
    # Deviations from each window's mean position: a quasi-steady offset of the slosh mass
    # (a steady lateral acceleration) is not slosh motion (compiled: delta_sim.analysis.windows).
    swirl, q, rho, rmean, envelope = window_measures(y, z, yd, zd, r, n_w, hop)
    lag = max(n_w // hop, 1)  # windows per window length: compare with the previous one
    change = np.full_like(rho, np.inf)
    prev, cur = rho[:-lag], rho[lag:]
    big = np.maximum(prev, cur)
    change[lag:] = np.divide(np.abs(cur - prev), big, out=np.full_like(big, np.inf), where=big > 0.0)
    starts = np.arange(len(swirl)) * hop
    return WindowMetrics(
        t_s=t[starts],
        t_end_s=t[starts + n_w - 1],
        swirl=swirl,
        axis_ratio=q,
        amplitude_change=change,
        mean_amplitude_m=rmean,
        envelope_m=envelope,
    )


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) indices of each run of True in a boolean array."""
    if not mask.any():
        return []
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    return list(zip(starts.tolist(), ends.tolist()))


def envelope_growth(t_s: np.ndarray, envelope_m: np.ndarray, span_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares slope of ``ln(envelope)`` over every span of ``span_s``, 1/s.

    Returns ``(t_start_s, sigma_1_s, r2, envelope_min_m, growing_at_end)`` per span: ``r2``
    the coefficient of determination of the straight-line fit of ``ln env`` (1: exactly
    exponential), ``envelope_min_m`` the smallest envelope in the span, ``growing_at_end``
    whether the span's last envelope is its largest. Spans hold every window whose start lies within
    ``span_s`` of the first (at least 3 points).
    """
    n = len(t_s)
    e = np.empty(0)
    if n < 3:
        return e, e, e, e, e.astype(bool)
    step = float(t_s[1] - t_s[0])
    m = max(int(round(span_s / step)) + 1, 3)
    if n < m:
        return e, e, e, e, e.astype(bool)
    t_s = _readonly(t_s)
    sigma, r2, env_min, at_end = envelope_fits(t_s, _readonly(envelope_m), m)
    return t_s[:len(sigma)], sigma, r2, env_min, at_end


def detect_tank(t, y, z, ydot, zdot, radius_m: float, th: Thresholds = Thresholds()) -> TankFlags:
    """Flags of one tank's history (see the module docstring for the definitions)."""
    t = np.asarray(t, dtype=float)
    y, z, yd, zd = (np.asarray(a, dtype=float) for a in (y, z, ydot, zdot))
    r = np.hypot(y, z)
    finite = np.isfinite(y) & np.isfinite(z) & np.isfinite(yd) & np.isfinite(zd)
    bad = ~finite | (r > th.divergence_rel * radius_m)
    diverged = bool(bad.any())
    diverged_s = float(t[np.argmax(bad)]) if diverged else math.nan
    max_amp = float(r[finite].max()) if finite.any() else math.nan
    # Analyse the history up to the first bad sample: beyond it no analog is valid.
    k = int(np.argmax(bad)) if diverged else len(t)
    t, y, z, yd, zd, r = t[:k], y[:k], z[:k], yd[:k], zd[:k], r[:k]

    wm = _window_metrics(t, y, z, yd, zd, r, th.window_s)  # finite: cut at the first bad sample above
    floor = th.min_amplitude_rel * radius_m
    big = wm.mean_amplitude_m >= floor
    max_swirl = float(np.abs(wm.swirl[big]).max()) if big.any() else 0.0

    rotary = False
    onset = duration = amp = math.nan
    direction = 0
    ok = (
        (np.abs(wm.swirl) >= th.swirl_min)
        & (wm.axis_ratio >= th.axis_ratio_min)
        & (wm.amplitude_change <= th.amplitude_change_max)
        & big
    )
    for sign in (1, -1):
        for i0, i1 in _runs(ok & (np.sign(wm.swirl) == sign)):
            span = float(wm.t_end_s[i1] - wm.t_s[i0])
            if span >= th.min_duration_s and (not rotary or wm.t_s[i0] < onset):
                rotary = True
                onset, duration, direction = float(wm.t_s[i0]), span, sign
                sel = (t >= wm.t_s[i0]) & (t <= wm.t_end_s[i1])
                amp = float(r[sel].mean())
                break

    t0, sigma, r2, env_min, at_end = envelope_growth(wm.t_s, wm.envelope_m, th.growth_window_s)
    judged = env_min >= th.growth_min_amplitude_rel * radius_m
    growth = float(sigma[judged].max()) if judged.any() else math.nan
    grow = (sigma >= th.growth_rate_min_1_s) & (r2 >= th.growth_fit_r2_min) & judged & at_end
    unstable = bool(grow.any())
    unstable_onset = float(t0[np.argmax(grow)]) if unstable else math.nan

    return TankFlags(
        rotary=rotary,
        rotary_onset_s=onset,
        rotary_duration_s=duration,
        rotary_amplitude_m=amp,
        rotary_direction=direction,
        max_amplitude_m=max_amp,
        max_abs_swirl=max_swirl,
        unstable=unstable,
        growth_rate_1_s=growth,
        unstable_onset_s=unstable_onset,
        diverged=diverged,
        diverged_s=diverged_s,
    )
