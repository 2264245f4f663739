"""U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562, NOAA/NASA/USAF, 1976), geometric input.

Below 86 km (the homosphere) the Standard's own layer formulas are evaluated exactly:

* geopotential altitude H = r0 Z / (r0 + Z), r0 = 6 356 766 m (Standard Eq. 18);
* molecular-scale temperature T_M = T_M,b + L_b (H - H_b) in the seven layers with bases
  H_b = 0, 11, 20, 32, 47, 51, 71 km' and gradients L_b = -6.5, 0, +1, +2.8, 0, -2.8,
  -2.0 K/km' (Standard Table 4);
* pressure P = P_b [T_M,b / T_M]^(g0 M0 / (R* L_b)) for L_b != 0 and
  P = P_b exp(-g0 M0 (H - H_b) / (R* T_M,b)) for L_b = 0 (Standard Eqs. 33a, 33b), with the
  base pressures P_b chained from P_0 = 101 325 Pa by the same formulas;
* density rho = P M0 / (R* T_M) (Eq. 42) and speed of sound
  c = sqrt(gamma R* T_M / M0) (Eq. 50, using T/M = T_M/M0);
* kinetic temperature T = T_M (M / M0), where M / M0 = 1 below 80 km and follows the
  Standard's Table 8 (0.5 km steps, 1.0 at 80 km to 0.999579 at 86 km; linear
  interpolation) between 80 and 86 km. p, rho and c do not depend on this correction.

Constants are the Standard's: g0 = 9.80665 m/s^2, R* = 8.31432 J/(mol K),
M0 = 28.9644 g/mol, gamma = 1.4.

Continuation above 86 km (documented approximation, not the Standard's diffusive model):
the kinetic temperature follows the Standard's defining profile exactly (isothermal
186.8673 K to 91 km, the elliptical segment to 110 km, +12 K/km to 120 km, then
T = 1000 - 640 exp(-0.01875/km * xi) with xi = (Z - 120 km)(r0 + 120 km)/(r0 + Z)).
Pressure and density are interpolated log-linearly (piecewise exponential) in the
Standard's Table I values at geometric 86, 90, 95, 100, 110, 115, 120, 130, 150, 175, 200,
250, 300, 400, 500, 600, 700, 800, 900 and 1000 km; above 1000 km the last segment's
exponential decay continues, with T = 1000 K. The interpolation error is estimated by
leave-one-out (each interior node predicted from its two neighbours, i.e. at twice the
real spacing; ``tests/test_environment.py``): at most 0.9 % (p) and 0.7 % (rho) up to
95 km, and 16 % (p) / 26 % (rho) up to 200 km. The error of a chord scales with the
square of the spacing, so between the real nodes it is about a quarter of that (a few
per cent), at heights where an ascending vehicle's dynamic pressure is already below a
few pascals. The speed of sound above 86 km is the ideal-gas value sqrt(gamma p / rho)
of the interpolated state.

Below sea level the first layer's formulas are used down to Z = -5 km (the Standard's own
lower limit). Below -5 km every output is NaN: the state is outside the model and the
propagators report the run as non-finite instead of clamping it silently.
"""

from __future__ import annotations

import math

import numpy as np

from delta_sim._jit import kernel

#: Standard sea-level gravity g0', m/s^2 (per geopotential metre).
G0 = 9.80665
#: Universal gas constant as the Standard defines it, J/(kmol K).
R_STAR = 8314.32
#: Sea-level mean molecular weight M0, kg/kmol.
M0 = 28.9644
#: Specific gas constant of air R* / M0, J/(kg K).
R_AIR = R_STAR / M0
#: Ratio of specific heats.
GAMMA_AIR = 1.4
#: Effective Earth radius r0 of the geopotential conversion, m (Standard Eq. 18).
R0_GEOPOTENTIAL = 6356766.0
#: Lowest geometric altitude of the model, m.
ALT_MIN_M = -5000.0
#: Geometric altitude of the top of the homosphere formulas, m.
ALT_86KM_M = 86000.0

#: Layer bases H_b, geopotential m'.
_H_B = np.array([0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, 84852.0])
#: Molecular-temperature gradients L_b, K/m'.
_L_B = np.array([-0.0065, 0.0, 0.001, 0.0028, 0.0, -0.0028, -0.002])


def _chain_bases():
    """Base molecular temperatures and pressures of the 7 layers from T0, P0 (Eqs. 33a/b)."""
    t_b = [288.15]
    p_b = [101325.0]
    for i in range(7):
        dh = _H_B[i + 1] - _H_B[i]
        t_top = t_b[i] + _L_B[i] * dh
        if _L_B[i] == 0.0:
            p_top = p_b[i] * math.exp(-G0 * M0 * dh / (R_STAR * t_b[i]))
        else:
            p_top = p_b[i] * (t_b[i] / t_top) ** (G0 * M0 / (R_STAR * _L_B[i]))
        t_b.append(t_top)
        p_b.append(p_top)
    return np.array(t_b), np.array(p_b)


_TM_B, _P_B = _chain_bases()
#: ln of each layer's base temperature (the pressure of a gradient layer is
#: ``p_b exp(g0 M0 / (R* L_b) (ln T_b - ln T))``: one log per call, not two)
_LN_TM_B = np.array([math.log(t) for t in _TM_B])  # libm's log, as the kernel's

#: M/M0 from Standard Table 8, geometric 80.0 ... 86.0 km in 0.5 km steps.
_M_RATIO_Z = np.arange(80000.0, 86000.0 + 1.0, 500.0)
_M_RATIO = np.array([1.0, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870,
                     0.999829, 0.999786, 0.999741, 0.999694, 0.999641, 0.999579])

#: Standard Table I above 86 km: geometric altitude m, pressure Pa, density kg/m^3.
_UP_Z = np.array([86e3, 90e3, 95e3, 100e3, 110e3, 115e3, 120e3, 130e3, 150e3, 175e3, 200e3,
                  250e3, 300e3, 400e3, 500e3, 600e3, 700e3, 800e3, 900e3, 1000e3])
_UP_P = np.array([3.7338e-1, 1.8359e-1, 7.5966e-2, 3.2011e-2, 7.1042e-3, 4.0096e-3,
                  2.5382e-3, 1.2505e-3, 4.5422e-4, 1.7936e-4, 8.4736e-5, 2.4767e-5,
                  8.7704e-6, 1.4518e-6, 3.0236e-7, 8.2130e-8, 3.1908e-8, 1.7036e-8,
                  1.0873e-8, 7.5138e-9])
_UP_RHO = np.array([6.958e-6, 3.416e-6, 1.393e-6, 5.604e-7, 9.708e-8, 4.289e-8, 2.222e-8,
                    8.152e-9, 2.076e-9, 6.339e-10, 2.541e-10, 6.073e-11, 1.916e-11,
                    2.803e-12, 5.215e-13, 1.137e-13, 3.070e-14, 1.136e-14, 5.759e-15,
                    3.561e-15])
_UP_LNP = np.log(_UP_P)
_UP_LNRHO = np.log(_UP_RHO)


@kernel
def geometric_to_geopotential(alt_m):
    """Geopotential altitude H (m') of a geometric altitude Z (m): H = r0 Z / (r0 + Z)."""
    return R0_GEOPOTENTIAL * alt_m / (R0_GEOPOTENTIAL + alt_m)


@kernel
def upper_kinetic_temperature(alt_m):
    """Kinetic temperature, K, of the Standard's defining profile at Z >= 86 km (geometric m).

    86-91 km: 186.8673 K; 91-110 km: T_c + A sqrt(1 - ((Z - 91 km)/a)^2) with T_c = 263.1905 K,
    A = -76.3232 K, a = -19.9429 km; 110-120 km: 240 K + 12 K/km (Z - 110 km); above:
    T_inf - (T_inf - T_10) exp(-lambda xi), T_inf = 1000 K, T_10 = 360 K, lambda = 0.01875 /km,
    xi = (Z - 120 km)(r0 + 120 km)/(r0 + Z). Above 1000 km: 1000 K.
    """
    if alt_m < 91000.0:
        return 186.8673
    if alt_m < 110000.0:
        u = (alt_m - 91000.0) / -19942.9
        return 263.1905 - 76.3232 * math.sqrt(max(0.0, 1.0 - u * u))
    if alt_m < 120000.0:
        return 240.0 + 0.012 * (alt_m - 110000.0)
    if alt_m > 1000000.0:
        return 1000.0
    xi = (alt_m - 120000.0) * (R0_GEOPOTENTIAL + 120000.0) / (R0_GEOPOTENTIAL + alt_m)
    return 1000.0 - 640.0 * math.exp(-0.01875e-3 * xi)


@kernel(inline=True)
def us76(alt_m):
    """U.S. Standard Atmosphere 1976 at geometric altitude alt_m (m).

    Returns ``(temperature_K, pressure_Pa, density_kg_m3, speed_of_sound_m_s)``; the
    temperature is the kinetic temperature. Exact Standard formulas for -5 km <= Z < 86 km,
    the documented continuation above 86 km, NaN below -5 km or for a NaN input (see the
    module docstring).
    """
    if not (alt_m >= ALT_MIN_M):
        return np.nan, np.nan, np.nan, np.nan
    if alt_m < ALT_86KM_M:
        h = R0_GEOPOTENTIAL * alt_m / (R0_GEOPOTENTIAL + alt_m)
        i = 0
        while i < 6 and h >= _H_B[i + 1]:
            i += 1
        lb = _L_B[i]
        dh = h - _H_B[i]
        tm = _TM_B[i] + lb * dh
        irt = M0 / (R_STAR * tm)  # off the chain: rho = p M0 / (R* T_M) as one product
        if lb == 0.0:
            p = _P_B[i] * math.exp(-G0 * M0 * dh / (R_STAR * _TM_B[i]))
        else:
            p = _P_B[i] * math.exp(G0 * M0 / (R_STAR * lb) * (_LN_TM_B[i] - math.log(tm)))
        rho = p * irt
        c = math.sqrt(GAMMA_AIR * R_STAR * tm / M0)
        ratio = 1.0
        if alt_m > 80000.0:
            j = int((alt_m - 80000.0) / 500.0)
            j = min(j, 11)
            w = (alt_m - _M_RATIO_Z[j]) / 500.0
            ratio = _M_RATIO[j] + w * (_M_RATIO[j + 1] - _M_RATIO[j])
        return tm * ratio, p, rho, c
    # Continuation above 86 km: piecewise exponential in the Standard's Table I.
    # the layer j with _UP_Z[j] <= Z < _UP_Z[j + 1], the last layer continued above its top
    # (a scan of the 20 levels: np.searchsorted cost ~0.5 s of compilation per cold start)
    n = _UP_Z.shape[0]
    j = 0
    while j < n - 2 and alt_m >= _UP_Z[j + 1]:
        j += 1
    w = (alt_m - _UP_Z[j]) / (_UP_Z[j + 1] - _UP_Z[j])
    p = math.exp(_UP_LNP[j] + w * (_UP_LNP[j + 1] - _UP_LNP[j]))
    rho = math.exp(_UP_LNRHO[j] + w * (_UP_LNRHO[j + 1] - _UP_LNRHO[j]))
    return upper_kinetic_temperature(alt_m), p, rho, math.sqrt(GAMMA_AIR * p / rho)


@kernel
def us76_array(alt_m):
    """:func:`us76` over a 1-D float array; returns four arrays (T K, p Pa, rho kg/m^3, c m/s)."""
    n = alt_m.shape[0]
    t = np.empty(n)
    p = np.empty(n)
    rho = np.empty(n)
    c = np.empty(n)
    for k in range(n):
        t[k], p[k], rho[k], c[k] = us76(alt_m[k])
    return t, p, rho, c
