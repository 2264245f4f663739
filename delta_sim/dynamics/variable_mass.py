"""Variable-mass terms of a burning rigid body: the compiled kernels the flight core calls.

Derivation and definitions: docs/vehicle_variable_mass.md (after W. T. Thomson,
*Introduction to Space Dynamics*, Wiley 1961 (Dover 1986), its rocket (variable-mass)
dynamics; P. H. Zipfel, *Modeling and Simulation of Aerospace Vehicle Dynamics*, 2nd ed.,
AIAA 2007, its variable-mass body treatment; the control-volume form of L. Meirovitch,
"General motion of a variable-mass flexible rocket with internal flow", J. Spacecraft and
Rockets 7 (2), 1970). The derivation here is our own, from momentum conservation of body +
internal flow + exhaust, and is verified by the tests, not by term-by-term comparison with
those texts.

Notation (body axes, SI): omega the body rate; mdot > 0 the mass flow leaving through the
nozzle exit; rho_e = x_exit - x_cm the exit centre relative to the current centre of mass;
u_e the exhaust velocity relative to the structure at the exit (along -x for an aligned
nozzle); r_n the exit radius (a uniform disc normal to body x).

Equations of the body, with V the velocity of the *material point* at the centre of mass,
h = I omega its angular momentum about the c.m. (eqs VM1-VM4 of the doc):

    m dV/dt      = C (F_ext - mdot u_e - mdot omega x rho_e)                      (VM1)
    dR/dt        = V + C cdot             (c.m. moving through the structure)      (VM2)
    I domega/dt  = M_ext - omega x I omega - Idot omega + M_jet - mdot rho_e x u_e (VM3)
    M_jet        = -mdot [rho_e x (omega x rho_e) + J_e omega],
    J_e          = r_n^2 diag(1/2, 1/4, 1/4)                                       (VM4)

(-mdot u_e is the thrust and -mdot rho_e x u_e its moment, which the core already applies.)
Propellant drawn from a station rho_p (a tank outlet) reaches the exit through a steady
internal flow, which adds (VM5) ``feed_flow_force`` to (VM1) and (VM6) ``feed_flow_moment``
to (VM3); cdot = mdot (c - x_p) / m then.

**One copy.** These are the only implementation of the formulas: ``@kernel`` functions of
scalar components (vectors passed as their x, y, z; results returned as tuples).
:func:`delta_sim.dynamics.vehicle_rhs.vehicle_rhs`, whose exit, tank outlets and c.m. lie on
the body x axis, calls :func:`on_axis_terms` when the vehicle's ``dynamics.variable_mass``
switch is on: the general forms' reduction to that axis, derived from them (its docstring)
and held equal to them by ``tests/test_variable_mass.py`` (the general forms spent ~14 M
instructions of a booster flight multiplying zeros). ``tests/test_variable_mass.py`` calls
the general forms from
Python for its free-space reference integration (general, off-axis exit and tank) and its
closed forms. The identity "the body loses angular momentum exactly as the jet carries it
away" holds for these equations: the tests check it against the angular momentum of body +
internal flow + exhaust about a fixed point, with the centre of mass drifting along and
across the structure, for propellant consumed at the exit and drawn from a tank 3 m forward
and off-axis (the residual converges as h^4, RK4 truncation), and on the production path
(the compiled RHS, ``tests/test_variable_mass_flight.py``).
"""

from __future__ import annotations

from delta_sim._jit import kernel


@kernel
def exit_disc_inertia_per_mass(exit_radius_m):
    """``(J_x, J_t)`` of (VM4): J_e = diag(J_x, J_t, J_t), the second moments per unit mass
    of a uniform exit disc about its centre, int (|d|^2 1 - d d^T) dA / A =
    r_n^2 diag(1/2, 1/4, 1/4) (body x normal to the disc)."""
    r2 = exit_radius_m * exit_radius_m
    return 0.5 * r2, 0.25 * r2


@kernel
def jet_damping_moment(wx, wy, wz, mdot_kg_s, rx, ry, rz, exit_radius_m):
    """Jet-damping moment (VM4), N m, body axes: minus the rate at which the exhaust carries
    away the angular momentum of the body's rotation about the c.m.,

        M_jet = -mdot [rho_e x (omega x rho_e) + J_e omega]

    (omega = (wx, wy, wz), rho_e = (rx, ry, rz)). For rho_e = (-l, 0, 0):
    M_jet = -mdot (r_n^2/2 p, (l^2 + r_n^2/4) q, (l^2 + r_n^2/4) r): a damping of the
    transverse rates by mdot l^2 (Thomson 1961) and of roll by mdot r_n^2/2.
    """
    jx, jt = exit_disc_inertia_per_mass(exit_radius_m)
    # v = omega x rho, then rho x v (the nested form: no cancellation for an axial exit)
    vx = wy * rz - wz * ry
    vy = wz * rx - wx * rz
    vz = wx * ry - wy * rx
    return (-mdot_kg_s * ((ry * vz - rz * vy) + jx * wx),
            -mdot_kg_s * ((rz * vx - rx * vz) + jt * wy),
            -mdot_kg_s * ((rx * vy - ry * vx) + jt * wz))


@kernel
def jet_coriolis_force(wx, wy, wz, mdot_kg_s, rx, ry, rz):
    """The variable-mass force of (VM1) besides the thrust, N, body axes: -mdot omega x rho_e
    (the exhaust leaves with the rotation velocity of the exit)."""
    return (-mdot_kg_s * (wy * rz - wz * ry),
            -mdot_kg_s * (wz * rx - wx * rz),
            -mdot_kg_s * (wx * ry - wy * rx))


@kernel
def feed_flow_force(wx, wy, wz, mdot_kg_s, rex, rey, rez, rpx, rpy, rpz):
    """Force of the steady internal flow from a propellant station rho_p (tank outlet, feed
    line start) to the exit rho_e, N, body axes (VM5): -mdot omega x (rho_e - rho_p), the
    rotation of the internal flow's momentum q = mdot (rho_e - rho_p). With the jet's own
    -mdot omega x rho_e it makes the classical Coriolis force -mdot omega x (2 rho_e - rho_p)."""
    return jet_coriolis_force(wx, wy, wz, mdot_kg_s, rex - rpx, rey - rpy, rez - rpz)


@kernel
def feed_flow_moment(wx, wy, wz, mdot_kg_s, rex, rey, rez, rpx, rpy, rpz, cdx, cdy, cdz, mass_kg):
    """Moment of the steady straight internal flow from rho_p to rho_e, N m, body axes (VM6):
    with h_int = mdot rho_p x rho_e (its angular momentum about the c.m.),

        M_int = -omega x h_int - dh_int/dt + (mdot / m) rho_p x q,   q = mdot (rho_e - rho_p),
        dh_int/dt = -mdot (cdot x rho_e + rho_p x cdot)

    (cdot = (cdx, cdy, cdz) the c.m. rate through the structure). Zero when the tank outlet
    and the exit lie on one line through the c.m. (the axisymmetric vehicle); the last two
    terms are of order mdot^2 / m."""
    m = mdot_kg_s
    hx = m * (rpy * rez - rpz * rey)
    hy = m * (rpz * rex - rpx * rez)
    hz = m * (rpx * rey - rpy * rex)
    # dh_int/dt = -mdot (cdot x rho_e + rho_p x cdot) = -mdot (cdot x (rho_e - rho_p))
    dx = rex - rpx
    dy = rey - rpy
    dz = rez - rpz
    hdx = -m * (cdy * dz - cdz * dy)
    hdy = -m * (cdz * dx - cdx * dz)
    hdz = -m * (cdx * dy - cdy * dx)
    # (mdot / m) rho_p x q with q = mdot (rho_e - rho_p)
    k = m * m / mass_kg
    return (-(wy * hz - wz * hy) - hdx + k * (rpy * dz - rpz * dy),
            -(wz * hx - wx * hz) - hdy + k * (rpz * dx - rpx * dz),
            -(wx * hy - wy * hx) - hdz + k * (rpx * dy - rpy * dx))


@kernel
def on_axis_terms(wx, wy, wz, mdot_kg_s, exit_x_m, feed_x_m, exit_radius_m):
    """(VM1, VM4-VM6) for an exit at ``rho_e = (exit_x_m, 0, 0)`` and propellant drawn from
    ``rho_p = (feed_x_m, 0, 0)`` (both relative to the c.m.; several tanks: the flow-weighted
    station, as the forces are linear in rho_p), the c.m. rate ``cdot`` along x:
    ``(fx, fy, fz, mx, my, mz)``, the sums :func:`jet_coriolis_force` +
    :func:`feed_flow_force` and :func:`jet_damping_moment` + :func:`feed_flow_moment` there.

    On the axis ``omega x rho = l (0, omega_z, -omega_y)`` and ``rho x (omega x rho) =
    l^2 (0, omega_y, omega_z)``, so the force is the classical Coriolis force
    ``-mdot omega x (2 rho_e - rho_p) = mdot (2 l_e - l_p) (0, -omega_z, omega_y)``, the
    jet damping ``-mdot (J_x omega_x, (l_e^2 + J_t) omega_y, (l_e^2 + J_t) omega_z)``, and
    the internal flow's moment (VM6) is zero (every cross product of two axial vectors is).
    """
    jx, jt = exit_disc_inertia_per_mass(exit_radius_m)
    c = mdot_kg_s * (2.0 * exit_x_m - feed_x_m)
    d = -mdot_kg_s * (exit_x_m * exit_x_m + jt)
    return 0.0, -c * wz, c * wy, -mdot_kg_s * jx * wx, d * wy, d * wz

