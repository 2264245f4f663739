"""The RHS's stage mode (RHS_STAGE) and its memos give the derivatives of RHS_FULL bit for bit.

:func:`delta_sim.dynamics.vehicle_rhs.vehicle_rhs` in RHS_STAGE reuses, from the previous
call on the same workspace, the mass properties (keyed on the liquid masses), the throttle
and its slope (keyed on t) and the variable-mass rates cdot, I_dot, the drain station and
qdot (valid when both keys hit). These tests call it in the orders RK4 and the flight do
(stage 2 and 3 at the same t and masses, a new t with the same masses, the same t with new
masses, back to an earlier key) and compare every derivative with a fresh RHS_FULL
evaluation at the same (t, x): equality, not a tolerance. The throttle ramp (125-130 s)
gives a non-zero mass-flow rate, so qdot's memo is exercised with a value that matters.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from delta_sim.dynamics.vehicle_rhs import RHS_FULL, RHS_STAGE, vehicle_rhs
from delta_sim.kernel_interface import DG_TANK0, StateLayout, diag_size, ws_size
from delta_sim.sim import model_id
from delta_sim.vehicle import load_vehicle
from delta_sim.vehicle.arrays import compile_batch

BOOSTER = Path(__file__).resolve().parents[1] / "vehicles" / "representative_booster.yaml"


def _setup(model):
    v = load_vehicle(BOOSTER)
    mid = model_id(model)
    b = compile_batch([v], mid)
    return mid, b, StateLayout(b.tanks)


def _call(mid, b, t, x, ws, dg, mode):
    ds = np.zeros_like(x)
    vehicle_rhs(mid, t, x, b.P[0], b.TP[0], b.TT[0], b.aero[0], b.thr[0], b.wind[0],
                0.01, -0.02, 5.0, ds, dg, ws, mode)
    return ds


def _full(mid, b, t, x):
    nt = len(b.tanks)
    return _call(mid, b, t, x, np.zeros(ws_size(nt)), np.zeros(diag_size(nt)), RHS_FULL)


@pytest.mark.parametrize("model", ["bauer", "spring"])
@pytest.mark.parametrize("t0", [10.0, 127.3])  # constant throttle; the throttle ramp
def test_stage_mode_with_memo_hits_and_misses_equals_full(model, t0):
    mid, b, lay = _setup(model)
    nt = len(b.tanks)
    rng = np.random.default_rng(11)
    x = b.x0[0].copy()
    x[lay.rate] = rng.normal(0, 0.05, 3)
    for t in lay.tanks:
        x[lay.slosh(t)] = rng.normal(0, [0.05, 0.05, 0.1, 0.1])
    mass = np.array([lay.tank_mass(t) for t in lay.tanks])  # the states the fill depends on
    x[mass] *= 0.6

    def perturbed(scale, masses=False):
        y = x.copy()
        y[lay.rate] += scale * np.array([1e-3, -2e-3, 5e-4])
        if masses:
            y[mass] -= scale * 10.0
        return y

    ws = np.zeros(ws_size(nt))
    dg = np.zeros(diag_size(nt))
    h = 0.005
    calls = [
        (t0, x),                               # stage 1: every memo fills
        (t0 + h / 2, perturbed(1, True)),      # stage 2: new t, new masses
        (t0 + h / 2, perturbed(2)),            # stage 3 pattern: t and masses hit, state new
        (t0 + h, perturbed(3)),                # new t, same masses: time memo misses only
        (t0 + h, perturbed(4, True)),          # same t, new masses: mass memo misses only
        (t0 + h, perturbed(5, True)),          # both hit again
        (t0, perturbed(6)),                    # back to the first t with the last masses
        (t0, x),                               # and to the first masses
    ]
    before = dg[DG_TANK0:].copy()
    for t, y in calls:
        ds = _call(mid, b, t, y, ws, dg, RHS_STAGE)
        ref = _full(mid, b, t, y)
        assert np.array_equal(ds, ref), (t, np.max(np.abs(ds - ref)))
    # the stage mode writes no per-tank diagnostic
    assert np.array_equal(dg[DG_TANK0:], before)


@pytest.mark.parametrize("model", ["bauer", "pendulum"])
def test_the_commands_enter_the_rhs_only_through_the_actuator_rates(model):
    # the propagator reuses a record's RHS evaluation as the next step's first stage and,
    # when the flight computer has changed the commands in between, recomputes only these
    # three rates (delta_sim.dynamics.propagate)
    from delta_sim.dynamics.vehicle_rhs import actuator_rates
    from delta_sim.kernel_interface import GIMBAL_PITCH, GIMBAL_YAW, ROLL_TORQUE

    mid, b, lay = _setup(model)
    nt = len(b.tanks)
    rng = np.random.default_rng(5)
    x = b.x0[0].copy()
    x[lay.rate] = rng.normal(0, 0.05, 3)
    x[GIMBAL_PITCH], x[GIMBAL_YAW], x[ROLL_TORQUE] = 0.004, -0.003, 20.0
    for t in lay.tanks:
        x[lay.slosh(t)] = rng.normal(0, [0.05, 0.05, 0.1, 0.1])
    acts = [GIMBAL_PITCH, GIMBAL_YAW, ROLL_TORQUE]
    out = []
    for cmd in ((0.01, -0.02, 5.0), (-0.3, 0.2, -4e4), (0.0, 0.0, 0.0)):  # within and beyond the limits
        ds = np.zeros_like(x)
        vehicle_rhs(mid, 40.0, x, b.P[0], b.TP[0], b.TT[0], b.aero[0], b.thr[0], b.wind[0],
                    *cmd, ds, np.zeros(diag_size(nt)), np.zeros(ws_size(nt)), RHS_FULL)
        assert tuple(ds[acts]) == actuator_rates(b.P[0], *cmd, x[GIMBAL_PITCH], x[GIMBAL_YAW], x[ROLL_TORQUE])
        out.append(ds)
    rest = np.setdiff1d(np.arange(len(x)), acts)
    for ds in out[1:]:
        assert np.array_equal(ds[rest], out[0][rest])
        assert np.all(ds[acts] != out[0][acts])
