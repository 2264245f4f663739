"""The one declaration of the compiled core's records (delta_sim/kernel_interface.py) is the
only one: every field has its integer constant and every constant its field; the compiled
kernels' parameter lists are the declared signatures; nothing makes names through globals();
the recorded row, the channel names and the compiled types all derive from it."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np

import delta_sim.kernel_interface as ki

ROOT = Path(__file__).resolve().parents[1]

#: (record, constant prefix) pairs: constant PREFIX + FIELD.upper() == record.at(field)
PREFIXED = [(ki.VEHICLE, "P_"), (ki.TANK, "TP_"), (ki.DIAG, "DG_"), (ki.TANK_DIAG, "DT_"),
            (ki.TANK_WORK, "WT_"), (ki.MEMO, "WM_"), (ki.TANK_STATE, "T_"), (ki.AERO_TABLE, "A_"),
            (ki.SHAPE_TABLE, "ST_"), (ki.COUPLING, "CP_"), (ki.TANK_COUPLING, "CT_")]


def test_every_field_has_its_constant_and_every_constant_its_field():
    consts = {k: v for k, v in vars(ki).items() if k.isupper() and isinstance(v, int)}
    for rec, prefix in PREFIXED:
        for f in rec.fields:
            name = prefix + f.name.upper()
            assert consts.get(name) == rec.at(f.name), (rec.name, f.name, name)
        # and no stray constant with the prefix points at a field of another name
        for k, v in consts.items():
            if k.startswith(prefix) and k[len(prefix):].lower() in rec.names():
                assert v == rec.at(k[len(prefix):].lower()), k
    for f in ki.STATE.fields:
        assert consts[f.name.upper()] == ki.STATE.at(f.name)
    for f in ki.DISC.fields:
        assert consts["D_" + f.name.upper()] == ki.DISC.at(f.name)


def test_layout_sizes_follow_the_records():
    assert ki.TANK0 == ki.STATE.size and ki.TANK_BLOCK == ki.TANK_STATE.size
    assert ki.NP == ki.VEHICLE.size and ki.NTP == ki.TANK.size
    assert ki.n_states(2) == ki.STATE.size + 2 * ki.TANK_STATE.size
    assert ki.diag_size(2) == ki.DIAG.size + 2 * ki.TANK_DIAG.size
    assert ki.ws_size(2) == 2 * ki.TANK_WORK.size + ki.MEMO.size + ki.COUPLING.size + 2 * ki.TANK_COUPLING.size
    assert ki.coupling_size(2) == ki.CP_SIZE + 2 * ki.CT_BLOCK == ki.COUPLING.size + 2 * ki.TANK_COUPLING.size
    # the recorded flight-computer fields: the leading ones with a channel (commands, errors)
    assert ki.DISC_RECORDED == sum(1 for f in ki.DISC.fields if f.channel) == 6
    assert ki.record_size(2) == 1 + ki.n_states(2) + ki.diag_size(2) + ki.DISC_RECORDED
    assert len(ki.STATE_CHANNELS) == ki.STATE.size
    assert len(ki.TANK_STATE_CHANNELS) == ki.TANK_STATE.size


def test_channel_columns_are_distinct_and_cover_the_recorded_row():
    tanks = ("lox", "fuel")
    cols = ki.channel_columns(tanks)
    assert len(set(cols.values())) == len(cols)  # no two names share a column
    assert max(cols.values()) < ki.record_size(2)
    units = ki.channel_units(tanks)
    assert set(units) == set(cols)
    assert units["altitude_m"] == "m" and units["tank.lox.force_y_n"] == "N"
    assert units["roll_rate_rad_s"] == "rad/s" and units["gimbal_pitch_cmd_rad"] == "rad"
    # every name that carries a unit suffix agrees with its declared unit
    suffix = {"_per_rad": "1/rad", "_m": "m", "_kg": "kg", "_n": "N", "_pa": "Pa", "_rad": "rad", "_rad_s": "rad/s",
              "_m_s": "m/s", "_m_s2": "m/s^2", "_n_m": "N m", "_k": "K", "_kg_m3": "kg/m^3"}
    for name, unit in units.items():
        for suf in sorted(suffix, key=len, reverse=True):
            if name.endswith(suf):
                assert unit == suffix[suf], (name, unit)
                break


def test_compiled_kernels_take_the_declared_arguments():
    from delta_sim.dynamics import precompile, propagate, vehicle_rhs

    for fn, sig in ((vehicle_rhs.vehicle_rhs, ki.RHS_SIGNATURE), (vehicle_rhs.vehicle_rhs_lanes, ki.RHS_LANES_SIGNATURE),
                    (propagate.propagate, ki.PROPAGATE_SIGNATURE),
                    (propagate.propagate_batch, ki.PROPAGATE_BATCH_SIGNATURE),
                    (propagate.flight_computer, ki.FLIGHT_COMPUTER_SIGNATURE),
                    (propagate._record, ki.RECORD_SIGNATURE)):
        params = list(inspect.signature(fn.py_func).parameters)
        assert params == [a.name for a in sig], fn.__name__
    # the records' RHS: the RHS's arguments but the mode
    assert list(inspect.signature(vehicle_rhs.vehicle_rhs_full.py_func).parameters) == [
        a.name for a in ki.RHS_SIGNATURE[:-1]]
    assert len(precompile.PROPAGATE_ARGS) == len(ki.PROPAGATE_SIGNATURE)
    assert len(precompile.PROPAGATE_BATCH_ARGS) == len(ki.PROPAGATE_BATCH_SIGNATURE)
    assert str(precompile.RHS_ARGS[2]) == "array(float64, 1d, C)"


def test_the_prepared_arrays_have_the_declared_dimensions():
    from delta_sim.sim import prepare
    from delta_sim.vehicle import load_vehicle

    prep = prepare([load_vehicle(ROOT / "vehicles" / "representative_booster.yaml")], "bauer", duration_s=0.1)
    b = prep.batch
    values = {"model": prep.model, "X": prep.X, "DISC": prep.DISC, "status": prep.status,
              "fail_code": prep.fail_code, "fail_t": prep.fail_t, "n_done": prep.n_done,
              "n_total": prep.n_total, "h_last": prep.h_last, "P": b.P, "TP": b.TP, "TT": b.TT, "aero": b.aero,
              "thr": b.thr, "wind": b.wind, "pitch": b.pitch, "man": b.man, "ap_t": b.ap_t, "ap_m": b.ap_m,
              "dt": prep.dt, "ap_every": prep.ap_every, "rec_every": prep.rec_every, "n_chunk": 1,
              "rec": prep.rec, "n_rec": prep.n_rec, "ws": prep.ws, "diag": prep.diag,
              "rk": np.empty((6, prep.X.shape[1]))}
    for a in ki.PROPAGATE_SIGNATURE:
        v = values[a.name]
        if a.ndim == 0:
            assert isinstance(v, (int, float)) and (a.dtype == "i8") == isinstance(v, int), a.name
        else:
            assert v.ndim == a.ndim and v.dtype == (np.int64 if a.dtype == "i8" else np.float64), a.name
    assert b.P.shape[1] == ki.VEHICLE.size and b.TP.shape[2] == ki.TANK.size
    assert b.aero.shape[2] == ki.AERO_TABLE.size and b.man.shape[2] == ki.MANOEUVRE.size
    assert prep.rec.shape[1] == ki.record_size(2)


def test_no_module_makes_names_through_globals():
    for path in list((ROOT / "delta_sim").rglob("*.py")) + list((ROOT / "montecarlo").rglob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "globals":
                raise AssertionError(f"{path.relative_to(ROOT)}:{node.lineno} calls globals()")


def test_shape_table_is_keyed_on_its_first_column():
    # tank_fill_shaped brackets the liquid volume with propulsion.table_bracket, which bisects
    # column 0: the volume must stay the table's first column
    assert ki.ST_VOLUME == 0 == ki.SHAPE_TABLE.at("volume")
