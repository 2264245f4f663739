"""The five slosh models as compiled scalar kernels with one interface.

Every model is the lateral dynamics of one slosh mass with state ``(y, z, ydot, zdot)``
(metres, m/s) in the tank's lateral plane, forced by ``u = (u_y, u_z)``: the lateral
acceleration the tank imposes in the tank frame (the d'Alembert term of Eq 21), so a base
moving as ``X0 cos(Omega t)`` along y gives ``u = (X0 Omega^2 cos(Omega t), 0)``.

Models (the names, ids and capabilities are declared once, in :mod:`delta_sim.slosh.registry`;
ids are plain ints so that compiled code can dispatch on them):

``SPRING`` (0)      "spring": linear spring-mass-damper, the slosh part of Eq 7.
``PENDULUM`` (1)    "pendulum": linearised pendulum, two independent axes, ``p^2 = g/L``.
``SPHERICAL`` (2)   "spherical": exact spherical pendulum of length ``L = g/omega^2`` (planar
                    case: Eq 8).
``BAUER_EQ20`` (3)  "bauer_eq20": Bauer paraboloid model, Eq 20 (isotropic damping ``zeta_r``).
``BAUER`` (4)       "bauer" (synonym "bauer_split"): improved Bauer model with split
                    radial/tangential damping, Eqs 22-27.

Parameters are passed as scalars (omega [rad/s], gbar [m/s^2], zeta_r, zeta_t, alpha_s,
radius [m]) so that the 6-DoF right-hand side can call the kernels with values it has just
recomputed from the fill level and acceleration. The linear models use ``zeta_r`` (the
damping a planar wave through the tank axis sees, which is what linear autopilot analysis
uses); the nonlinear axisymmetric models split it (Eq 26). All derivations: docs/models.md.

Every kernel is a compiled ``delta_sim._jit.kernel``; all but ``_split_damping`` are also
callable from Python.
"""

from __future__ import annotations

import math

from delta_sim._jit import kernel
from delta_sim.slosh import registry as _registry
from delta_sim.slosh.registry import BAUER, BAUER_EQ20, PENDULUM, SPHERICAL, SPRING

#: Every model name (canonical and synonyms: "bauer_split" means "bauer") -> kernel id
#: (:func:`delta_sim.slosh.registry.model_ids`).
MODEL_IDS = _registry.model_ids()
#: The canonical name of each model id.
MODEL_NAMES = {m.id: m.name for m in _registry.MODELS}

#: Regularisation of the radial projector of Eq 26 at the tank axis (docs/models.md):
#: ``P = (d d^T + tau^2 v v^T) / (r^2 + tau^2 |v|^2 + r_eps^2)`` with ``tau = TAU_REL / omega``.
#: Far from the axis (r >> tau |v|) P is Eq 26's ``d d^T / r^2`` to O((tau |v| / r)^2); on a
#: path through the axis d and v are parallel, so P is exactly the radial projector there too,
#: with no stiff layer for a fixed-step integrator to trip over. r_eps only avoids 0/0 at rest.
TAU_REL = 1.0e-4
R_EPS_REL = 1.0e-9

#: Spherical pendulum: the Cartesian coordinates (y, z) describe the lower hemisphere only.
#: A state with r >= L is outside the model and yields NaN accelerations (a failure the
#: caller detects as a non-finite state; nothing is clipped).


@kernel
def model_stiffness(model, omega, gbar):
    """Curvature ``k`` of the surface the slosh mass moves on, 1/m.

    Bauer: ``k = C_s / a = omega^2 / gbar`` (Eq 16), the paraboloid ``x = k r^2 / 2``.
    Spherical pendulum: ``1 / L`` with ``L = gbar / omega^2`` (the paraboloid osculates it).
    Linear models: 0 (the mass moves in a plane).
    """
    if model == BAUER_EQ20 or model == BAUER or model == SPHERICAL:
        return omega * omega / gbar
    return 0.0


@kernel(inline=True)
def sphere_s2(L, r2):
    """``L^2 - r^2`` of the spherical pendulum (the squared height of its pivot above the mass),
    0 where ``r^2 >= L^2`` (on or outside the hemisphere, where the kernels answer NaN). The
    comparison comes before the subtraction: written as one expression, ``L * L - r2`` would
    be one fused multiply-add (delta_sim._jit), and at r = L to the last bit it would be L^2's
    rounding error, of either sign. One expression for every kernel that needs it, so that
    they agree on the boundary."""
    L2 = L * L
    if r2 >= L2:
        return 0.0
    return L2 - r2


@kernel(python_entry=False)
def _split_damping(y, z, yd, zd, py, pz, zeta_r, zeta_t, omega, radius):
    """``R_d p`` of Eq 26 for a vector p, with the regularised radial projector P.

    ``R_d = zeta_t I + (zeta_r - zeta_t) P`` (Eq 26 is this with ``P = d d^T / r^2``); smooth
    everywhere and exactly ``zeta I`` (Eq 20) when zeta_r == zeta_t. P's numerator and
    denominator are multiplied by ``omega^2`` (``tau^2 omega^2 = TAU_REL^2``): the same P
    without the division ``tau = TAU_REL / omega`` on the flight's chain of dependent
    operations (docs/vehicle.md section 8).
    """
    w2 = omega * omega
    tau2w2 = TAU_REL * TAU_REL  # tau^2 omega^2
    r_eps = R_EPS_REL * radius
    den = w2 * (y * y + z * z + r_eps * r_eps) + tau2w2 * (yd * yd + zd * zd)
    q = (zeta_r - zeta_t) / den
    cd = q * w2 * (y * py + z * pz)
    cv = q * tau2w2 * (yd * py + zd * pz)
    return zeta_t * py + cd * y + cv * yd, zeta_t * pz + cd * z + cv * zd


@kernel(inline=True)
def bauer_shared(model, y, z, omega, gbar):
    """``(k, c)``: what the Bauer kernels share at one state, computed once by a caller that
    needs several of them (the vehicle's coupling, ``tank_forcing``) and passed to their
    ``*_with`` forms. ``k = omega^2 / gbar`` (``C_s / a``, the paraboloid's curvature, Eq 16)
    and ``c = k^2 / (1 + k^2 r^2)`` (Sherman-Morrison's factor for the metric ``I + k^2 delta
    delta^T``); ``(0, 0)`` for the spring, the pendulum and the spherical pendulum, which do not
    use them (every other id takes :func:`slosh_accel`'s Bauer branch, as before). Each kernel
    would otherwise divide for them itself: k four times and c twice, six divisions per tank and
    evaluation where two are distinct, behind each kernel's model branches, where LLVM cannot
    merge them when the model is a run-time value (docs/vehicle.md section 8, fifteenth pass).
    The same expressions as the kernels had, so the same bits."""
    if model == SPRING or model == PENDULUM or model == SPHERICAL:
        return 0.0, 0.0
    k = omega * omega / gbar
    k2 = k * k
    return k, k2 / (1.0 + k2 * (y * y + z * z))


@kernel(inline=True)
def slosh_accel(model, y, z, yd, zd, uy, uz, omega, gbar, zeta_r, zeta_t, alpha, radius):
    """Relative acceleration ``(ydd, zdd)`` of the slosh mass, m/s^2."""
    kb, cb = bauer_shared(model, y, z, omega, gbar)
    return slosh_accel_with(model, y, z, yd, zd, uy, uz, omega, gbar, zeta_r, zeta_t, alpha, radius, kb, cb)


@kernel(inline=True)
def slosh_accel_with(model, y, z, yd, zd, uy, uz, omega, gbar, zeta_r, zeta_t, alpha, radius, kb, cb):
    """:func:`slosh_accel` given :func:`bauer_shared`'s ``(kb, cb)`` at the same state."""
    w2 = omega * omega
    if model == SPRING or model == PENDULUM:
        # Spring: k = m omega^2. Pendulum: p^2 = g/L = omega^2 (Eq 1 with Eq 5), y = L theta.
        c = 2.0 * zeta_r * omega
        return -w2 * y - c * yd + uy, -w2 * z - c * zd + uz
    r2 = y * y + z * z
    dv = y * yd + z * zd  # delta . delta_dot
    vv = yd * yd + zd * zd  # |delta_dot|^2
    if model == SPHERICAL:
        L = gbar / w2
        s2 = sphere_s2(L, r2)
        if s2 <= 0.0:
            return math.nan, math.nan
        s = math.sqrt(s2)
        cm = 1.0 / s2  # metric M = I + cm delta delta^T
        # generalised damping force on the 3-D velocity, split as Eq 26
        my = yd + cm * dv * y
        mz = zd + cm * dv * z
        dy_, dz_ = _split_damping(y, z, yd, zd, my, mz, zeta_r, zeta_t, omega, radius)
        f = vv * cm + dv * dv * cm * cm + w2 * L / s
        by = -f * y - 2.0 * omega * dy_ + uy
        bz = -f * z - 2.0 * omega * dz_ + uz
        fac = cm / (1.0 + cm * r2)
    else:
        k2 = kb * kb  # (C_s / a)^2 = omega^4 / gbar^2
        my = yd + k2 * dv * y  # Eq 22: paraboloid-relative velocity
        mz = zd + k2 * dv * z
        if model == BAUER_EQ20:
            dy_ = zeta_r * my
            dz_ = zeta_r * mz
        else:
            dy_, dz_ = _split_damping(y, z, yd, zd, my, mz, zeta_r, zeta_t, omega, radius)
        f = w2 + k2 * vv + w2 * alpha / (radius * radius) * r2
        by = -f * y - 2.0 * omega * dy_ + uy
        bz = -f * z - 2.0 * omega * dz_ + uz
        fac = cb
    # Sherman-Morrison: (I + c d d^T)^-1 b = b - c d (d.b) / (1 + c r^2) with the metric's
    # c = cm (the spherical pendulum's above; Bauer's k^2, whose factor is bauer_shared's c):
    # the factor depends on the state alone, off the chain through by, bz (docs/vehicle.md
    # section 8)
    sm = (y * by + z * bz) * fac
    return by - sm * y, bz - sm * z


@kernel
def slosh_axial(model, y, z, yd, zd, ydd, zdd, omega, gbar):
    """Axial position and acceleration ``(x, xdd)`` of the mass relative to its rest point.

    Positive along +x (toward the thrust direction, i.e. up against the apparent gravity).
    Bauer: the paraboloid ``x = k r^2 / 2``; spherical pendulum: ``x = L - sqrt(L^2 - r^2)``;
    linear models move in the lateral plane (x = 0).
    """
    kb, _ = bauer_shared(model, y, z, omega, gbar)
    return slosh_axial_with(model, y, z, yd, zd, ydd, zdd, omega, gbar, kb)


@kernel
def slosh_axial_with(model, y, z, yd, zd, ydd, zdd, omega, gbar, kb):
    """:func:`slosh_axial` given :func:`bauer_shared`'s ``kb`` at the same state."""
    r2 = y * y + z * z
    dv = y * yd + z * zd
    vv = yd * yd + zd * zd
    da = y * ydd + z * zdd
    if model == BAUER_EQ20 or model == BAUER:
        return 0.5 * kb * r2, kb * (vv + da)
    if model == SPHERICAL:
        L = gbar / (omega * omega)
        s2 = sphere_s2(L, r2)
        if s2 <= 0.0:
            return math.nan, math.nan
        s = math.sqrt(s2)
        # x = L - s ;  xdd = -sdd,  s sdd = -(vv + da) - sd^2,  sd = -dv / s
        return L - s, (vv + da) / s + dv * dv / (s2 * s)
    return 0.0, 0.0


@kernel
def slosh_energy(model, y, z, yd, zd, omega, gbar, alpha, radius):
    """Mechanical energy per unit slosh mass (kinetic + potential), J/kg.

    The potential is measured from the rest state in the apparent gravity gbar; forcing work
    is not included. Conserved by every model when zeta = 0 and u = 0.
    """
    w2 = omega * omega
    r2 = y * y + z * z
    vv = yd * yd + zd * zd
    dv = y * yd + z * zd
    if model == SPRING or model == PENDULUM:
        return 0.5 * vv + 0.5 * w2 * r2
    if model == SPHERICAL:
        L = gbar / w2
        s2 = sphere_s2(L, r2)
        if s2 <= 0.0:
            return math.nan
        return 0.5 * vv + 0.5 * dv * dv / s2 + gbar * (L - math.sqrt(s2))
    k2 = (w2 / gbar) ** 2
    return 0.5 * vv + 0.5 * k2 * dv * dv + 0.5 * w2 * r2 + 0.25 * w2 * alpha * r2 * r2 / (radius * radius)


@kernel
def slosh_tank_force(model, mass, y, z, yd, zd, ydd, zdd, uy, uz, omega, gbar):
    """Force the slosh mass exerts on the tank, N, in tank axes ``(x, y, z)``.

    ``F = m (g_app - a_rel)`` with the apparent acceleration ``g_app = (-gbar, u_y, u_z)``,
    acting at the mass's current position. Laterally this is ``m (u - delta_dd)``, e.g.
    ``k y + c ydot`` for the spring; axially the weight in gbar plus the inertia of the
    mass's rise along the paraboloid or sphere. For the pendulum the resultant is the rod
    force at the pivot; applied at the mass it gives the same moment (docs/models.md).
    """
    _, xdd = slosh_axial(model, y, z, yd, zd, ydd, zdd, omega, gbar)
    return mass * (-gbar - xdd), mass * (uy - ydd), mass * (uz - zdd)


@kernel
def angular_momentum_axial(y, z, yd, zd):
    """Angular momentum per unit mass about the tank axis, ``y zdot - z ydot``, m^2/s."""
    return y * zd - z * yd
