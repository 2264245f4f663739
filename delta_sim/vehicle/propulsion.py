"""Propulsion: throttle schedule, thrust with back-pressure, mass flow, burnout time.

Thrust of the cluster (standard rocket-thrust relation, e.g. Sutton & Biblarz, Rocket
Propulsion Elements, Eq 2-14 with the vacuum thrust as reference)::

    T = k(t) T_vac - p_a A_e          mdot = k(t) T_vac / (Isp_vac g0)

``k(t)`` is the throttle, linear between the schedule points and held after the last. The
mass flow is split between oxidizer and fuel by the mixture ratio r = mdot_ox / mdot_f,
and within one propellant between its tanks in proportion to their loads.
"""

from __future__ import annotations

import numpy as np

from delta_sim._jit import kernel

#: standard gravity used in the definition of specific impulse, m/s^2
G0 = 9.80665


@kernel
def table_bracket(x, table, n):
    """Rows ``lo, hi`` of ``table[:n]`` around x (by bisection on column 0) and the weight
    ``w`` of row hi; outside the table both rows are the end row and w = 0 (held)."""
    return table_bracket_from(x, table, n, -1)


@kernel
def table_bracket_from(x, table, n, guess):
    """:func:`table_bracket`, trying the segment ``guess`` (a row index; -1 for none) first:
    the same ``(lo, hi, w)`` bit for bit (in a strictly increasing column 0, as the schema
    requires, the one segment with x strictly inside it is the one the bisection finds), with
    the bisection only when x has left that segment or sits on a row. The RHS passes the
    previous evaluation's ``lo``: its Mach, altitude and tank volumes move by a small part of
    a segment per evaluation (~10 % of the table lookups' instructions were the bisections)."""
    if 0 <= guess < n - 1 and table[guess, 0] < x < table[guess + 1, 0]:
        lo = guess
        hi = guess + 1
    else:
        if x <= table[0, 0]:
            return 0, 0, 0.0
        if x >= table[n - 1, 0]:
            return n - 1, n - 1, 0.0
        lo = 0
        hi = n - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if table[mid, 0] <= x:
                lo = mid
            else:
                hi = mid
    return lo, hi, (x - table[lo, 0]) / (table[hi, 0] - table[lo, 0])


@kernel
def table_interp(x, table, n, col):
    """Linear interpolation of column ``col`` of ``table[:n]`` against column 0, held outside."""
    lo, hi, w = table_bracket(x, table, n)
    return table[lo, col] + w * (table[hi, col] - table[lo, col])


@kernel
def table_slope(x, table, n, col):
    """d/dx of :func:`table_interp` from the right: the slope of the segment that starts at
    or below x (the first one at x = the first row: a schedule's rate at its start), 0 where
    held (x beyond the table, or a one-row table)."""
    if n < 2 or x < table[0, 0] or x >= table[n - 1, 0]:
        return 0.0
    lo, hi, w = table_bracket(x, table, n)
    if hi == lo:  # x == table[0, 0]
        hi = 1
    return (table[hi, col] - table[lo, col]) / (table[hi, 0] - table[lo, 0])


@kernel
def table_interp2_from(x, table, n, c1, c2, guess):
    """:func:`table_interp` of two columns with one bracketing, from the segment ``guess``
    (:func:`table_bracket_from`; -1 for none); also returns the segment's first row, the next
    call's guess."""
    lo, hi, w = table_bracket_from(x, table, n, guess)
    return (table[lo, c1] + w * (table[hi, c1] - table[lo, c1]),
            table[lo, c2] + w * (table[hi, c2] - table[lo, c2]), lo)


@kernel
def thrust_and_flow(throttle, thrust_vac_n, isp_g0_m_s, exit_area_m2, p_ambient_pa):
    """(thrust N, mass flow kg/s). Thrust is floored at 0 (no suction thrust)."""
    tv = throttle * thrust_vac_n
    return max(tv - p_ambient_pa * exit_area_m2, 0.0), tv / isp_g0_m_s


def throttle_table(model) -> np.ndarray:
    """(n, 2) array of (time_s, throttle) from a vehicle model's engines.throttle."""
    return np.array([[p.time_s, p.throttle] for p in model.engines.throttle], dtype=float)


def throttle_integral(table: np.ndarray, t: float) -> float:
    """Integral of the throttle from 0 to t, s (exact for the piecewise-linear schedule)."""
    ts = table[:, 0]
    ks = table[:, 1]
    grid = np.unique(np.concatenate([[0.0, t], ts[(ts > 0.0) & (ts < t)]]))
    vals = np.interp(grid, ts, ks)
    trapezoid = getattr(np, "trapezoid", None) or np.trapz  # numpy >= 2 renamed it
    return float(trapezoid(vals, grid))


def flow_fractions(model) -> dict[str, float]:
    """Share of the total mass flow drawn from each tank (sums to 1)."""
    r = model.engines.mixture_ratio
    ox = {n: t.load_kg for n, t in model.tanks.items() if t.propellant == "oxidizer"}
    fu = {n: t.load_kg for n, t in model.tanks.items() if t.propellant == "fuel"}
    out = {}
    for n, t in model.tanks.items():
        group = ox if t.propellant == "oxidizer" else fu
        share = r / (1.0 + r) if t.propellant == "oxidizer" else 1.0 / (1.0 + r)
        out[n] = share * t.load_kg / sum(group.values())
    return out


#: burnout times already solved, by everything :func:`burnout_time` reads (a batch asks twice
#: per vehicle: its autopilot schedule and its end time; each solve is ~50 throttle integrals)
_BURNOUT_MEMO: dict = {}


def burnout_time(model) -> float:
    """First-stage burnout: the first time a tank reaches its residual, s.

    Solves ``integral_0^t mdot dt = (load - residual) / share`` for each tank on the exact
    piecewise-linear throttle integral (bisection to 1e-9 s). Memoised on the inputs it reads
    (thrust, Isp, throttle schedule, mixture ratio, each tank's propellant, load and residual).
    """
    e = model.engines
    key = (e.thrust_vac_n, e.isp_vac_s, e.mixture_ratio, tuple((p.time_s, p.throttle) for p in e.throttle),
           tuple((n, t.propellant, t.load_kg, t.residual_kg) for n, t in model.tanks.items()))
    t_bo = _BURNOUT_MEMO.get(key)
    if t_bo is None:
        if len(_BURNOUT_MEMO) > 4096:  # a long campaign's draws: bounded
            _BURNOUT_MEMO.clear()
        t_bo = _BURNOUT_MEMO[key] = _solve_burnout(model)
    return t_bo


def _solve_burnout(model) -> float:
    table = throttle_table(model)
    mdot_full = model.engines.thrust_vac_n / (model.engines.isp_vac_s * G0)
    fr = flow_fractions(model)
    need = min((t.load_kg - t.residual_kg) / (fr[n] * mdot_full) for n, t in model.tanks.items())
    lo, hi = 0.0, 1.0
    while throttle_integral(table, hi) < need:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if throttle_integral(table, mid) < need:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-9:
            break
    return 0.5 * (lo + hi)
