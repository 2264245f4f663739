"""Compiled sliding-window sums of a tank's slosh history: the numbers the Monte Carlo
rotary / instability detector (:mod:`montecarlo.detect`, whose docstring defines each
measure) judges a flight by.

Two kernels, one pass each over the samples of every window:

* :func:`window_measures`: per window of ``n_w`` samples advanced by ``hop``: the swirl
  ``S``, the axis ratio ``q``, the RMS and the mean radius about the window's mean position
  and the envelope (largest distance from the tank axis);
* :func:`envelope_fits`: per span of ``m`` consecutive windows: the least-squares slope and
  ``R^2`` of ``ln(envelope)`` against time, the span's smallest envelope and whether its
  last envelope is its largest.

Why compiled: written with numpy on sliding-window views the same measures cost ~0.5 ms per
tank and flight (the windows overlap four-fold, and each of ~20 array operations makes a
temporary of windows x samples), the largest part of a campaign chunk outside the flights
(issue 15). Here each window is one loop over its samples: ~0.1 ms, and the whole
``detect_tank`` 0.70 -> 0.21 ms (docs/vehicle.md section 8).

Round-off: the sums run sample by sample in order (numpy's pairwise summation grouped them
differently), and the package's kernels fuse multiply-adds (``delta_sim._jit``); the
measures agree with the numpy formulas to ~1e-15 relative
(``tests/test_montecarlo_detect.py`` holds them to the numpy forms on recorded histories),
which moves a flag only for a measure within that of its threshold.
"""

from __future__ import annotations

import math

import numpy as np

from delta_sim._jit import kernel


@kernel
def window_measures(y, z, ydot, zdot, r_axis, n_w, hop):
    """Per window ``k`` (samples ``k hop .. k hop + n_w - 1``; ``(len(y) - n_w) // hop + 1``
    windows, none when ``len(y) < n_w``): ``(swirl, axis_ratio, rms_radius_m,
    mean_radius_m, envelope_m)``, five arrays of the windows. The radii are about the
    window's mean position ``(mean y, mean z)``; the envelope is the largest ``r_axis``,
    the caller's ``hypot(y, z)`` (the detector has it already). Arrays finite (a NaN is not
    propagated), 1-D, of one length."""
    n = y.shape[0]
    n_win = (n - n_w) // hop + 1 if n >= n_w else 0
    swirl = np.zeros(n_win)
    q = np.zeros(n_win)
    rms = np.empty(n_win)
    rmean = np.empty(n_win)
    env = np.empty(n_win)
    # per sample once (the windows overlap four-fold): the speed
    speed = np.empty(n)
    for i in range(n):
        speed[i] = math.hypot(ydot[i], zdot[i])
    for k in range(n_win):
        i0 = k * hop
        my = 0.0
        mz = 0.0
        for i in range(i0, i0 + n_w):
            my += y[i]
            mz += z[i]
        my /= n_w
        mz /= n_w
        lz = 0.0
        norm = 0.0
        syy = 0.0
        szz = 0.0
        syz = 0.0
        rsum = 0.0
        emax = 0.0
        for i in range(i0, i0 + n_w):
            dy = y[i] - my
            dz = z[i] - mz
            # |(dy, dz)| <= twice the largest radius: no overflow, so sqrt, not hypot (4x dearer)
            rho = math.sqrt(dy * dy + dz * dz)
            lz += dy * zdot[i] - dz * ydot[i]
            norm += rho * speed[i]
            syy += dy * dy
            szz += dz * dz
            syz += dy * dz
            rsum += rho
            emax = max(emax, r_axis[i])
        if norm > 0.0:
            swirl[k] = lz / norm
        syy /= n_w
        szz /= n_w
        syz /= n_w
        half_tr = 0.5 * (syy + szz)
        h = 0.5 * (syy - szz)
        disc = math.sqrt(h * h + syz * syz)
        lmax = half_tr + disc
        if lmax > 0.0:
            q[k] = math.sqrt(max(half_tr - disc, 0.0) / lmax)
        rms[k] = math.sqrt(syy + szz)
        rmean[k] = rsum / n_w
        env[k] = emax
    return swirl, q, rms, rmean, env


@kernel
def envelope_fits(t_s, envelope_m, m):
    """Per span ``j`` of the ``m`` windows ``j .. j + m - 1`` (``len - m + 1`` spans):
    ``(sigma_1_s, r2, envelope_min_m, growing_at_end)``: the least-squares slope of
    ``ln(max(envelope, 1e-300))`` against ``t_s`` (1/s), the fit's coefficient of
    determination (0 where ``ln env`` is constant), the span's smallest envelope and whether
    its last envelope is its largest."""
    n = t_s.shape[0]
    n_span = n - m + 1
    sigma = np.empty(n_span)
    r2 = np.zeros(n_span)
    emin = np.empty(n_span)
    at_end = np.empty(n_span, dtype=np.bool_)
    ln = np.empty(n)
    for i in range(n):
        ln[i] = math.log(max(envelope_m[i], 1e-300))
    for j in range(n_span):
        mt = 0.0
        ml = 0.0
        lo = envelope_m[j]
        hi = envelope_m[j]
        for i in range(j, j + m):
            mt += t_s[i]
            ml += ln[i]
            lo = min(lo, envelope_m[i])
            hi = max(hi, envelope_m[i])
        mt /= m
        ml /= m
        stt = 0.0
        sll = 0.0
        stl = 0.0
        for i in range(j, j + m):
            tc = t_s[i] - mt
            lc = ln[i] - ml
            stt += tc * tc
            sll += lc * lc
            stl += tc * lc
        sigma[j] = stl / stt
        if sll > 0.0:
            r2[j] = stl * stl / (stt * sll)
        emin[j] = lo
        at_end[j] = envelope_m[j + m - 1] >= hi
    return sigma, r2, emin, at_end
