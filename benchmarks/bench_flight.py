"""Speed benchmark (not a test): our 6-DoF flight against the C performance reference.

    .venv/bin/python benchmarks/bench_flight.py [--repeats 5] [--batch 8] [--cold [ROUNDS]]

In one invocation it

1. builds the C reference (``gcc -O2 -std=c11 -o $tmp/sim ../shared/perfref/sim.c -lm``,
   perfref located relative to the repository) and runs ``$tmp/sim 5 30000`` (five 150 s
   flights of the 31-state reference model, RK4, dt = 5 ms), reading its CPU times;
2. flies vehicles/representative_booster.yaml (two Bauer tanks, autopilot, wind,
   dt = 5 ms, 150 s: 30,000 RK4 steps) ``--repeats`` times after one warm-up flight,
   each right after a run of the C reference (interleaved rounds, so both see the same
   machine load; the ratio is the median of the per-round ratios)
   (numba compilation excluded; it is reported separately), timing CPU seconds of
   (a) the compiled propagation alone and (b) the whole ``simulate`` call (array build,
   propagation and the FlightResult);
3. flies a batch of ``--batch`` copies in one call (lockstep) and reports flights/s;
4. prints flights per CPU-second for each and the ratio ours / C (the target is <= 2), with
   the wall-clock times beside the CPU times;
5. with ``--cold [ROUNDS]`` (default 3 rounds): the cold start in fresh processes with empty
   numba caches (``NUMBA_CACHE_DIR`` set to new temporary directories, so the checkout's
   caches are neither used nor touched), each round after a run of the C reference: wall
   and CPU time of the first ``simulate`` call (the compilation of the flight kernels; CPU
   of this process and of the child that compiles the RHS), then the wall time of
   ``delta-sim fly vehicles/representative_booster.yaml --json`` cold as shipped, cold in one
   process (``DELTA_SIM_PARALLEL_COMPILE=0``) and warm (from the cache the cold run wrote).

CPU time (``time.process_time``), medians of the repeats: the box is shared, and the ratio
measured in the same invocation stays meaningful when absolute times do not.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PERFREF = (ROOT / ".." / "shared" / "perfref").resolve()
VEHICLE = ROOT / "vehicles" / "representative_booster.yaml"


def build_c_reference(tmp: str) -> str:
    exe = os.path.join(tmp, "sim")
    subprocess.run(["gcc", "-O2", "-std=c11", "-o", exe, str(PERFREF / "sim.c"), "-lm"], check=True)
    return exe


def c_reference(exe: str, n_flights: int = 5, n_steps: int = 30000) -> dict:
    out = subprocess.run([exe, str(n_flights), str(n_steps)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


_COLD_FIRST_CALL = """
import json, os, time
t0 = time.process_time(); w0 = time.perf_counter()
from delta_sim.sim import simulate
from delta_sim.vehicle import load_vehicle
v = load_vehicle({vehicle!r})
t1 = time.process_time(); w1 = time.perf_counter()
simulate(v, slosh_model="bauer", duration_s=1.0)
ch = os.times()
print(json.dumps({{"import_cpu_s": t1 - t0, "import_wall_s": w1 - w0,
                  "first_call_cpu_s": time.process_time() - t1, "first_call_wall_s": time.perf_counter() - w1,
                  "children_cpu_s": ch.children_user + ch.children_system}}))
"""


def _timed(cmd, env) -> float:
    w = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, capture_output=True, cwd=ROOT)
    return time.perf_counter() - w


def cold_start(c_exe: str, rounds: int) -> dict:
    """Cold starts, each in a fresh process with an empty numba cache directory of its own
    (``NUMBA_CACHE_DIR``; the checkout's caches are neither used nor touched), in ``rounds``
    rounds, each after a run of the C reference (the box's speed at that moment):

    * the first ``simulate`` call (compilation of the flight kernels), wall and CPU time;
    * ``delta-sim fly ... --json`` cold as shipped (the RHS compiled in a second process,
      delta_sim.dynamics.precompile), cold in one process (``DELTA_SIM_PARALLEL_COMPILE=0``),
      and warm (from the cache the cold run wrote)."""
    exe = Path(sys.executable).with_name("delta-sim")
    fly = [str(exe), "fly", str(VEHICLE), "--json"] if exe.exists() else [
        sys.executable, "-m", "delta_sim", "fly", str(VEHICLE), "--json"]
    keys = ("first_call_wall_s", "first_call_cpu_s", "first_call_children_cpu_s",
            "fly_cold_wall_s", "fly_cold_one_process_wall_s", "fly_warm_wall_s", "c_reference_s_per_flight")
    runs = {k: [] for k in keys}
    for _ in range(rounds):
        runs["c_reference_s_per_flight"].append(statistics.median(c_reference(c_exe)["cpu_times"]))
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            r = subprocess.run([sys.executable, "-c", _COLD_FIRST_CALL.format(vehicle=str(VEHICLE))], env=env,
                               check=True, capture_output=True, text=True, cwd=ROOT)
            first = json.loads(r.stdout.strip().splitlines()[-1])
            runs["first_call_wall_s"].append(first["first_call_wall_s"])
            runs["first_call_cpu_s"].append(first["first_call_cpu_s"])
            runs["first_call_children_cpu_s"].append(first["children_cpu_s"])
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            runs["fly_cold_wall_s"].append(_timed(fly, env))
            runs["fly_warm_wall_s"].append(_timed(fly, env))
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache, DELTA_SIM_PARALLEL_COMPILE="0")
            runs["fly_cold_one_process_wall_s"].append(_timed(fly, env))
    out = {k: statistics.median(v) for k, v in runs.items()}
    out["rounds"] = runs
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="timed flights (count)")
    ap.add_argument("--batch", type=int, default=8, help="vehicles in the lockstep batch run (count)")
    ap.add_argument("--cold", type=int, nargs="?", const=3, default=0, metavar="ROUNDS",
                    help="also measure the cold start (fresh numba caches), in ROUNDS rounds (count; default 3)")
    args = ap.parse_args(argv)

    t0 = time.process_time()
    w0 = time.perf_counter()
    from delta_sim.sim import prepare, results_from, run_prepared, simulate
    from delta_sim.vehicle import load_vehicle

    veh = load_vehicle(VEHICLE)
    simulate(veh, slosh_model="bauer", duration_s=1.0)  # compile (or load the numba cache)
    compile_cpu = time.process_time() - t0
    compile_wall = time.perf_counter() - w0

    # interleaved rounds: "$tmp/sim 5 30000", then our flight, so that both see the same
    # load; the ratio is the median of the per-round ratios
    prop, whole, c_all, ratios, prop_wall, c_wall = [], [], [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        exe = build_c_reference(tmp)
        for _ in range(args.repeats):
            c_out = c_reference(exe)
            c_round = statistics.median(c_out["cpu_times"])
            c_wall.append(statistics.median(c_out["times"]))
            t = time.process_time()
            prep = prepare([veh], "bauer", 150.0, 0.005, 20.0)
            t1 = time.process_time()
            w1 = time.perf_counter()
            run_prepared(prep)
            prop_wall.append(time.perf_counter() - w1)
            t2 = time.process_time()
            res = results_from(prep)[0]
            t3 = time.process_time()
            prop.append(t2 - t1)
            whole.append(t3 - t)
            c_all.append(c_round)
            ratios.append((t2 - t1) / c_round)
    assert res.status == "ok", res.message
    c_cpu = statistics.median(c_all)
    ours_prop = statistics.median(prop)
    ours_whole = statistics.median(whole)

    t = time.process_time()
    batch = simulate([veh] * args.batch, slosh_model="bauer", duration_s=150.0)
    batch_cpu = (time.process_time() - t) / args.batch
    assert all(r.status == "ok" for r in batch)

    report = {
        "c_reference_s_per_flight": c_cpu,
        "c_reference_wall_s_per_flight": statistics.median(c_wall),
        "ours_propagation_s_per_flight": ours_prop,
        "ours_propagation_wall_s_per_flight": statistics.median(prop_wall),
        "ours_simulate_s_per_flight": ours_whole,
        "ours_batch_s_per_flight": batch_cpu,
        "flights_per_cpu_s": {"c": 1.0 / c_cpu, "ours_propagation": 1.0 / ours_prop,
                              "ours_simulate": 1.0 / ours_whole, "ours_batch": 1.0 / batch_cpu},
        "ratio_ours_over_c": {"propagation_median_of_rounds": statistics.median(ratios),
                              "propagation_rounds": ratios, "simulate": ours_whole / c_cpu,
                              "batch": batch_cpu / c_cpu},
        "first_call_cpu_s": compile_cpu, "first_call_wall_s": compile_wall,
        "load_average": os.getloadavg(),
    }
    if args.cold:
        with tempfile.TemporaryDirectory() as tmp:
            report["cold_start"] = cold_start(build_c_reference(tmp), args.cold)
        report["load_average_after_cold"] = os.getloadavg()
    print(json.dumps(report, indent=2))
    print(f"C reference: {1.0 / c_cpu:.1f} flights/s; ours: {1.0 / ours_prop:.1f} flights/s "
          f"(propagation), {1.0 / ours_whole:.1f} (whole simulate), {1.0 / batch_cpu:.1f} (batch of "
          f"{args.batch}); ratio ours/C = {statistics.median(ratios):.2f} (median of {len(ratios)} "
          f"interleaved rounds; target <= 2)", file=sys.stderr)
    if args.cold:
        c = report["cold_start"]
        print(f"cold start (medians of {args.cold} rounds, C reference {c['c_reference_s_per_flight'] * 1e3:.0f} ms "
              f"per flight in them): first simulate {c['first_call_wall_s']:.1f} s wall "
              f"({c['first_call_cpu_s']:.1f} s CPU here + {c['first_call_children_cpu_s']:.1f} s in the compiling "
              f"child); delta-sim fly --json {c['fly_cold_wall_s']:.1f} s wall cold "
              f"({c['fly_cold_one_process_wall_s']:.1f} s in one process), {c['fly_warm_wall_s']:.1f} s warm "
              f"(target: cold < 10 s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
