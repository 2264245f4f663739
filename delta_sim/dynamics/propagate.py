"""Fixed-step RK4 over a batch of N vehicles, the flight computer, and the recorder.

:func:`propagate` advances every still-running vehicle of a batch by up to ``n_chunk`` steps
in one compiled call (call it repeatedly to show progress). Each vehicle's arithmetic uses
only its own rows of the arrays, and time is ``step * dt`` (never accumulated), so a
vehicle's result is bit-identical whatever its batch-mates and whatever the chunking.
:func:`propagate_batch` takes the same arguments and leaves every vehicle in the same state,
bit for bit, with the vehicles of a batch in lock-step: each RK4 stage of up to LANES of them
is one call of :func:`delta_sim.dynamics.vehicle_rhs.vehicle_rhs_lanes`, whose coupled core
LLVM vectorises across the vehicles (docs/vehicle.md section 8, eleventh pass).

Flight computer (every ``ap_every`` steps, i.e. at the autopilot rate, before the step):
guidance -> commanded attitude; attitude error from the error quaternion; the discrete
law x[k+1] = A x[k] + B e[k], u[k] = C x[k] + D e[k]; u held (zero-order hold) until the
next sample. The actuators (continuous, in the RHS) follow the held command.

A record evaluates the RHS (RHS_FULL) at the state it records, the start of the next step;
that step's first RK4 stage takes it instead of evaluating the RHS again (with the three
actuator rates recomputed when the flight computer has changed the commands in between:
the only place the commands enter the RHS), which is the same bit for bit.

A flight ends at its last step (``n_total``, the last one ``h_last`` long) or, when the
flight computer's cut-off time ``DISC[D_T_CUT]`` (closed-loop guidance) falls inside a step,
at the cut-off, with that step shortened to end there (DONE).

Status codes (``status``): RUNNING, DONE, NONFINITE, LIMITS; ``fail_code`` says which state
element went non-finite or which limit was crossed (LIM_*).
"""

from __future__ import annotations

import math

import numpy as np

from delta_sim._jit import kernel
from delta_sim.dynamics.kinematics import quat_multiply
from delta_sim.environment.frames import quat_from_dcm
from delta_sim.dynamics.vehicle_rhs import (
    RHS_STAGE, actuator_rates, vehicle_rhs, vehicle_rhs_full, vehicle_rhs_lanes,
)
from delta_sim.integrate import rk4_step
from delta_sim.kernel_interface import (
    D_CMD_PITCH, D_CMD_ROLL, D_CMD_YAW, DISC_RECORDED, GIMBAL_PITCH, GIMBAL_YAW, ROLL_TORQUE, D_ERR_PITCH, D_ERR_ROLL, D_ERR_YAW, D_STEER_DIR, D_STEER_T, D_T_CUT, D_UPFG_GUID, D_X0, DG_ALT,
    DG_BAD_TANK, GUID_NONE, GUID_TABLE, GUID_UPFG, P_ROLL_REF, P_STEER_RATE, N_AP_IN, N_AP_OUT, P_ALT_FLOOR, P_AP_NSCHED, P_AP_NX, P_ATT_ERR_MAX, P_DR_X,
    P_DR_Y, P_DR_Z, P_EARTH_RATE, P_GUID_MODE, P_KICK, P_N_MAN, P_N_PITCH, P_QL0, P_QL1, P_QL2,
    P_QL3, P_T_KICK, P_T_RISE, P_UP_X, P_UP_Y, P_UP_Z, POS, QUAT, RATE, VEL, LANES, P_N_TANKS,
)
from delta_sim.vehicle.propulsion import table_interp

RUNNING = 0
DONE = 1
NONFINITE = 2
LIMITS = 3

#: fail_code of a NONFINITE run whose cause is tank k's slosh kernel: TANK_FAIL + k
TANK_FAIL = 1000
LIM_GROUND = 1  #: the vehicle went below the ground (altitude < P_ALT_FLOOR after t = 1 s)
LIM_ATTITUDE = 2  #: attitude error above P_ATT_ERR_MAX: loss of control
LIM_GUIDANCE = 3  #: closed-loop guidance found no solution at ignition (delta_sim.ascent)


@kernel(refcount=False)
def guidance(t, s, P, pitch, man):
    """Commanded (pitch-over from vertical rad, pitch offset rad, yaw offset rad) at time t.

    Gravity turn: vertical rise to T_RISE, linear kick to KICK over T_KICK, then the larger
    of KICK and the Earth-relative velocity's angle from the launch vertical in the launch
    plane (the attitude follows the velocity: a zero-lift turn). Table: linear in time.
    Manoeuvres add step or doublet offsets (+pitch = nose up about body y, +yaw about body z).
    """
    mode = int(P[P_GUID_MODE])
    if mode == GUID_TABLE:
        phi = table_interp(t, pitch, int(P[P_N_PITCH]), 1)
    elif mode == GUID_NONE:
        phi = 0.0  # hold the reference (initial) attitude
    else:
        t1 = P[P_T_RISE]
        if t < t1:
            phi = 0.0
        elif t < t1 + P[P_T_KICK]:
            phi = P[P_KICK] * (t - t1) / P[P_T_KICK]
        else:
            we = P[P_EARTH_RATE]
            vx = s[VEL] + we * s[POS + 1]
            vy = s[VEL + 1] - we * s[POS]
            vz = s[VEL + 2]
            vu = vx * P[P_UP_X] + vy * P[P_UP_Y] + vz * P[P_UP_Z]
            vd = vx * P[P_DR_X] + vy * P[P_DR_Y] + vz * P[P_DR_Z]
            phi = max(P[P_KICK], math.atan2(vd, vu))
    dp = 0.0
    dyw = 0.0
    for j in range(int(P[P_N_MAN])):
        t0 = man[j, 2]
        dur = man[j, 4]
        if t0 <= t < t0 + dur:
            amp = man[j, 3]
            if man[j, 1] == 1.0 and t >= t0 + 0.5 * dur:
                amp = -amp
            if man[j, 0] == 0.0:
                dp += amp
            else:
                dyw += amp
    return phi, dp, dyw


@kernel(refcount=False)
def upfg_attitude(t, P, disc):
    """Commanded attitude (quaternion body -> ECI) of closed-loop guidance: body x along the
    thrust direction of the linear-tangent law (G1) from the steering the last guidance cycle
    wrote into ``disc`` (docs/guidance.md), turned from the last commanded direction at no more
    than ``P_STEER_RATE`` (the flight software's steering-rate limit: at ignition the law's
    first direction can be several degrees from the attitude at staging), body y the
    projection of ``P_ROLL_REF`` normal to it (the orbit-plane normal the first stage's body y
    lay along), z = x cross y."""
    g = D_UPFG_GUID
    dt = t - disc[g + 6]
    x0 = disc[g] + disc[g + 3] * dt
    x1 = disc[g + 1] + disc[g + 4] * dt
    x2 = disc[g + 2] + disc[g + 5] * dt
    n = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    x0 /= n
    x1 /= n
    x2 /= n
    d0 = disc[D_STEER_DIR]
    d1 = disc[D_STEER_DIR + 1]
    d2 = disc[D_STEER_DIR + 2]
    if d0 * d0 + d1 * d1 + d2 * d2 > 0.0:  # rate-limit the turn from the last command
        c = min(1.0, max(-1.0, d0 * x0 + d1 * x1 + d2 * x2))
        ang = math.acos(c)
        lim = P[P_STEER_RATE] * (t - disc[D_STEER_T])
        if ang > lim and ang > 0.0:  # slerp from d toward x by lim
            s_ = math.sin(ang)
            a = math.sin(ang - lim) / s_
            b = math.sin(lim) / s_
            x0 = a * d0 + b * x0
            x1 = a * d1 + b * x1
            x2 = a * d2 + b * x2
            n = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
            x0 /= n
            x1 /= n
            x2 /= n
    disc[D_STEER_DIR] = x0
    disc[D_STEER_DIR + 1] = x1
    disc[D_STEER_DIR + 2] = x2
    disc[D_STEER_T] = t
    r0 = P[P_ROLL_REF]
    r1 = P[P_ROLL_REF + 1]
    r2 = P[P_ROLL_REF + 2]
    d = r0 * x0 + r1 * x1 + r2 * x2
    y0 = r0 - d * x0
    y1 = r1 - d * x1
    y2 = r2 - d * x2
    n = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    y0 /= n
    y1 /= n
    y2 /= n
    z0 = x1 * y2 - x2 * y1
    z1 = x2 * y0 - x0 * y2
    z2 = x0 * y1 - x1 * y0
    # columns of C (body -> ECI) are the body axes in ECI
    return quat_from_dcm(x0, y0, z0, x1, y1, z1, x2, y2, z2)


@kernel(refcount=False)
def flight_computer(t, s, P, pitch, man, ap_t, ap_m, disc):
    """One flight-computer sample: guidance, error, discrete autopilot; updates ``disc``.

    Attitude error (roll, pitch, yaw) rad, body axes: 2 sgn(qe0) qe_vec, qe = conj(q_cmd) q
    (written out here rather than as a separate compiled function: one function fewer to
    compile on a cold start)."""
    if int(P[P_GUID_MODE]) == GUID_UPFG:
        c0, c1, c2, c3 = upfg_attitude(t, P, disc)
    else:
        phi, dp, dyw = guidance(t, s, P, pitch, man)
        th = -phi + dp
        a0, a1, a2, a3 = quat_multiply(P[P_QL0], P[P_QL1], P[P_QL2], P[P_QL3],
                                       math.cos(0.5 * th), 0.0, math.sin(0.5 * th), 0.0)
        c0, c1, c2, c3 = quat_multiply(a0, a1, a2, a3, math.cos(0.5 * dyw), 0.0, 0.0, math.sin(0.5 * dyw))
    e0, e1, e2, e3 = quat_multiply(c0, -c1, -c2, -c3, s[QUAT], s[QUAT + 1], s[QUAT + 2], s[QUAT + 3])
    sg = 2.0 if e0 >= 0.0 else -2.0
    ex = sg * e1
    ey = sg * e2
    ez = sg * e3
    e = (ex, ey, ez, s[RATE], s[RATE + 1], s[RATE + 2])
    ns = int(P[P_AP_NSCHED])
    j = 0
    for i in range(ns):
        if ap_t[i] <= t:
            j = i
    nx = int(P[P_AP_NX])
    row = ap_m[j]
    oa = 0
    ob = nx * nx
    oc = ob + nx * N_AP_IN
    od = oc + N_AP_OUT * nx
    for o in range(N_AP_OUT):
        acc = 0.0
        for c in range(nx):
            acc += row[oc + o * nx + c] * disc[D_X0 + c]
        for c in range(N_AP_IN):
            acc += row[od + o * N_AP_IN + c] * e[c]
        disc[D_CMD_PITCH + o] = acc
    # x[k+1] = A x[k] + B e[k]  (new states in a scratch area after the current ones)
    for r in range(nx):
        acc = 0.0
        for c in range(nx):
            acc += row[oa + r * nx + c] * disc[D_X0 + c]
        for c in range(N_AP_IN):
            acc += row[ob + r * N_AP_IN + c] * e[c]
        disc[D_X0 + nx + r] = acc
    for r in range(nx):
        disc[D_X0 + r] = disc[D_X0 + nx + r]
    disc[D_ERR_ROLL] = ex
    disc[D_ERR_PITCH] = ey
    disc[D_ERR_YAW] = ez


@kernel(refcount=False, python_entry=False)
def _record(t, x, disc, diag, rec, r):
    """Recorded sample ``r`` (t, state, diag, disc[0:DISC_RECORDED]) into column r of one
    vehicle's record ``rec`` (record_size, K); the caller has just evaluated
    :func:`vehicle_rhs_full` at (t, x) to fill ``diag``. (The RHS call stays with the
    caller: this function linking the RHS would compile it once more, ~0.5 s.) Column
    by column so that each channel is contiguous: :func:`delta_sim.sim.results_from` hands
    the channels out as views instead of copying ~90 of them per flight (~1.2-1.4 ms)."""
    ns = x.shape[0]
    nd = diag.shape[0]
    rec[0, r] = t
    for j in range(ns):
        rec[1 + j, r] = x[j]
    for j in range(nd):
        rec[1 + ns + j, r] = diag[j]
    for j in range(DISC_RECORDED):
        rec[1 + ns + nd + j, r] = disc[j]


@kernel(inline=True)
def _sample(t, x, p, pi, mi, ati, ami, disc):
    """The flight computer's sample at ``t`` (:func:`flight_computer`); True when the attitude
    error it found is beyond ``P_ATT_ERR_MAX`` (loss of control: the flight ends, LIMITS)."""
    flight_computer(t, x, p, pi, mi, ati, ami, disc)
    lim = p[P_ATT_ERR_MAX]
    return abs(disc[D_ERR_ROLL]) > lim or abs(disc[D_ERR_PITCH]) > lim or abs(disc[D_ERR_YAW]) > lim


@kernel(inline=True)
def _first_nonfinite(x):
    """Index of the first non-finite element of ``x``, -1 if none. (x - x is 0 for a finite x
    and NaN otherwise: one branch-free pass, and the search only when there is one.)"""
    ns = x.shape[0]
    chk = 0.0
    for j in range(ns):
        chk += x[j] - x[j]
    bad = -1
    if chk != 0.0:
        for j in range(ns):
            if not math.isfinite(x[j]):
                bad = j
                break
    return bad


@kernel(inline=True)
def _nonfinite_cause(model, t, x_prev, p, tp, tt, ae, th, wi, cp, cy, cr, out, dg, w, disc, rec_i, bad):
    """The fail code of a step from ``(t, x_prev)`` whose state came out non-finite at element
    ``bad``: re-evaluate the first stage at the (finite) state before the step
    (:func:`vehicle_rhs_full`), record it in
    the last column of ``rec_i``, and name the cause; a slosh kernel's non-finite output
    contaminates every derivative through the coupled solve, so it is checked first
    (TANK_FAIL + k), then the first non-finite derivative. ``out``: scratch of the state's
    length."""
    vehicle_rhs_full(model, t, x_prev, p, tp, tt, ae, th, wi, cp, cy, cr, out, dg, w)
    _record(t, x_prev, disc, dg, rec_i, rec_i.shape[1] - 1)
    if dg[DG_BAD_TANK] > 0:
        return TANK_FAIL + int(dg[DG_BAD_TANK]) - 1
    for j in range(x_prev.shape[0]):
        if not math.isfinite(out[j]):
            return j
    return bad


@kernel(inline=True)
def _record_sample(model, t, x, p, tp, tt, ae, th, wi, disc, out, dg, w, rec_i, n_rec, i):
    """Vehicle i's recorded sample at ``(t, x)``, when its record ``rec_i`` has room: the RHS
    (:func:`vehicle_rhs_full`, into ``out``: the next step's first stage) and the record's next
    column. Returns
    ``(recorded, ground)``, ``ground`` when the last full evaluation's altitude is below
    ``P_ALT_FLOOR`` after t = 1 s (LIM_GROUND)."""
    r = n_rec[i]  # (an int64: a literal index would compile a second _record)
    recorded = r < rec_i.shape[1]
    if recorded:
        vehicle_rhs_full(model, t, x, p, tp, tt, ae, th, wi, disc[D_CMD_PITCH], disc[D_CMD_YAW], disc[D_CMD_ROLL],
                         out, dg, w)
        _record(t, x, disc, dg, rec_i, r)
        n_rec[i] = r + 1
    return recorded, dg[DG_ALT] < p[P_ALT_FLOOR] and t > 1.0


@kernel(inline=True)
def _stage_rhs(t, x, args, out):
    """:func:`vehicle_rhs` in the argument convention of :func:`delta_sim.integrate.rk4_step`
    (inlined: the compiled step calls the RHS directly, and LLVM inlines the RHS there)."""
    model, p, tp, tt, ae, th, wi, cp, cy, cr, dg, w, mode = args
    vehicle_rhs(model, t, x, p, tp, tt, ae, th, wi, cp, cy, cr, out, dg, w, mode)


@kernel(refcount=False)
def propagate(model, X, DISC, status, fail_code, fail_t, n_done, n_total, h_last,
              P, TP, TT, aero, thr, wind, pitch, man, ap_t, ap_m,
              dt, ap_every, rec_every, n_chunk, rec, n_rec, ws, diag, rk):
    """Advance each running vehicle by up to ``n_chunk`` RK4 steps (see the module docstring).

    X (N, NS) states, DISC (N, ND) flight-computer states, status/fail_code (N,) int,
    fail_t (N,) s, n_done/n_total (N,) int steps, h_last (N,) the last step's length, s
    (shorter when the end time is not a multiple of dt); rec (N, NR, K) recorded samples (one column each)
    (t, state, diag, disc[0:DISC_RECORDED]), n_rec (N,) samples used; ws (N, W), diag (N, NDG) scratch
    (ws zeros before a vehicle's first step); rk (6, NS) scratch (the RK4 stages).

    Compiled without numba's reference counting (``_nrt=False``, as the functions it calls
    in the loop): it allocates nothing, and the atomic reference-count updates of the views
    and array arguments were a fifth of the flight's time.
    """
    n = X.shape[0]
    ns = X.shape[1]
    # the RHS mode as a run-time int64: one compiled RHS, not one per literal value
    stage = np.int64(RHS_STAGE)
    k1 = rk[0]
    k2 = rk[1]
    k3 = rk[2]
    k4 = rk[3]
    xt = rk[4]
    x_prev = rk[5]
    for i in range(n):
        if status[i] != RUNNING:
            continue
        x = X[i]
        disc = DISC[i]
        p = P[i]
        tp = TP[i]
        tt = TT[i]
        ae = aero[i]
        th = thr[i]
        wi = wind[i]
        w = ws[i]
        dg = diag[i]
        pi = pitch[i]
        mi = man[i]
        ati = ap_t[i]
        ami = ap_m[i]
        # the step whose first RK4 stage k1 already holds: a record evaluates the RHS at the
        # state it records, which is the next step's start (RHS_FULL computes the ds of
        # RHS_STAGE, and the memo it leaves in ws is a function of its keys), at the same t
        # when ``t + h`` is bitwise the next step's ``step * dt``: -1 when k1 holds nothing of
        # this vehicle's (rk is shared by the batch)
        k1_at = -1
        if n_done[i] == 0 and n_rec[i] == 0:
            flight_computer(0.0, x, p, pi, mi, ati, ami, disc)
            recorded, _ = _record_sample(model, 0.0, x, p, tp, tt, ae, th, wi, disc, k1, dg, w, rec[i], n_rec, i)
            if recorded:
                k1_at = 0
        stop = min(n_done[i] + n_chunk, n_total[i])
        step = n_done[i]
        while step < stop:
            t = step * dt
            if step % ap_every == 0 and step > 0:
                if _sample(t, x, p, pi, mi, ati, ami, disc):
                    status[i] = LIMITS
                    fail_code[i] = LIM_ATTITUDE
                    fail_t[i] = t
                    break
            h = dt if step < n_total[i] - 1 else h_last[i]
            cut = disc[D_T_CUT] < t + h  # engine cut-off in this step: shorten it to end there
            if cut:
                h = disc[D_T_CUT] - t
                if h <= 0.0:
                    status[i] = DONE
                    break
            cp = disc[D_CMD_PITCH]
            cy = disc[D_CMD_YAW]
            cr = disc[D_CMD_ROLL]
            given = k1_at == step
            if given:  # the commands enter the RHS only here: the flight computer may have changed them
                k1[GIMBAL_PITCH], k1[GIMBAL_YAW], k1[ROLL_TORQUE] = actuator_rates(
                    p, cp, cy, cr, x[GIMBAL_PITCH], x[GIMBAL_YAW], x[ROLL_TORQUE])
            for j in range(ns):
                x_prev[j] = x[j]
            rk4_step(_stage_rhs, t, x, h, (model, p, tp, tt, ae, th, wi, cp, cy, cr, dg, w, stage),
                     k1, k2, k3, k4, xt, given)
            bad = _first_nonfinite(x)
            step += 1
            t_new = t + h
            if bad >= 0:
                status[i] = NONFINITE
                fail_code[i] = _nonfinite_cause(model, t, x_prev, p, tp, tt, ae, th, wi, cp, cy, cr, k1, dg, w,
                                                disc, rec[i], bad)
                fail_t[i] = t_new
                break
            last = step == n_total[i] or cut
            if step % rec_every == 0 or last:
                recorded, ground = _record_sample(model, t_new, x, p, tp, tt, ae, th, wi, disc, k1, dg, w, rec[i],
                                                  n_rec, i)
                if recorded and t_new == step * dt:  # t + h and the next step's t = step dt can differ in the last bit
                    k1_at = step
                if ground:
                    status[i] = LIMITS
                    fail_code[i] = LIM_GROUND
                    fail_t[i] = t_new
                    break
            if cut:
                status[i] = DONE
                break
        n_done[i] = step
        if status[i] == RUNNING and step >= n_total[i]:
            status[i] = DONE


@kernel(inline=True)
def _lanes_rhs(t, x, args, out):
    """:func:`vehicle_rhs_lanes` in the argument convention of :func:`rk4_step`: ``x`` and
    ``out`` hold the lanes' states one after another."""
    model, ns, nl, idx, p, tp, tt, ae, th, wi, dc, dg, w, z, zt = args
    vehicle_rhs_lanes(model, t, x, ns, nl, idx, p, tp, tt, ae, th, wi, dc, out, dg, w, z, zt)


@kernel(inline=True)
def _leave(m, nl, ns, step, X, n_done, idx, lanes):
    """Lane m's vehicle leaves the block at ``step``: its state back to its row of ``X``; the
    last lane (state, previous state, first stage) moves into lane m. Returns the new count."""
    i = idx[m]
    xb = lanes[0]
    for c in range(ns):
        X[i, c] = xb[m * ns + c]
    n_done[i] = step
    last = nl - 1
    if m != last:
        for r in range(3):  # xb, x_prev, k1
            row = lanes[r]
            for c in range(ns):
                row[m * ns + c] = row[last * ns + c]
        idx[m] = idx[last]
    return last


@kernel(inline=True)
def _alone(i, n_chunk, model, X, DISC, status, fail_code, fail_t, n_done, n_total, h_last, P, TP, TT, aero, thr,
           wind, pitch, man, ap_t, ap_m, dt, ap_every, rec_every, rec, n_rec, ws, diag, rk):
    """Vehicle i of the batch advanced by up to ``n_chunk`` steps by :func:`propagate` alone
    (its rows of every array, as a batch of one)."""
    propagate(model, X[i:i + 1], DISC[i:i + 1], status[i:i + 1], fail_code[i:i + 1], fail_t[i:i + 1],
              n_done[i:i + 1], n_total[i:i + 1], h_last[i:i + 1], P[i:i + 1], TP[i:i + 1], TT[i:i + 1],
              aero[i:i + 1], thr[i:i + 1], wind[i:i + 1], pitch[i:i + 1], man[i:i + 1], ap_t[i:i + 1],
              ap_m[i:i + 1], dt, ap_every, rec_every, n_chunk, rec[i:i + 1], n_rec[i:i + 1], ws[i:i + 1],
              diag[i:i + 1], rk)


@kernel(refcount=False)
def propagate_batch(model, X, DISC, status, fail_code, fail_t, n_done, n_total, h_last,
                    P, TP, TT, aero, thr, wind, pitch, man, ap_t, ap_m,
                    dt, ap_every, rec_every, n_chunk, rec, n_rec, ws, diag, rk, lanes, Z, ZT, stops, idx):
    """:func:`propagate` for a batch, with the vehicles in lock-step.

    The same arguments, then scratch: ``lanes`` (7, LANES * n_states), ``Z`` and ``ZT`` (the
    coupled core's exchange, :func:`vehicle_rhs_lanes`), ``stops`` (N,) and ``idx`` (LANES,) int. Every vehicle ends this call where
    :func:`propagate` would leave it, bit for bit: its arithmetic is the same, only its order
    among the vehicles differs.

    Up to LANES running vehicles at the same step (and with the same number of tanks), in one
    scan of the batch, form a block; the block takes its RK4 steps together, each stage's
    evaluation one :func:`vehicle_rhs_lanes` (the coupled core across the lanes), while each
    vehicle's flight computer, records and checks run as in :func:`propagate`, one vehicle
    after another. A vehicle leaves the block when its flight ends, at the end of this call,
    and before its last step or the one its engine cut-off falls in: :func:`propagate` itself
    then takes it, alone, to the end of this call, as it does the first sample of each flight
    (and a vehicle whose step differs from its block's).
    """
    n = X.shape[0]
    ns = X.shape[1]
    zero = np.int64(0)
    for i in range(n):
        stops[i] = min(n_done[i] + n_chunk, n_total[i])
        if status[i] == RUNNING and n_done[i] == 0 and n_rec[i] == 0:  # the first sample
            _alone(i, zero, model, X, DISC, status, fail_code, fail_t, n_done, n_total, h_last, P, TP, TT, aero, thr,
                   wind, pitch, man, ap_t, ap_m, dt, ap_every, rec_every, rec, n_rec, ws, diag, rk)
    xb = lanes[0]
    xp = lanes[1]
    k1 = lanes[2]
    k2 = lanes[3]
    k3 = lanes[4]
    k4 = lanes[5]
    xt = lanes[6]
    g = 0
    while g < n:
        nl = 0
        j = g
        while j < n and nl < LANES:
            if status[j] == RUNNING and n_done[j] < stops[j] and (
                    nl == 0 or (n_done[j] == n_done[idx[0]] and P[j, P_N_TANKS] == P[idx[0], P_N_TANKS])):
                idx[nl] = j
                nl += 1
            j += 1
        g = j
        if nl < 2:
            continue
        step = n_done[idx[0]]
        for m in range(nl):
            i = idx[m]
            for c in range(ns):
                xb[m * ns + c] = X[i, c]
        given = False  # k1 holds every lane's first stage of this step
        while nl > 0:
            t = step * dt
            # the end of this call for the vehicle, or its last step (h_last long) or the one its
            # cut-off falls in: it goes on alone (or stops here)
            m = 0
            while m < nl:
                i = idx[m]
                if step >= stops[i] or step >= n_total[i] - 1 or DISC[i, D_T_CUT] < t + dt:
                    nl = _leave(m, nl, ns, step, X, n_done, idx, lanes)
                else:
                    m += 1
            if step % ap_every == 0 and step > 0:
                m = 0
                while m < nl:
                    i = idx[m]
                    if _sample(t, xb[m * ns:(m + 1) * ns], P[i], pitch[i], man[i], ap_t[i], ap_m[i], DISC[i]):
                        status[i] = LIMITS
                        fail_code[i] = LIM_ATTITUDE
                        fail_t[i] = t
                        nl = _leave(m, nl, ns, step, X, n_done, idx, lanes)
                    else:
                        m += 1
            if nl == 0:
                break
            nn = nl * ns
            if given:  # the commands enter the RHS only here: the flight computer may have changed them
                for m in range(nl):
                    i = idx[m]
                    o = m * ns
                    k1[o + GIMBAL_PITCH], k1[o + GIMBAL_YAW], k1[o + ROLL_TORQUE] = actuator_rates(
                        P[i], DISC[i, D_CMD_PITCH], DISC[i, D_CMD_YAW], DISC[i, D_CMD_ROLL], xb[o + GIMBAL_PITCH],
                        xb[o + GIMBAL_YAW], xb[o + ROLL_TORQUE])
            for c in range(nn):
                xp[c] = xb[c]
            rk4_step(_lanes_rhs, t, xb[:nn], dt, (model, ns, nl, idx, P, TP, TT, aero, thr, wind, DISC, diag, ws, Z, ZT),
                     k1[:nn], k2[:nn], k3[:nn], k4[:nn], xt[:nn], given)
            step += 1
            t_new = t + dt
            m = 0
            while m < nl:
                bad = _first_nonfinite(xb[m * ns:(m + 1) * ns])
                if bad >= 0:
                    i = idx[m]
                    d = DISC[i]
                    status[i] = NONFINITE
                    fail_code[i] = _nonfinite_cause(model, t, xp[m * ns:(m + 1) * ns], P[i], TP[i], TT[i], aero[i],
                                                    thr[i], wind[i], d[D_CMD_PITCH], d[D_CMD_YAW], d[D_CMD_ROLL],
                                                    rk[0], diag[i], ws[i], d, rec[i], bad)
                    fail_t[i] = t_new
                    nl = _leave(m, nl, ns, step, X, n_done, idx, lanes)
                else:
                    m += 1
            given = False
            if step % rec_every == 0:
                # t + dt, and the next step's t = step dt, can differ in the last bit
                given = t_new == step * dt
                m = 0
                while m < nl:
                    i = idx[m]
                    o = m * ns
                    recorded, ground = _record_sample(model, t_new, xb[o:o + ns], P[i], TP[i], TT[i], aero[i], thr[i],
                                                      wind[i], DISC[i], k1[o:o + ns], diag[i], ws[i], rec[i], n_rec, i)
                    given = given and recorded
                    if ground:
                        status[i] = LIMITS
                        fail_code[i] = LIM_GROUND
                        fail_t[i] = t_new
                        nl = _leave(m, nl, ns, step, X, n_done, idx, lanes)
                    else:
                        m += 1
    # what the blocks left (a vehicle alone, a last step, a cut-off, another step count)
    for i in range(n):
        if status[i] == RUNNING and n_done[i] >= n_total[i]:
            status[i] = DONE  # (as propagate marks a vehicle it finds at its end)
        elif status[i] == RUNNING and n_done[i] < stops[i]:
            _alone(i, stops[i] - n_done[i], model, X, DISC, status, fail_code, fail_t, n_done, n_total, h_last, P,
                   TP, TT, aero, thr, wind, pitch, man, ap_t, ap_m, dt, ap_every, rec_every, rec, n_rec, ws, diag, rk)
