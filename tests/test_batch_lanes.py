"""The lock-step batch (propagate_batch, vehicle_rhs_lanes) is each flight alone, bit for bit.

A campaign's batch advances its vehicles together, with the coupled core of the RHS vectorised
across them (:func:`delta_sim.dynamics.vehicle_rhs.coupling_tanks`, ``coupling_solve``); ``replay`` and ``delta-sim
fly`` fly one vehicle with :func:`delta_sim.dynamics.propagate.propagate`. Every recorded
value, final state, status and failure of a vehicle must be the same either way, whatever its
batch-mates do: leave early (a shorter flight, a last step shorter than dt), fail (loss of
control, a non-finite state) or sit in another block (more vehicles than LANES).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from delta_sim.dynamics import propagate as _prop
from delta_sim.dynamics.vehicle_rhs import RHS_STAGE, vehicle_rhs, vehicle_rhs_lanes
from delta_sim.kernel_interface import (
    CP_SIZE, CT_BLOCK, DG_BAD_TANK, LANES, P_ATT_ERR_MAX, P_THRUST, TANK0, TANK_BLOCK, T_MASS, T_Y, TP_ALPHA,
)
from delta_sim.sim import prepare, run_prepared
from delta_sim.vehicle.loader import load_vehicle

ROOT = Path(__file__).resolve().parents[1]
BOOSTER = ROOT / "vehicles" / "representative_booster.yaml"
N = LANES + 3  # two blocks: LANES vehicles, then 3
DT = 0.005


@pytest.fixture(scope="module")
def booster():
    return load_vehicle(BOOSTER)


def _edit(p, j, k):
    """Vehicle j of the prepared batch ``p`` as the k-th of the dispersed set: its thrust, its
    tanks' initial slosh displacement; k = 3 loses control at its first flight-computer sample
    after t = 0; k = 5 gets a non-finite Bauer alpha (a slosh kernel's failure at its first
    step); k = 7 a non-finite throttle from 6 s on."""
    p.batch.P[j, P_THRUST] *= 1.0 + 1e-3 * k
    for t in range(p.batch.TP.shape[1]):
        p.X[j, TANK0 + TANK_BLOCK * t + T_Y] += 1e-3 * (k % 5)
    if k == 3:
        p.batch.P[j, P_ATT_ERR_MAX] = 1e-9
    if k == 5:
        p.batch.TP[j, 0, TP_ALPHA] = math.nan
    if k == 7:
        thr = p.batch.thr[j]
        thr[thr[:, 0] >= 6.0, 1] = math.nan


def _batch(veh, model, ks, ends):
    p = prepare([veh] * len(ks), model, None, DT, 20.0, end_s=np.asarray(ends, float))
    for j, k in enumerate(ks):
        _edit(p, j, k)
    return p


def _same(a, i, b, j):
    ra = a.rec[i, :, : a.n_rec[i]]
    rb = b.rec[j, :, : b.n_rec[j]]
    return (ra.shape == rb.shape and np.array_equal(ra, rb, equal_nan=True)
            and np.array_equal(a.X[i], b.X[j], equal_nan=True) and np.array_equal(a.DISC[i], b.DISC[j], equal_nan=True)
            and (a.status[i], a.fail_code[i], a.n_done[i], a.n_rec[i]) == (b.status[j], b.fail_code[j], b.n_done[j], b.n_rec[j])
            and (a.fail_t[i] == b.fail_t[j] or (math.isnan(a.fail_t[i]) and math.isnan(b.fail_t[j]))))


@pytest.mark.parametrize("model", ["bauer", "pendulum"])
def test_a_lock_step_batch_is_each_flight_alone_bit_for_bit(booster, model):
    ks = list(range(N))
    # flights of different lengths, most not a whole number of steps: vehicles leave the block
    # at different steps, each for a last step of its own
    ends = [8.0 + 0.37 * k + (0.0021 if k % 3 else 0.0) for k in ks]
    batch = _batch(booster, model, ks, ends)
    run_prepared(batch)
    assert batch.lanes is not None  # the lock-step path flew it
    statuses = set()
    for j, k in enumerate(ks):
        alone = _batch(booster, model, [k], [ends[j]])
        run_prepared(alone)
        assert alone.lanes is None
        assert _same(batch, j, alone, 0), (model, k)
        statuses.add((int(alone.status[0]), int(alone.fail_code[0])))
    # the set flew to the end, lost control and failed non-finite (the Bauer alpha only in
    # the Bauer model)
    assert (_prop.DONE, 0) in statuses
    assert (_prop.LIMITS, _prop.LIM_ATTITUDE) in statuses
    assert any(s == _prop.NONFINITE for s, _ in statuses)
    if model == "bauer":
        assert (_prop.NONFINITE, _prop.TANK_FAIL) in statuses


def test_a_chunked_batch_is_the_batch_in_one_call(booster):
    ks = [0, 1, 2, 4, 6]
    ends = [6.0, 6.1, 5.9023, 6.0, 6.0]
    whole = _batch(booster, "bauer", ks, ends)
    run_prepared(whole)
    chunked = _batch(booster, "bauer", ks, ends)
    calls = 0
    while np.any(chunked.status == _prop.RUNNING):
        chunked.run(137)  # chunks that do not divide the record or flight-computer periods
        calls += 1
    assert calls > 5
    for j in range(len(ks)):
        assert _same(whole, j, chunked, j), j


def test_the_lanes_rhs_is_the_rhs_of_each_vehicle(booster):
    # states from mid-flight; one lane's first tank empty (no slosh mass: the core's values of
    # that lane and tank are not used, its derivatives are zeros)
    p = _batch(booster, "bauer", list(range(9)), [20.0] * 9)
    p.run(2000)
    nt = p.batch.TP.shape[1]
    ns = p.X.shape[1]
    p.X[4, TANK0 + T_MASS] = 0.0
    idx = np.array([6, 0, 4, 8, 1, 2, 3, 5, 7][:7], np.int64)  # lanes in another order, not all vehicles
    b = p.batch
    x = np.ascontiguousarray(p.X[idx]).ravel()
    ws_l, dg_l = p.ws.copy(), p.diag.copy()
    dx = np.full_like(x, np.nan)
    vehicle_rhs_lanes(p.model, 10.0, x, ns, len(idx), idx, b.P, b.TP, b.TT, b.aero, b.thr, b.wind, p.DISC, dx,
                      dg_l, ws_l, np.zeros(LANES * CP_SIZE), np.zeros(LANES * CT_BLOCK * nt))
    for m, i in enumerate(idx):
        ds = np.full(ns, np.nan)
        dg = p.diag[i].copy()
        d = p.DISC[i]
        vehicle_rhs(p.model, 10.0, p.X[i].copy(), b.P[i], b.TP[i], b.TT[i], b.aero[i], b.thr[i], b.wind[i],
                    d[_prop.D_CMD_PITCH], d[_prop.D_CMD_YAW], d[_prop.D_CMD_ROLL], ds, dg, p.ws[i].copy(), RHS_STAGE)
        assert np.array_equal(dx[m * ns:(m + 1) * ns], ds), (m, i)
        assert dg_l[i, DG_BAD_TANK] == dg[DG_BAD_TANK] == 0.0
    empty = int(np.flatnonzero(idx == 4)[0]) * ns + TANK0
    assert np.all(dx[empty + 1:empty + TANK_BLOCK] == 0.0)
    assert np.any(dx[empty + TANK_BLOCK + 1:empty + 2 * TANK_BLOCK] != 0.0)  # the other tank sloshes


def test_a_vehicle_found_at_its_end_is_marked_done_as_propagate_marks_it(booster):
    # a running vehicle whose steps are all done (a state only an edit produces) ends DONE in
    # either propagator, with nothing else changed (the batch's first version left it RUNNING,
    # and a caller looping while any vehicle runs never returned)
    batch = _batch(booster, "bauer", [0, 1, 2], [2.0] * 3)
    alone = _batch(booster, "bauer", [1], [2.0])
    for p in (batch, alone):
        run_prepared(p)
        assert np.all(p.status == _prop.DONE)
    before = batch.X.copy(), batch.n_rec.copy()
    batch.status[1] = _prop.RUNNING
    alone.status[0] = _prop.RUNNING
    batch.run(10)
    alone.run(10)
    assert batch.status[1] == alone.status[0] == _prop.DONE
    assert np.array_equal(batch.X, before[0]) and np.array_equal(batch.n_rec, before[1])
