"""Speed benchmark (not a test): our 6-DoF flight against the C performance reference.

    python benchmarks/bench_flight.py [--rounds 9] [--batch 8] [--sizes 1,2,4,...,64]
                                      [--table-rounds 3] [--callgrind] [--cold [ROUNDS]]

In one invocation it

1. builds the C reference (``gcc -O2 -std=c11 -o $tmp/sim ../shared/perfref/sim.c -lm``,
   perfref located relative to the repository); one C run is ``$tmp/sim 3 30000`` (three
   150 s flights of the 31-state reference model, RK4, dt = 5 ms; the median of their CPU
   times is that run's C time);
2. flies vehicles/representative_booster.yaml as the file gives it (two Bauer tanks, the
   file's PD autopilot, wind, dt = 5 ms, 150 s: 30,000 RK4 steps) in ``--rounds`` short
   interleaved rounds (at least 9): each round is a C run, one flight, then a lock-step
   batch of ``--batch`` copies (the campaign batch size: ``chunk_size`` of
   configs/rotary_ascent.yaml is 8), so both see the same machine load. Timed: CPU seconds
   of the compiled propagation (:func:`delta_sim.sim.run_prepared`; numba compilation
   excluded, reported separately) and of the whole ``prepare + propagate + results``. The
   ratio of a round is ours / that round's C; reported: the median and the interquartile
   range (25 %-75 %) of the per-round ratios;
3. a table of the per-flight propagation cost versus the batch size (``--sizes``, default
   1, 2, 4, 8, 16, 32, 64), each size after its own C run, ``--table-rounds`` passes,
   medians of the per-pass ratios;
4. with ``--callgrind``: a load-independent figure, instructions executed under
   ``valgrind --tool=callgrind`` per flight: the C reference (``sim 2 30000`` minus
   ``sim 1 30000``) and ours (a process that loads the kernels and flies one warm-up
   flight, then 0, 1 or one batch of ``--batch`` flights: the differences), one flight and
   per flight of the campaign batch (slow: a cold compilation plus 1-3 min per Python run
   on the 2-core box). valgrind decodes no AVX-512, so our kernels are compiled for the host
   CPU without its AVX-512/AMX/AVX10 features (AVX2 and FMA kept) into a cache of their own:
   the count is of that code, close to but not exactly the production code; the C
   reference is gcc -O2 for baseline x86-64 (SSE2), as it is always built;
5. with ``--cold [ROUNDS]`` (default 3 rounds): the cold start in fresh processes with empty
   numba caches (``NUMBA_CACHE_DIR`` set to new temporary directories, so the checkout's
   caches are neither used nor touched), each round after a run of the C reference: wall
   and CPU time of the first ``simulate`` call (the compilation of the flight kernels; CPU
   of this process and of the child that compiles the RHS), then the wall time of
   ``delta-sim fly vehicles/representative_booster.yaml --json`` cold as shipped, cold in one
   process (``DELTA_SIM_PARALLEL_COMPILE=0``) and warm (from the cache the cold run wrote).

CPU time (``time.process_time``): the box is shared, and a ratio measured in the same round
stays meaningful when absolute times do not; the load average is recorded before and after.
The JSON report (stdout) keeps ``ratio_ours_over_c`` with ``propagation_median_of_rounds``
(one flight) and ``campaign_batch_median_of_rounds``; the summary goes to stderr.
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
sys.path.insert(0, str(ROOT / "benchmarks"))
VEHICLE = ROOT / "vehicles" / "representative_booster.yaml"

from _perfref import build_c_reference, c_reference  # noqa: E402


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
    * ``delta-sim fly ... --json`` cold as shipped (empty numba cache and empty design cache,
      ``DELTA_SIM_CACHE_DIR``) (the RHS compiled in a second process,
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
        with tempfile.TemporaryDirectory() as cache:  # empty numba and design caches, then both warm
            env = dict(os.environ, NUMBA_CACHE_DIR=cache, DELTA_SIM_CACHE_DIR=os.path.join(cache, "design"))
            runs["fly_cold_wall_s"].append(_timed(fly, env))
            runs["fly_warm_wall_s"].append(_timed(fly, env))
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache, DELTA_SIM_CACHE_DIR=os.path.join(cache, "design"),
                       DELTA_SIM_PARALLEL_COMPILE="0")
            runs["fly_cold_one_process_wall_s"].append(_timed(fly, env))
    out = {k: statistics.median(v) for k, v in runs.items()}
    out["rounds"] = runs
    return out


def quartiles(xs: list[float]) -> dict:
    """Median and interquartile range (25 % and 75 % points, ``statistics.quantiles``
    'inclusive' method) of ``xs``."""
    q1, q2, q3 = statistics.quantiles(xs, n=4, method="inclusive") if len(xs) > 1 else (xs[0],) * 3
    return {"median": q2, "q25": q1, "q75": q3, "iqr": q3 - q1}


def fly_batch(veh, n: int):
    """CPU and wall seconds of the propagation of a lock-step batch of ``n`` copies, and of
    the whole prepare + propagate + results (CPU)."""
    from delta_sim.sim import prepare, results_from, run_prepared

    t0 = time.process_time()
    prep = prepare([veh] * n, "bauer", 150.0, 0.005, 20.0)
    t1 = time.process_time()
    w1 = time.perf_counter()
    run_prepared(prep)
    w2 = time.perf_counter()
    t2 = time.process_time()
    res = results_from(prep)
    t3 = time.process_time()
    assert all(r.status == "ok" for r in res), res[0].message
    return t2 - t1, w2 - w1, t3 - t0


LAUNCHER = ROOT / "vehicles" / "representative_launcher.yaml"
C_FLIGHT_S = 150.0  #: simulated seconds of one C-reference flight


def fly_ascent(launcher) -> tuple[float, float, float]:
    """CPU seconds of one full ascent of the launcher (Bauer in every tank, file autopilots):
    the whole :func:`delta_sim.ascent.fly`, the compiled propagation inside it, and the
    simulated seconds (lift-off to cut-off)."""
    from delta_sim import ascent, sim

    spent = [0.0]
    run = sim.Prepared.run

    def timed(self, n):
        t = time.process_time()
        run(self, n)
        spent[0] += time.process_time() - t

    sim.Prepared.run = timed  # this benchmark process only: time the compiled calls
    try:
        t0 = time.process_time()
        r = ascent.fly([launcher], slosh_model="bauer")[0]
        whole = time.process_time() - t0
    finally:
        sim.Prepared.run = run
    assert r.status == "ok" and r.insertion is not None, r.message
    return whole, spent[0], float(r.t_s[-1])


_CALLGRIND_OURS = """
import sys
from delta_sim.sim import prepare, run_prepared
from delta_sim.vehicle import load_vehicle
v = load_vehicle({vehicle!r})
flights, batch = int(sys.argv[1]), int(sys.argv[2])
p = prepare([v], "bauer", 150.0, 0.005, 20.0); run_prepared(p)  # load the kernels, warm up
p = prepare([v] * 2, "bauer", 1.0, 0.005, 20.0); run_prepared(p)  # and the lock-step batch's
for _ in range(flights):
    p = prepare([v] * batch, "bauer", 150.0, 0.005, 20.0); run_prepared(p)
"""


def _instructions(cmd: list[str], tmp: str, env: dict | None = None) -> int:
    """Instructions executed by ``cmd`` (valgrind callgrind's ``I refs``)."""
    out = os.path.join(tmp, "callgrind.out")
    r = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *cmd],
                       capture_output=True, text=True, cwd=ROOT, check=True, env=env)
    for line in r.stderr.splitlines():
        if "Collected :" in line:
            return int(line.split(":")[-1].strip())
    raise RuntimeError(f"no instruction count in valgrind's output: {r.stderr[-500:]}")


def callgrind(c_exe: str, batch: int, tmp: str) -> dict:
    """Instructions per flight under callgrind (module docstring, item 4)."""
    c1 = _instructions([c_exe, "1", "30000"], tmp)
    c2 = _instructions([c_exe, "2", "30000"], tmp)
    script = os.path.join(tmp, "ours.py")
    Path(script).write_text(_CALLGRIND_OURS.format(vehicle=str(VEHICLE)))
    # valgrind decodes no AVX-512 (EVEX) instruction, and its CPUID shows another CPU (numba
    # would miss its cache, keyed by the CPU's name and features, and compile under
    # valgrind). So the kernels are compiled here, outside valgrind, into a cache of their own
    # for the host CPU with its AVX-512 / AMX / AVX10 features switched off (AVX2 and FMA
    # kept), and valgrind's runs name that same CPU: they load that code.
    import llvmlite.binding as ll
    from numba.core.codegen import get_host_cpu_features

    feats = ",".join(("-" + f[1:]) if f[1:].startswith(("avx512", "amx", "avx10")) else f
                     for f in get_host_cpu_features().split(","))
    # One BLAS thread and a fixed hash seed: OpenBLAS's idle worker threads spin for a varying
    # number of instructions (+-10-20 M of a ~510 M flight between repeats of the same run),
    # and string hashing changes Python's own path; with both fixed, two runs of one build
    # differ by a few hundred instructions
    env = dict(os.environ, NUMBA_CPU_NAME=ll.get_host_cpu_name(), NUMBA_CPU_FEATURES=feats,
               NUMBA_CACHE_DIR=os.path.join(tmp, "numba"), OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
               PYTHONHASHSEED="0")
    subprocess.run([sys.executable, script, "0", "1"], cwd=ROOT, check=True, env=env, capture_output=True)
    o0 = _instructions([sys.executable, script, "0", "1"], tmp, env)
    o1 = _instructions([sys.executable, script, "1", "1"], tmp, env)
    ob = _instructions([sys.executable, script, "1", str(batch)], tmp, env)
    c, one, per = c2 - c1, o1 - o0, (ob - o0) / batch
    return {"c_per_flight": c, "ours_single_flight": one, "ours_per_flight_at_batch": per, "batch": batch,
            "ratio_single": one / c, "ratio_batch": per / c}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=9, help="interleaved rounds (count; at least 9 for the report)")
    ap.add_argument("--batch", type=int, default=8,
                    help="campaign batch size (count; default 8 = chunk_size of configs/rotary_ascent.yaml)")
    ap.add_argument("--sizes", default="1,2,4,8,16,32,64", help="batch sizes of the table (comma-separated counts)")
    ap.add_argument("--table-rounds", type=int, default=3, help="passes over the table's sizes (count)")
    ap.add_argument("--callgrind", action="store_true",
                    help="also count instructions under valgrind callgrind (load-independent; slow)")
    ap.add_argument("--ascent-rounds", type=int, default=3,
                    help="rounds of the full-ascent cost per simulated second (count; 0: skip)")
    ap.add_argument("--cold", type=int, nargs="?", const=3, default=0, metavar="ROUNDS",
                    help="also measure the cold start (fresh numba caches), in ROUNDS rounds (count; default 3)")
    args = ap.parse_args(argv)
    sizes = [int(x) for x in args.sizes.split(",") if x.strip()]
    if args.rounds < 1 or args.batch < 1 or not sizes or min(sizes) < 1 or args.table_rounds < 0:
        ap.error("--rounds, --batch, --sizes and --table-rounds must be positive counts")
    load_before = os.getloadavg()

    t0 = time.process_time()
    w0 = time.perf_counter()
    from delta_sim.sim import simulate
    from delta_sim.vehicle import load_vehicle

    veh = load_vehicle(VEHICLE)
    simulate(veh, slosh_model="bauer", duration_s=1.0)  # compile (or load the numba cache)
    compile_cpu = time.process_time() - t0
    compile_wall = time.perf_counter() - w0
    fly_batch(veh, 1)  # warm-up

    rounds = {k: [] for k in ("c_cpu_s", "c_wall_s", "prop_cpu_s", "prop_wall_s", "whole_cpu_s",
                              "batch_cpu_s_per_flight", "ratio_single", "ratio_batch", "ratio_whole")}
    table = {n: {"cpu_s_per_flight": [], "c_cpu_s": [], "ratio": []} for n in sizes}
    with tempfile.TemporaryDirectory() as tmp:
        exe = build_c_reference(tmp)
        for _ in range(args.rounds):
            c_out = c_reference(exe)
            c = statistics.median(c_out["cpu_times"])
            prop, prop_wall, whole = fly_batch(veh, 1)
            bprop, _, _ = fly_batch(veh, args.batch)
            for k, v in (("c_cpu_s", c), ("c_wall_s", statistics.median(c_out["times"])), ("prop_cpu_s", prop),
                         ("prop_wall_s", prop_wall), ("whole_cpu_s", whole),
                         ("batch_cpu_s_per_flight", bprop / args.batch), ("ratio_single", prop / c),
                         ("ratio_batch", bprop / args.batch / c), ("ratio_whole", whole / c)):
                rounds[k].append(v)
        for _ in range(args.table_rounds):
            for n in sizes:
                c = statistics.median(c_reference(exe)["cpu_times"])
                bprop, _, _ = fly_batch(veh, n)
                table[n]["cpu_s_per_flight"].append(bprop / n)
                table[n]["c_cpu_s"].append(c)
                table[n]["ratio"].append(bprop / n / c)
        cg = callgrind(exe, args.batch, tmp) if args.callgrind else None
        asc = []
        if args.ascent_rounds > 0:
            launcher = load_vehicle(LAUNCHER)
            fly_ascent(launcher)  # warm-up (compiles nothing new: the same kernels)
            for _ in range(args.ascent_rounds):
                c = statistics.median(c_reference(exe)["cpu_times"])
                whole, prop, sim_s = fly_ascent(launcher)
                asc.append({"c_cpu_s_per_sim_s": c / C_FLIGHT_S, "ours_cpu_s_per_sim_s": whole / sim_s,
                            "ours_propagation_cpu_s_per_sim_s": prop / sim_s, "simulated_s": sim_s})

    single = quartiles(rounds["ratio_single"])
    batch = quartiles(rounds["ratio_batch"])
    med = {k: statistics.median(v) for k, v in rounds.items()}
    report = {
        "rounds": args.rounds,
        "c_reference_s_per_flight": med["c_cpu_s"],
        "c_reference_wall_s_per_flight": med["c_wall_s"],
        "ours_propagation_s_per_flight": med["prop_cpu_s"],
        "ours_propagation_wall_s_per_flight": med["prop_wall_s"],
        "ours_simulate_s_per_flight": med["whole_cpu_s"],
        "campaign_batch_size": args.batch,
        "ours_campaign_batch_s_per_flight": med["batch_cpu_s_per_flight"],
        "flights_per_cpu_s": {"c": 1.0 / med["c_cpu_s"], "ours_propagation": 1.0 / med["prop_cpu_s"],
                              "ours_simulate": 1.0 / med["whole_cpu_s"],
                              "ours_campaign_batch": 1.0 / med["batch_cpu_s_per_flight"]},
        "ratio_ours_over_c": {
            "propagation_median_of_rounds": single["median"], "propagation_iqr": [single["q25"], single["q75"]],
            "campaign_batch_median_of_rounds": batch["median"], "campaign_batch_iqr": [batch["q25"], batch["q75"]],
            "simulate_median_of_rounds": med["ratio_whole"],
            "propagation_rounds": rounds["ratio_single"], "campaign_batch_rounds": rounds["ratio_batch"],
        },
        "batch_table": [{"batch": n, "s_per_flight": statistics.median(t["cpu_s_per_flight"]),
                         "c_s_per_flight": statistics.median(t["c_cpu_s"]),
                         "ratio_median": statistics.median(t["ratio"])}
                        for n, t in table.items() if t["ratio"]],
        "rounds_raw": rounds,
        "first_call_cpu_s": compile_cpu, "first_call_wall_s": compile_wall,
        "load_average_before": load_before, "load_average": os.getloadavg(),
    }
    if cg is not None:
        report["callgrind_instructions"] = cg
    if asc:
        med_a = {k: statistics.median([a[k] for a in asc]) for k in asc[0]}
        report["full_ascent"] = {**med_a, "rounds": len(asc),
                                 "ratio_per_simulated_s": med_a["ours_cpu_s_per_sim_s"] / med_a["c_cpu_s_per_sim_s"],
                                 "ratio_propagation_per_simulated_s":
                                     med_a["ours_propagation_cpu_s_per_sim_s"] / med_a["c_cpu_s_per_sim_s"]}
    if args.cold:
        with tempfile.TemporaryDirectory() as tmp:
            report["cold_start"] = cold_start(build_c_reference(tmp), args.cold)
        report["load_average_after_cold"] = os.getloadavg()
    print(json.dumps(report, indent=2))

    err = sys.stderr
    print(f"load average before / after: {' '.join(f'{x:.1f}' for x in load_before)} / "
          f"{' '.join(f'{x:.1f}' for x in report['load_average'])} (2 cores)", file=err)
    print(f"C reference: {med['c_cpu_s'] * 1e3:.1f} ms CPU per flight (median of {args.rounds} rounds; "
          f"{med['c_wall_s'] * 1e3:.1f} ms wall)", file=err)
    print(f"single flight: {med['prop_cpu_s'] * 1e3:.1f} ms CPU propagation, {med['whole_cpu_s'] * 1e3:.1f} ms "
          f"whole; ratio ours/C {single['median']:.2f} (IQR {single['q25']:.2f}-{single['q75']:.2f}, "
          f"{args.rounds} interleaved rounds; target <= 1.2)", file=err)
    print(f"campaign batch of {args.batch}: {med['batch_cpu_s_per_flight'] * 1e3:.1f} ms CPU per flight; ratio "
          f"ours/C {batch['median']:.2f} (IQR {batch['q25']:.2f}-{batch['q75']:.2f}; target <= 1.0)", file=err)
    if report["batch_table"]:
        print("per-flight propagation cost vs batch size (medians of "
              f"{args.table_rounds} passes, each size after its own C run):", file=err)
        print("  batch   ms/flight   C ms/flight   ours/C", file=err)
        for row in report["batch_table"]:
            print(f"  {row['batch']:5d}   {row['s_per_flight'] * 1e3:9.1f}   {row['c_s_per_flight'] * 1e3:11.1f}"
                  f"   {row['ratio_median']:6.2f}", file=err)
    if cg is not None:
        print(f"callgrind instructions per flight: C {cg['c_per_flight'] / 1e6:.0f} M; ours "
              f"{cg['ours_single_flight'] / 1e6:.0f} M single ({cg['ratio_single']:.2f}x), "
              f"{cg['ours_per_flight_at_batch'] / 1e6:.0f} M per flight in a batch of {args.batch} "
              f"({cg['ratio_batch']:.2f}x)", file=err)
    if asc:
        a = report["full_ascent"]
        print(f"full ascent (launcher, {a['simulated_s']:.0f} s lift-off to cut-off, Bauer in 2 tanks per stage, "
              f"5 phases, UPFG every 1 s): {a['ours_cpu_s_per_sim_s'] * 1e3:.2f} ms CPU per simulated s "
              f"({a['ours_propagation_cpu_s_per_sim_s'] * 1e3:.2f} ms in the compiled propagation) against the C "
              f"reference's {a['c_cpu_s_per_sim_s'] * 1e3:.2f} ms per simulated s (a 150 s two-tank flight): "
              f"ratio {a['ratio_per_simulated_s']:.2f} ({a['ratio_propagation_per_simulated_s']:.2f} propagation "
              f"only; median of {a['rounds']} rounds)", file=err)
    if args.cold:
        c = report["cold_start"]
        print(f"cold start (medians of {args.cold} rounds, C reference {c['c_reference_s_per_flight'] * 1e3:.0f} ms "
              f"per flight in them): first simulate {c['first_call_wall_s']:.1f} s wall "
              f"({c['first_call_cpu_s']:.1f} s CPU here + {c['first_call_children_cpu_s']:.1f} s in the compiling "
              f"child); delta-sim fly --json {c['fly_cold_wall_s']:.1f} s wall cold "
              f"({c['fly_cold_one_process_wall_s']:.1f} s in one process), {c['fly_warm_wall_s']:.1f} s warm "
              f"(target: cold < 10 s)", file=err)
    return 0


if __name__ == "__main__":
    sys.exit(main())
