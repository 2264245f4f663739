"""Free flight (no gravity, aerodynamics or thrust): the coupled vehicle + slosh masses conserve
linear and angular momentum for every slosh model, and energy for the undamped linear model.

The slosh frequency and the model's gbar are fixed (``TP_OMEGA_FIX``, ``TP_GBAR_FIX``) since
Eq 1 has no restoring force at zero g. The vehicle tumbles slowly and its slosh masses move,
so the Eq 21 Coriolis, centripetal and Euler terms and the exact 6 x 6 coupling are all active.

Tolerance: the invariants are not conserved exactly by RK4 but to its global error, O(dt^4)
(energy of an oscillator: O(dt^5), RK4's amplitude error per cycle being ~(omega dt)^6/144).
Drifts are relative to the quantity exchanged with the slosh masses (their momentum, the
angular momentum about the system c.m., the internal energy), not to the bulk motion. We
check (1) the drift at dt = 5 ms is small (measured: P 5e-11, H 1e-12, E 3e-12) and (2) when
it is above the round-off floor (~1e-11 over 1,600 steps) it falls by 2^4-2^5 when dt is
halved (accepted 10-40; measured 13-16 for P, 32 for E): the drift is the integrator's, not a
modelling error. A missing Coriolis term, for instance, gives a 3 % drift independent of dt.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from delta_sim.dynamics.kinematics import quat_to_dcm
from delta_sim.kernel_interface import StateLayout
from delta_sim.dynamics.vehicle_rhs import axial_rate
from delta_sim.sim import prepare, results_from, run_prepared
from delta_sim.slosh.models import MODEL_IDS, slosh_axial, slosh_energy
from delta_sim.slosh.registry import MODELS
from delta_sim.vehicle import load_vehicle
from delta_sim.vehicle.arrays import (
    P_AERO, P_EARTH_RATE, P_GRAVITY, P_ROLL_LIM, P_THRUST, TP_GBAR_FIX, TP_OMEGA_FIX, TP_ZETA_R,
    TP_ZETA_T, compile_batch,
)

BOOSTER = Path(__file__).resolve().parents[1] / "vehicles" / "representative_booster.yaml"
OMEGA = (2.5, 3.1)  # fixed slosh frequencies of the two tanks, rad/s
GBAR = 12.0  # fixed model gbar, m/s^2


def free_flight(model: str, dt: float, zeta: float = 0.0, duration: float = 8.0):
    v = load_vehicle(BOOSTER)
    from delta_sim.sim import model_id

    b = compile_batch([v], model_id(model))
    b.P[:, P_GRAVITY] = 0.0
    b.P[:, P_AERO] = 0.0
    b.P[:, P_THRUST] = 0.0
    b.P[:, P_ROLL_LIM] = 0.0  # no roll-control torque: no external moment at all
    b.P[:, P_EARTH_RATE] = 0.0
    for k in range(2):
        b.TP[:, k, TP_OMEGA_FIX] = OMEGA[k]
        b.TP[:, k, TP_GBAR_FIX] = GBAR
        b.TP[:, k, TP_ZETA_R] = zeta
        b.TP[:, k, TP_ZETA_T] = 0.5 * zeta
    lay = StateLayout(b.tanks)
    x = b.x0[0]
    up = x[lay.pos] / np.linalg.norm(x[lay.pos])
    x[lay.vel] = 1.0 * up
    x[lay.rate] = [0.05, 0.03, -0.025]
    x[lay.slosh("lox")] = [0.12, -0.05, 0.03, 0.2]
    x[lay.slosh("fuel")] = [-0.04, 0.15, -0.25, 0.05]
    prep = prepare([v], model, duration, dt, 20.0, batch=b)
    run_prepared(prep)
    res = results_from(prep)[0]
    assert res.status == "ok", res.message
    return prep, res, lay


def invariants(prep, res, lay, model: str):
    """Per recorded sample: linear momentum P (N s), angular momentum about the system's centre
    of mass H (N m s) and internal energy E - |P|^2 / 2M (J) of the rigid body plus the slosh
    particles, and the scale of each (the slosh momentum, |H|, the slosh energy) to which a
    drift is compared. The bulk translation is removed so that the slosh exchange dominates."""
    mid = MODEL_IDS[model]
    ns = lay.size
    rows = prep.rec[0, :, : prep.n_rec[0]].T  # (samples, record_size)
    c = res.channels
    out = []
    for j in range(rows.shape[0]):
        s = rows[j, 1:1 + ns]
        r, v, q, w = s[lay.pos], s[lay.vel], s[lay.quat], s[lay.rate]
        C = np.array(quat_to_dcm(*q)).reshape(3, 3)
        mr = c["rigid_mass_kg"][j]
        ixx, iyy = c["inertia_roll_kg_m2"][j], c["inertia_pitch_kg_m2"][j]
        I = np.diag([ixx, iyy, iyy])
        masses, pos, vel = [mr], [r], [v]
        e_rot = 0.5 * w @ I @ w
        pot = 0.0
        p_slosh = 0.0
        for t in lay.tanks:
            ms = c[f"tank.{t}.slosh_mass_kg"][j]
            y, z, yd, zd = s[lay.slosh(t)]
            om = c[f"tank.{t}.omega_rad_s"][j]
            xd = slosh_axial(mid, y, z, yd, zd, 0.0, 0.0, om, GBAR)[0]
            xdot = axial_rate(mid, y, z, yd, zd, om, GBAR)
            rho = np.array([c[f"tank.{t}.slosh_x_m"][j] + xd - c["cg_x_m"][j], y, z])
            rhod = np.array([xdot, yd, zd])
            masses.append(ms)
            pos.append(r + C @ rho)
            vel.append(v + C @ (np.cross(w, rho) + rhod))
            # the model's potential per unit mass: slosh_energy minus its kinetic part
            pot += ms * (slosh_energy(mid, y, z, yd, zd, om, GBAR, 0.6667, 1.83) - 0.5 * (yd * yd + zd * zd))
            p_slosh += ms * math.hypot(yd, zd)
        m = np.array(masses)
        R = np.array(pos)
        V = np.array(vel)
        M = m.sum()
        P = (m[:, None] * V).sum(axis=0)
        rc = (m[:, None] * R).sum(axis=0) / M
        vc = P / M
        H = (m[:, None] * np.cross(R - rc, V - vc)).sum(axis=0) + C @ (I @ w)
        e_int = 0.5 * (m * ((V - vc) ** 2).sum(axis=1)).sum() + e_rot + pot
        out.append((P, H, e_int, p_slosh))
    P = np.array([o[0] for o in out])
    H = np.array([o[1] for o in out])
    E = np.array([o[2] for o in out])
    p_scale = max(o[3] for o in out)
    return P, H, E, p_scale


def _drift(series, scale):
    d = series - series[0]
    d = np.linalg.norm(d, axis=-1) if d.ndim > 1 else np.abs(d)
    return float(d.max() / scale)


@pytest.mark.parametrize("model", [m.name for m in MODELS])  # every model of the registry
def test_momentum_conserved_in_free_flight(model):
    drifts = {}
    for dt in (0.01, 0.005):
        prep, res, lay = free_flight(model, dt, zeta=0.02)
        P, H, _, p_scale = invariants(prep, res, lay, model)
        # the vehicle really tumbles and its slosh masses really move (the test can fail)
        assert np.ptp(res.channels["roll_rate_rad_s"]) > 1e-4
        assert np.ptp(res.channels["tank.lox.y_m"]) > 0.05
        drifts[dt] = (_drift(P, p_scale), _drift(H, np.linalg.norm(H[0])))
    for i, what in enumerate(("linear", "angular")):
        d1, d2 = drifts[0.01][i], drifts[0.005][i]
        assert d2 < 1e-9, f"{what} momentum drift {d2:.2e}"
        if d2 > 1e-11:  # above round-off: must be RK4's O(dt^4) truncation
            assert 10.0 < d1 / d2 < 40.0, f"{what}: drift ratio {d1 / d2:.1f} is not RK4's 16"


def test_energy_conserved_for_the_undamped_spring_model():
    drifts = {}
    for dt in (0.01, 0.005):
        prep, res, lay = free_flight("spring", dt, zeta=0.0)
        _, _, E, _ = invariants(prep, res, lay, "spring")
        drifts[dt] = _drift(E, E[0])
        # energy really flows between vehicle and slosh: the slosh part changes by > 1 %
        ke_slosh = 0.5 * res.channels["tank.lox.slosh_mass_kg"] * res.channels["tank.lox.ydot_m_s"] ** 2
        assert np.ptp(ke_slosh) > 1e-3 * E[0]  # 437 J of 114 kJ: >> the 3e-12 drift
    assert drifts[0.005] < 1e-10
    assert 10.0 < drifts[0.01] / drifts[0.005] < 40.0


def test_damping_dissipates_energy():
    prep, res, lay = free_flight("bauer_split", 0.005, zeta=0.05)
    _, _, E, _ = invariants(prep, res, lay, "bauer_split")
    # the Bauer model's potential uses the model's gbar, not the (zero) free-flight axial
    # acceleration, so only the trend is asserted: the slosh energy decays, the total falls
    assert E[-1] < E[0]
    amp0 = math.hypot(*res.channels["tank.lox.y_m"][:1], *res.channels["tank.lox.z_m"][:1])
    amp1 = np.hypot(res.channels["tank.lox.y_m"][-20:], res.channels["tank.lox.z_m"][-20:]).max()
    assert amp1 < amp0


@pytest.mark.parametrize("model", ["spring", "spherical", "bauer_eq20", "bauer"])
def test_coupled_solve_residual_is_round_off(model):
    """The algebraic loop (body acceleration <-> slosh force) is closed exactly: with the forces
    F_k the RHS reports, the rigid body's Newton-Euler equations hold to round-off at an
    arbitrary tumbling state (free flight: F_k are the only forces and moments)."""
    from delta_sim.dynamics.vehicle_rhs import vehicle_rhs
    from delta_sim.kernel_interface import DG_TANK0, DT_BLOCK, DT_FX, DT_XS, DG_RIGID_MASS, DG_XCG, \
        DG_IXX, DG_IYY, diag_size, ws_size
    from delta_sim.sim import model_id

    v = load_vehicle(BOOSTER)
    mid = model_id(model)
    b = compile_batch([v], mid)
    b.P[:, [P_GRAVITY, P_AERO, P_THRUST, P_ROLL_LIM, P_EARTH_RATE]] = 0.0
    b.TP[:, :, TP_OMEGA_FIX] = 3.0
    b.TP[:, :, TP_GBAR_FIX] = GBAR
    lay = StateLayout(b.tanks)
    rng = np.random.default_rng(7)
    for _ in range(5):
        x = b.x0[0].copy()
        x[lay.rate] = rng.normal(0, 0.3, 3)
        for t in lay.tanks:
            x[lay.slosh(t)] = rng.normal(0, [0.2, 0.2, 0.4, 0.4])
        ds = np.zeros_like(x)
        dg = np.zeros(diag_size(2))
        ws = np.zeros(ws_size(2))
        vehicle_rhs(mid, 1.0, x, b.P[0], b.TP[0], b.TT[0], b.aero[0], b.thr[0], b.wind[0], 0.0, 0.0, 0.0, ds, dg, ws)
        C = np.array(quat_to_dcm(*x[lay.quat])).reshape(3, 3)
        a_b = C.T @ ds[lay.vel]  # no gravity: the specific force is the acceleration
        w, wd = x[lay.rate], ds[lay.rate]
        I = np.diag([dg[DG_IXX], dg[DG_IYY], dg[DG_IYY]])
        F = np.zeros(3)
        M = np.zeros(3)
        for k, t in enumerate(lay.tanks):
            fk = dg[DG_TANK0 + DT_BLOCK * k + DT_FX: DG_TANK0 + DT_BLOCK * k + DT_FX + 3]
            y, z, yd, zd = x[lay.slosh(t)]
            xd = slosh_axial(mid, y, z, yd, zd, 0.0, 0.0, 3.0, GBAR)[0]
            rho = np.array([dg[DG_TANK0 + DT_BLOCK * k + DT_XS] + xd - dg[DG_XCG], y, z])
            F += fk
            M += np.cross(rho, fk)
        res_f = dg[DG_RIGID_MASS] * a_b - F
        res_m = I @ wd + np.cross(w, I @ w) - M
        assert np.linalg.norm(res_f) < 1e-9 * max(np.linalg.norm(F), 1.0)
        assert np.linalg.norm(res_m) < 1e-9 * max(np.linalg.norm(M), np.linalg.norm(np.cross(w, I @ w)))
        assert np.linalg.norm(F) > 1e3  # the slosh forces are real (tens of kN)
