"""Rigid-body aerodynamics from tables versus Mach.

Body-axis forces (x forward; alpha, beta from the air-relative velocity in body axes
``(u, v, w)``: ``alpha = atan2(w, u)``, ``beta = atan2(v, u)``)::

    F_x = -q S C_A(M)     F_y = -q S C_N_alpha(M) beta     F_z = -q S C_N_alpha(M) alpha

acting at the centre of pressure x_cp(M) (a linear normal-force model, adequate for the
small angles of attack of a controlled ascent), plus a drag ``-q S C_D v_air/|v_air|`` along
the air-relative velocity (zero for a launch vehicle, whose axial force is C_A; the NESC
sphere) and the rate-damping moments (Etkin, Dynamics of Atmospheric Flight, Sec 4.4; the
NESC brick model brick_aero.dml)::

    L = q S b (b / 2V) (C_lp p + C_lr r)   M = q S c (c / 2V) C_mq q   N = q S b (b / 2V) (C_np p + C_nr r)

(c the reference length, b the span; for an axisymmetric vehicle b = c and C_nr = C_mq). The
kernel that evaluates them is :func:`delta_sim.dynamics.vehicle_rhs.vehicle_rhs`.
"""

from __future__ import annotations

import numpy as np

from delta_sim._jit import kernel


from delta_sim.kernel_interface import A_CA, A_CNA, A_MACH, A_XCP, AERO_TABLE
from delta_sim.vehicle.propulsion import table_bracket_from

N_AERO_COLS = AERO_TABLE.size
if A_MACH != 0:  # not an assert: it must hold under python -O too
    raise ImportError("delta_sim.vehicle.aero: the table lookups bracket on column 0; A_MACH is not 0")


@kernel
def aero_coefficients(mach, table, n):
    """(C_A, C_N_alpha per rad, x_cp m) at Mach ``mach`` from ``table[:n]``, linear in Mach,
    held beyond the ends (one bisection for the three columns)."""
    ca, cna, xcp, _ = aero_coefficients_from(mach, table, n, -1)
    return ca, cna, xcp


@kernel(inline=True)
def aero_coefficients_from(mach, table, n, guess):
    """:func:`aero_coefficients` from the Mach segment ``guess``
    (:func:`delta_sim.vehicle.propulsion.table_bracket_from`); also returns the segment's
    first row, the next call's guess. Inlined into its caller (numba's inliner): a call from
    :func:`delta_sim.dynamics.vehicle_rhs.vehicle_rhs` saved and reloaded every value live
    across it, ~1 % of a flight's instructions."""
    lo, hi, w = table_bracket_from(mach, table, n, guess)
    return (table[lo, A_CA] + w * (table[hi, A_CA] - table[lo, A_CA]),
            table[lo, A_CNA] + w * (table[hi, A_CNA] - table[lo, A_CNA]),
            table[lo, A_XCP] + w * (table[hi, A_XCP] - table[lo, A_XCP]), lo)


def aero_table(model) -> np.ndarray:
    """(n, 4) array (mach, ca, cn_alpha, xcp) from a vehicle model."""
    a = model.aero
    return np.column_stack([a.mach, a.ca, a.cn_alpha_per_rad, a.xcp_m]).astype(float)
