"""Cold start on both cores (delta_sim.dynamics.precompile): the same compiled flight.

Two fresh processes with empty numba caches fly the same short flight, one compiling the
RHS in a forked child (the default) and one in-process (DELTA_SIM_PARALLEL_COMPILE=0).
Every recorded value must agree bit for bit, the parallel one must have loaded the RHS
(the records' copy, :func:`vehicle_rhs_full`) from the child's cache, the propagator must
have the RHS of its RK4 stages inlined, and the argument types precompile declares must be
exactly the ones the flight compiles, those of the RHS's callees, the design's kernels and
the batch's RHS compiled ahead in the parent included (else that work would be wasted,
silently). Each process flies a batch of two first, then one vehicle."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_FLY = textwrap.dedent("""
    import hashlib, json, os
    import numpy as np
    from numba.core.types import unliteral
    from delta_sim.dynamics import precompile, propagate, vehicle_rhs
    from delta_sim.sim import simulate
    from delta_sim.vehicle import load_vehicle
    veh = load_vehicle("vehicles/representative_booster.yaml")
    # a batch first: the parent compiles the batch's RHS while the child compiles the RHS
    batch = simulate([veh, veh], slosh_model="bauer", duration_s=1.0)
    res = simulate(veh, slosh_model="bauer", duration_s=2.0)
    # what the autopilot's design then calls from Python (compiled ahead in the parent)
    from delta_sim.control.vehicle_points import plant_points_from_vehicle
    plant_points_from_vehicle(veh, [1.0], trajectory=res)
    # the RHS's parts inlined into it by LLVM (inspectable where this process compiled it)
    parts = ("rhs_environment", "rhs_mass", "rhs_forces", "rhs_tanks", "coupling_tanks", "coupling_solve", "rhs_tail")
    # the propagator: the RHS inlined into its RK4 stages, the records' copy called (mangled
    # names: module, then function, each with its length)
    rhs = {"11vehicle_rhs11vehicle_rhsB": "vehicle_rhs", "11vehicle_rhs16vehicle_rhs_fullB": "vehicle_rhs_full"}
    def part_calls(disp, args, names=dict(zip(parts, parts))):  # {text in a call's line: name}
        ir = disp.inspect_llvm(args)
        return sorted(name for p, name in names.items() for line in ir.splitlines() if "call " in line and p in line)
    calls = lanes_calls = rhs_calls = None
    if os.environ["DELTA_SIM_PARALLEL_COMPILE"] == "0":  # (both compiled here without the fork)
        calls = part_calls(vehicle_rhs.vehicle_rhs, precompile.RHS_ARGS)
        rhs_calls = part_calls(propagate.propagate, precompile.PROPAGATE_ARGS, rhs)
    if os.environ["DELTA_SIM_PARALLEL_COMPILE"] == "0" or precompile.forked:
        # (forked: the batch's RHS compiled here, two of its parts loaded from the child's cache
        # when the child was first, as it usually is)
        lanes_calls = part_calls(vehicle_rhs.vehicle_rhs_lanes, precompile.RHS_LANES_ARGS)
    h = hashlib.sha256()
    for r in [res] + batch:
        for k in sorted(r.channels):
            h.update(np.ascontiguousarray(r.channels[k]).tobytes())
    print(json.dumps({
        "forked": precompile.forked,
        "hash": h.hexdigest(),
        "rhs_calls_parts": calls,
        "propagate_calls": rhs_calls,
        "lanes_calls_parts": lanes_calls,
        "rhs_cache_hits": {d.py_func.__name__: sum(d.stats.cache_hits.values())
                           for d in (vehicle_rhs.vehicle_rhs, vehicle_rhs.vehicle_rhs_full)},
        "signatures_match": (
            # (forked: the propagators that inline the RHS came from the child's cache, and
            # only their records' copy of it was loaded here)
            vehicle_rhs.vehicle_rhs.signatures == ([] if precompile.forked else [precompile.RHS_ARGS])
            and vehicle_rhs.vehicle_rhs_full.signatures == [precompile.RHS_FULL_ARGS]
            and propagate.propagate.signatures == [precompile.PROPAGATE_ARGS]
            and propagate.flight_computer.signatures == [precompile.FLIGHT_COMPUTER_ARGS]
            and propagate._record.signatures == [precompile.RECORD_ARGS]
            # (the batch's RHS adds copies for a constant model id: the same types, literal)
            and all(args in d.signatures
                    and all(list(map(unliteral, g)) == list(map(unliteral, args)) for g in d.signatures)
                    for d, args in precompile._rhs_callees() + precompile._rhs_parts() + precompile._lanes_parts())
            and all(d.signatures == [args] for d, args in precompile._design_kernels())
            and vehicle_rhs.vehicle_rhs_lanes.signatures == [precompile.RHS_LANES_ARGS]
            and propagate.propagate_batch.signatures == [precompile.PROPAGATE_BATCH_ARGS]),
    }))
""")


def _fly(cache_dir, parallel: bool = True) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir), DELTA_SIM_PARALLEL_COMPILE="1" if parallel else "0")
    out = subprocess.run([sys.executable, "-c", _FLY], env=env, cwd=ROOT, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_cold_parallel_start_compiles_the_same_flight(tmp_path):
    par = _fly(tmp_path / "par")
    ser = _fly(tmp_path / "ser", parallel=False)
    assert par["forked"] and not ser["forked"]
    # the parallel start loaded the records' RHS from the child's cache (the batch's
    # propagator, compiled here, calls it); the propagator that inlines the RHS, the child
    # compiled too, so this process never needed the RHS itself
    assert par["rhs_cache_hits"] == {"vehicle_rhs": 0, "vehicle_rhs_full": 1}
    assert ser["rhs_cache_hits"] == {"vehicle_rhs": 0, "vehicle_rhs_full": 0}
    assert par["signatures_match"] and ser["signatures_match"]
    assert par["hash"] == ser["hash"]
    assert ser["rhs_calls_parts"] == []  # one function: every part inlined by LLVM
    # the stages' RHS inlined into the propagator; its records call theirs
    assert "vehicle_rhs" not in ser["propagate_calls"] and "vehicle_rhs_full" in ser["propagate_calls"]
    assert par["lanes_calls_parts"] == [] and ser["lanes_calls_parts"] == []  # cached parts too
    # the same cache, now warm: nothing is forked and the flight is the same
    warm = _fly(tmp_path / "par")
    assert not warm["forked"] and warm["hash"] == par["hash"]


def test_compile_flight_fills_the_cache_for_worker_processes(tmp_path):
    """What a campaign's parent does before starting its process pool: afterwards the cache
    holds propagate (so every worker loads it), and a second call finds it warm. The child,
    done with the one-vehicle RHS before this process is done with the batch's, compiled the
    propagator too: this process loaded it."""
    code = textwrap.dedent("""
        import json
        from delta_sim.dynamics import precompile, propagate
        first = precompile.compile_flight()
        print(json.dumps({"first": first, "cached": precompile.is_cached(propagate.propagate, precompile.PROPAGATE_ARGS),
                          "loaded": sum(propagate.propagate.stats.cache_hits.values()),
                          "second": precompile.compile_flight(), "forked": precompile.forked}))
    """)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "c"))
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, check=True, capture_output=True, text=True)
    doc = json.loads(out.stdout.strip().splitlines()[-1])
    assert doc == {"first": True, "cached": True, "loaded": 1, "second": False, "forked": True}


def test_few_collections_restores_the_collector():
    import gc

    from delta_sim.dynamics.precompile import few_collections

    before = gc.get_threshold()
    assert gc.get_freeze_count() == 0
    with few_collections():
        assert gc.get_threshold()[0] == 10_000 and gc.get_freeze_count() > 0
        junk = [[i] for i in range(1000)]  # still collected, only less often
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0
    # a process that froze objects of its own keeps them frozen, and only its thresholds move
    gc.freeze()
    try:
        frozen = gc.get_freeze_count()
        with few_collections():
            assert gc.get_freeze_count() == frozen and gc.get_threshold()[0] == 10_000
        assert gc.get_freeze_count() == frozen and gc.get_threshold() == before
    finally:
        gc.unfreeze()
    del junk


def test_a_cold_records_rhs_alone_is_worth_the_fork(monkeypatch):
    """The child compiles the RHS and the records' copy (``vehicle_rhs_full``): with the RHS
    cached (a Python call compiled it) and the copy not, :func:`precompile.start` still forks
    (found in review: the gate looked at the RHS alone). The fork is stubbed here: it fails, so
    ``start`` compiles nothing and returns False, as on a box with no process to spare."""
    from delta_sim.dynamics import precompile, vehicle_rhs

    tried = []

    def no_fork():
        tried.append(True)
        raise OSError("stub")

    def cached(dispatcher, args):
        return dispatcher is vehicle_rhs.vehicle_rhs  # the RHS cached; the propagators and the copy cold

    for name, value in (("_done", False), ("_child_pid", None), ("_cold", False)):
        monkeypatch.setattr(precompile, name, value)
    monkeypatch.setattr(precompile, "is_cached", cached)
    monkeypatch.setattr(precompile, "_parallel_allowed", lambda: True)
    monkeypatch.setattr(precompile.os, "fork", no_fork)
    assert precompile.start() is False
    assert tried == [True]
    # and with both cached, no fork is tried (the propagator compiles in this process)
    monkeypatch.setattr(precompile, "_done", False)
    monkeypatch.setattr(precompile, "is_cached",
                        lambda d, a: d in (vehicle_rhs.vehicle_rhs, vehicle_rhs.vehicle_rhs_full))
    assert precompile.start() is False
    assert tried == [True]
