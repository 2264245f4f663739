"""Speed benchmark (not a test): what the campaign machinery costs on top of the flights,
and the wall time of 1000 paired draws beside the C reference.

    python benchmarks/bench_campaign.py [--config configs/rotary_ascent.yaml] [--draws 24]
                                        [--repeats 3] [--wall-draws 1000] [--workers 2]
    python benchmarks/bench_campaign.py --memory 1000 20000
    python benchmarks/bench_campaign.py --report-rows 1000 10000 100000

In one invocation, after a warm-up (numba compilation / cache load excluded):

1. **single flight**: ``simulate([nominal vehicle])`` of the campaign's models, one at a time
   -> the propagator's flights per second for one vehicle;
2. **flights only**: the campaign's exact batches (same draws, same chunks, same models)
   through ``simulate`` with the vehicles built beforehand -> flights per second;
3. **campaign**: the whole campaign in this process (``workers=1``: sampling, vehicle
   building, flights, detection, tables, parquet parts, manifest, consolidation) ->
   flights per second, and the machinery's cost ``(campaign - flights only) / flights only``
   (the target is < 10 %), with the per-stage wall times the chunks record; the same cost
   measured within each campaign run, its CPU time outside ``RealBackend.simulate`` over its
   CPU time inside (timed by a wrapper: on a shared box whose speed drifts between runs, a
   ratio of one run's own parts is steadier than a difference of two runs); and that cost
   split into its once-per-campaign part (``ResultStore.open``, timed by a wrapper this
   benchmark installs) and the rest per draw (the consolidation too: it reads every part),
   projected to the target's 1000 draws (``(1000 x per draw + once) / (1000 x flights per
   draw)``): at 24 draws the once-per-campaign part weighs ~40 times what it does at 1000;
   and the machinery alone: whole campaigns whose flights are replayed from memory
   (:func:`machinery_alone`), per draw and against the flights-only cost per draw; at
   ``--draws`` and at ``--alone-draws`` (default 96), and the straight line through the two
   sizes split into a cost per campaign and a cost per draw, projected to 1000 draws (the
   replayed flights make the second size cheap: the draws are flown once).

4. **wall time**: the campaign file's first ``--wall-draws`` draws (default 1000: the
   target "1000 paired draws in under 60 s on the 2-core machine", issue 15) through
   ``run_campaign`` with ``--workers`` processes, wall clock; below 1000 the campaign runs
   with N/2 and N draws and the straight line through the two (the pool's start-up is a
   fixed cost) is extrapolated to 1000 and printed as such (``extrapolated``);
5. the **C reference** (``../shared/perfref/sim.c``, gcc -O2, one 150 s flight) timed in
   each repetition: the per-flight CPU ratio ours (flights only, i.e. in the campaign's
   lock-step batches) / C.

CPU time (``time.process_time``) of this process, medians over ``--repeats`` alternating
repetitions: the box is shared, and ratios measured in one invocation stay meaningful when
absolute times do not. The load average is printed before and after.

**Memory at scale** (``--memory 1000 10000 ...``): the peak resident set size
(``ru_maxrss``) of a fresh process that runs a campaign of that many draws, and of another
that writes its report, with the fast stand-in flight of ``montecarlo.testing.FakeBackend``
(the machinery-test campaign, 12 s flights at dt 0.01 s, histories of flagged runs kept):
the machinery's memory, not the propagator's. Bounded memory means the peak grows far more
slowly than the draws; the rows themselves (a few hundred bytes each) are the floor.

**The report at scale** (``--report-rows 1000 10000 100000``): the peak resident memory of
``delta-sim report`` in a fresh process on synthetic stores of that many quickstart draws,
tiled from a 10-draw real quickstart campaign and written with the store's own writer
(:func:`synthesise_store`), with the template's flags everywhere and in 1 % of the draws
(docs/campaigns.md, "Scale: memory").
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _perfref import build_c_reference, c_flight_s  # noqa: E402

from montecarlo.engine import plan_chunks, run_campaign  # noqa: E402
from montecarlo.runner import RealBackend  # noqa: E402
from montecarlo.sampling import dispersed_mapping  # noqa: E402
from montecarlo.schema import load_campaign  # noqa: E402


#: CPU seconds of the campaign's once-per-campaign work (opening its directory: the lock, the
#: manifest, the campaign files, the provenance), summed by a wrapper :func:`install_timers`
#: installs. (The consolidation of runs.parquet at the end reads every part, ~1 ms per draw
#: measured at 24 and 96 draws: it is counted with the per-draw part.)
FIXED_S = [0.0]
#: CPU seconds inside ``RealBackend.simulate`` (the flights: preparation, propagation, results),
#: summed by a wrapper :func:`install_timers` installs: the campaign's CPU time less this
#: is its machinery measured in the same run, not as a difference of two runs on a shared box
SIM_S = [0.0]


def install_timers() -> None:
    """Wrap ``ResultStore.open`` (this process only: the part of the machinery that does not
    grow with the draws, so that the rest, per draw, can be projected to the target's 1000)
    and ``RealBackend.simulate`` with CPU timers summing into :data:`FIXED_S` and :data:`SIM_S`."""
    from montecarlo.store import ResultStore

    def timed(f, acc):
        def g(*a, **k):
            t0 = time.process_time()
            try:
                return f(*a, **k)
            finally:
                acc[0] += time.process_time() - t0
        return g

    ResultStore.open = classmethod(timed(ResultStore.open.__func__, FIXED_S))
    RealBackend.simulate = timed(RealBackend.simulate, SIM_S)


def machinery_alone(campaign, repeats: int) -> list[float]:
    """CPU seconds of whole campaigns (``workers=1``) whose flights are replayed from memory:
    each batch is flown once, then its results are handed back again. What is left is the
    machinery alone, free of the flights' run-to-run noise on a shared box."""
    cache: dict = {}
    fly = RealBackend.simulate

    def replay(self, vehicles, **kw):
        key = (tuple(v.name for v in vehicles), kw["slosh_model"])
        if key not in cache:
            cache[key] = fly(self, vehicles, **kw)
        return cache[key]

    RealBackend.simulate = replay
    try:
        with tempfile.TemporaryDirectory() as tmp:
            run_campaign(campaign, Path(tmp) / "fill", workers=1, progress=False)
            out = []
            for k in range(repeats):
                t0 = time.process_time()
                run_campaign(campaign, Path(tmp) / f"m{k}", workers=1, progress=False)
                out.append(time.process_time() - t0)
    finally:
        RealBackend.simulate = fly
    return out


def flights_only(campaign, chunks, backend, vehicles) -> float:
    spec = campaign.spec
    t0 = time.process_time()
    for ids in chunks:
        for model in campaign.models:
            backend.simulate([vehicles[r] for r in ids], slosh_model=model, duration_s=spec.duration_s,
                             dt_s=spec.dt_s, output_rate_hz=spec.output.sample_rate_hz)
    return time.process_time() - t0


def single_flights(campaign, backend, n: int) -> float:
    spec = campaign.spec
    v = backend.build_vehicle(campaign.vehicle_mapping, "nominal")
    t0 = time.process_time()
    for _ in range(n):
        for model in campaign.models:
            backend.simulate([v], slosh_model=model, duration_s=spec.duration_s, dt_s=spec.dt_s,
                             output_rate_hz=spec.output.sample_rate_hz)
    return (time.process_time() - t0) / (n * len(campaign.models))


def _memory_campaign(tmp: Path, draws: int):
    """The machinery-test campaign with ``draws`` draws of a 12 s stand-in flight."""
    import shutil

    data = ROOT / "tests" / "data" / "campaigns"
    text = (data / "fake_campaign.yaml").read_text()
    for old, new in {"draws: 6": f"draws: {draws}", "duration_s: 120.0": "duration_s: 12.0",
                     "dt_s: 0.002": "dt_s: 0.01", "chunk_size: 2": "chunk_size: 50",
                     "window_s: 3.0": "window_s: 2.0", "min_duration_s: 20.0": "min_duration_s: 4.0",
                     "growth_window_s: 10.0": "growth_window_s: 4.0"}.items():
        assert old in text, old
        text = text.replace(old, new)
    shutil.copy(data / "fake_vehicle.yaml", tmp / "fake_vehicle.yaml")
    (tmp / "mem.yaml").write_text(text)
    return tmp / "mem.yaml"


def _memory_child(phase: str, draws: int, tmp: str) -> None:
    """One phase in this fresh process; print its peak RSS (MiB) and wall time (s)."""
    import resource

    from montecarlo.testing import FAKE_BACKEND

    tmp = Path(tmp)
    t0 = time.perf_counter()
    if phase == "campaign":
        c = load_campaign(_memory_campaign(tmp, draws), backend=FAKE_BACKEND)
        run_campaign(c, tmp / "out", workers=1, backend=FAKE_BACKEND, progress=False)
    else:
        from montecarlo.report import build_report

        build_report(tmp / "out", tmp / "report")
    wall = time.perf_counter() - t0
    print(f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0:.1f} {wall:.1f}")


def memory(sizes: list[int]) -> None:
    import subprocess

    print("draws  campaign peak RSS MiB (wall s)  report peak RSS MiB (wall s)  runs.parquet MiB")
    for n in sizes:
        with tempfile.TemporaryDirectory() as tmp:
            out = []
            for phase in ("campaign", "report"):
                r = subprocess.run([sys.executable, __file__, "--memory-child", phase, str(n), tmp],
                                   capture_output=True, text=True, check=True)
                out.append(r.stdout.split())
            size = (Path(tmp) / "out" / "runs.parquet").stat().st_size / 2**20
        print(f"{n:6d}  {out[0][0]:>10} ({out[0][1]:>6})            {out[1][0]:>10} ({out[1][1]:>6})          {size:.2f}",
              flush=True)


# ----------------------------------------------------------- the report's memory at scale
#: draws of the real template campaign the synthetic stores are tiled from
TEMPLATE_DRAWS = 10
#: draws per chunk of a synthetic store (the histories of its first TEMPLATE_DRAWS draws kept)
SYNTH_CHUNK = 1000


def _quickstart_text(draws: int) -> str:
    """configs/quickstart.yaml with ``draws`` draws, its vehicle path absolute."""
    text = (ROOT / "configs" / "quickstart.yaml").read_text()
    for old, new in {"draws: 20\n": f"draws: {draws}\n",
                     "vehicle: ../vehicles/": f"vehicle: {ROOT / 'vehicles'}/"}.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


def synthesise_store(template: Path, draws: int, out: Path, tmp: Path, rare: bool = False) -> None:
    """A results directory of ``draws`` quickstart draws written by the store's own writer
    (``ResultStore.write_chunk``, ``consolidate``): draw ``r`` carries the rows of the
    template campaign's draw ``r % TEMPLATE_DRAWS`` (run id ``r``); each chunk of
    ``SYNTH_CHUNK`` draws keeps the template's histories for its first template-size draws.
    ``rare``: every flag (each boolean column) is False outside those first draws, so 1 % of
    the draws carry the template's flags (a campaign of rare events: few runs listed)."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    from montecarlo.runner import ChunkResult
    from montecarlo.store import ResultStore

    (tmp / "synth.yaml").write_text(_quickstart_text(draws))
    campaign = load_campaign(tmp / "synth.yaml")
    rows = pd.concat([pd.read_parquet(f) for f in sorted((template / "parts").glob("*.parquet"))])
    rows = rows.sort_values(["run_id", "model"], kind="stable").reset_index(drop=True)
    hist = {m.name.split("=", 1)[1]: pa.concat_tables([pq.read_table(f) for f in sorted(m.glob("*.parquet"))])
            for m in sorted((template / "histories").glob("model=*"))}
    store = ResultStore.open(out, campaign, resume=False)
    try:
        for first in range(0, draws, SYNTH_CHUNK):
            ids = list(range(first, min(first + SYNTH_CHUNK, draws)))
            reps = -(-len(ids) // TEMPLATE_DRAWS)
            chunk = pd.concat([rows] * reps, ignore_index=True)
            chunk["run_id"] = chunk["run_id"] + first + TEMPLATE_DRAWS * (chunk.index // len(rows))
            chunk = chunk[chunk["run_id"] <= ids[-1]].reset_index(drop=True)
            # distinct values (as real draws have; tiled copies would compress away in parquet):
            # a relative jitter of at most 1e-9, deterministic in the run id
            jitter = 1.0 + 1e-9 * ((chunk["run_id"].to_numpy() * 7919) % 1_000_003) / 1_000_003
            for c in chunk.columns:
                if chunk[c].dtype == "float64":
                    chunk[c] = chunk[c] * jitter
                elif rare and chunk[c].dtype == "bool":
                    chunk[c] = chunk[c] & (chunk["run_id"] - first < TEMPLATE_DRAWS)
            hs = {m: t.set_column(0, "run_id", pc.add(t.column("run_id"), first)) for m, t in hist.items()}
            hs = {m: t.filter(pc.less_equal(t.column("run_id"), ids[-1])) for m, t in hs.items()}
            store.write_chunk(ChunkResult(ids, _part_table(chunk), hs), int(chunk["rotary"].sum()))
        store.consolidate(campaign)
    finally:
        store.close()


def _part_table(frame):
    """A synthesised chunk's rows as a real chunk's table (``montecarlo.runner.tabulate``):
    text as arrow's ``string`` (pandas' ``str`` columns convert to ``large_string``), no
    pandas metadata."""
    import pyarrow as pa

    table = pa.Table.from_pandas(frame, preserve_index=False)
    types = [pa.string() if pa.types.is_large_string(f.type) else f.type for f in table.schema]
    return table.cast(pa.schema([pa.field(f.name, t) for f, t in zip(table.schema, types)])).replace_schema_metadata(None)


#: The report in a fresh process importing only what ``delta-sim report`` imports; prints its
#: peak RSS (MiB) and wall time (s). The peak is the kernel's high-water mark of this
#: program's own memory (``VmHWM``): ``ru_maxrss`` would also count the pages of the
#: (larger) benchmark process it was forked from, which Linux folds in at ``exec``.
REPORT_CHILD = """
import resource, sys, time
from montecarlo.report import build_report
t0 = time.perf_counter()
build_report(sys.argv[1], sys.argv[2])
wall = time.perf_counter() - t0
try:
    hwm = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM:")) / 1024.0
except OSError:  # not Linux
    hwm = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(f"{hwm:.1f} {wall:.1f}")
"""


def report_memory(sizes: list[int]) -> None:
    """Peak RSS of ``delta-sim report`` on synthetic quickstart stores of ``sizes`` draws, with
    the template's flags everywhere (20 % of the Bauer runs rotary, every such run listed in
    report.json) and with them in 1 % of the draws only (``rare``)."""
    import subprocess

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        template = tmp / "template"
        run_campaign(load_campaign_text(tmp, _quickstart_text(TEMPLATE_DRAWS)), template, workers=1, progress=False)
        print(f"template: configs/quickstart.yaml, {TEMPLATE_DRAWS} draws flown; stores tiled from it")
        print("flags  draws    rows  runs listed  runs.parquet MiB  report peak RSS MiB  report wall s")
        for rare in (False, True):
            for n in sizes:
                d = tmp / f"store{n}"
                synthesise_store(template, n, d, tmp, rare=rare)
                r = subprocess.run([sys.executable, "-c", REPORT_CHILD, str(d), str(tmp / f"report{n}")],
                                   capture_output=True, text=True, check=True,
                                   env={**os.environ, "PYTHONPATH": str(ROOT)})
                rss, wall = r.stdout.split()
                size = (d / "runs.parquet").stat().st_size / 2**20
                js = json.loads((tmp / f"report{n}" / "report.json").read_text())
                listed = (len(js["rotary_episodes"]) + sum(len(p["discordant"]) for p in js["paired"])
                          + len(js.get("requirement_violations", [])))
                print(f"{'1 %' if rare else 'all':>5} {n:6d} {2 * n:7d}  {listed:11d}  {size:16.2f}  {rss:>19}  {wall:>13}",
                      flush=True)
                shutil.rmtree(d)
                shutil.rmtree(tmp / f"report{n}")


def load_campaign_text(tmp: Path, text: str):
    (tmp / "template.yaml").write_text(text)
    return load_campaign(tmp / "template.yaml")


def main() -> None:
    if len(sys.argv) == 5 and sys.argv[1] == "--memory-child":
        return _memory_child(sys.argv[2], int(sys.argv[3]), sys.argv[4])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "rotary_ascent.yaml"), help="campaign file")
    ap.add_argument("--draws", type=int, default=24, help="draws flown (count; overrides the file's)")
    ap.add_argument("--repeats", type=int, default=3, help="alternating repetitions (count)")
    ap.add_argument("--alone-draws", type=int, default=96,
                    help="a second size for the machinery alone (count; skipped unless above --draws)")
    ap.add_argument("--memory", type=int, nargs="+", metavar="DRAWS",
                    help="instead: peak resident memory of a stand-in campaign and its report at these draws")
    ap.add_argument("--report-rows", type=int, nargs="+", metavar="DRAWS",
                    help="instead: peak resident memory of `report` on synthetic quickstart stores of these draws")
    ap.add_argument("--wall-draws", type=int, default=1000,
                    help="draws of the wall-clock run (count; below 1000 the time is extrapolated to 1000; 0 skips)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="worker processes of the wall-clock run (count; default: the number of CPUs)")
    args = ap.parse_args()
    if args.memory:
        return memory(args.memory)
    if args.report_rows:
        return report_memory(args.report_rows)
    load_before = os.getloadavg()
    ctmp = tempfile.TemporaryDirectory()
    c_exe = build_c_reference(ctmp.name)

    c = load_campaign(args.config)
    c = dataclasses.replace(c, spec=c.spec.model_copy(update={"draws": args.draws}))
    backend = RealBackend()
    chunks = plan_chunks(list(range(args.draws)), c.spec.chunk_size)
    vehicles = {r: backend.build_vehicle(dispersed_mapping(c, r)[0], f"run {r}") for r in range(args.draws)}
    n_flights = args.draws * len(c.models)

    # warm-up: compilation / cache load of every model, and of the machinery's imports
    with tempfile.TemporaryDirectory() as tmp:
        warm = dataclasses.replace(c, spec=c.spec.model_copy(update={"draws": 1}))
        run_campaign(warm, Path(tmp) / "w", workers=1, progress=False)

    install_timers()
    single, only, camp, fixed, inside, stages, c_ref = [], [], [], [], [], [], []
    for _ in range(args.repeats):
        c_ref.append(c_flight_s(c_exe))
        single.append(single_flights(c, backend, 2))
        only.append(flights_only(c, chunks, backend, vehicles))
        with tempfile.TemporaryDirectory() as tmp:
            FIXED_S[0] = SIM_S[0] = 0.0
            t0 = time.process_time()
            s = run_campaign(c, Path(tmp) / "o", workers=1, progress=False)
            camp.append(time.process_time() - t0)
            fixed.append(FIXED_S[0])
            inside.append(SIM_S[0])

            m = json.loads((Path(tmp) / "o" / "manifest.json").read_text())
            st: dict = {}
            for ch in m["chunks"].values():
                for k, v in ch["timings"].items():
                    st[k] = st.get(k, 0.0) + v
            st["chunks_s"] = sum(ch["total_s"] for ch in m["chunks"].values())
            stages.append(st)
            assert len(s.runs) == n_flights  # read while the directory exists

    t_single = statistics.median(single)
    t_only = statistics.median(only)
    t_camp = statistics.median(camp)
    span = f"{c.spec.duration_s} s" if c.spec.duration_s else "burnout"
    print(f"campaign {c.spec.name}: {args.draws} draws x {len(c.models)} models = {n_flights} flights of "
          f"{span}, chunks of {c.spec.chunk_size}, dt {c.spec.dt_s} s")
    print(f"single flight (N = 1)      : {1.0 / t_single:8.2f} flights / CPU-s  ({t_single * 1e3:.0f} ms each)")
    print(f"flights only (the batches) : {n_flights / t_only:8.2f} flights / CPU-s  ({t_only:.2f} s)")
    print(f"campaign (all machinery)   : {n_flights / t_camp:8.2f} flights / CPU-s  ({t_camp:.2f} s)")
    print(f"machinery cost over the flights: {100.0 * (t_camp - t_only) / t_only:+.1f} %  (target < 10 %)")
    # measured inside each campaign run: its CPU outside simulate over its CPU inside simulate
    # (a ratio of one run's own parts: the box's load drift between runs cancels)
    share = statistics.median((cp - si) / si for cp, si in zip(camp, inside))
    print(f"  measured within each campaign (CPU outside / inside simulate): {100.0 * share:+.1f} %")
    # per repetition: that machinery less its once-per-campaign part, per draw; projected to 1000
    per_draw = statistics.median((cp - si - fx) / args.draws for cp, si, fx in zip(camp, inside, fixed))
    t_fixed = statistics.median(fixed)
    t_inside = statistics.median(inside)
    share_1000 = 100.0 * (1000 * per_draw + t_fixed) / (1000 * t_inside / args.draws)
    print(f"  of which once per campaign (opening the directory): {t_fixed:.3f} s; the rest "
          f"{per_draw * 1e3:.2f} ms per draw; at 1000 draws: {share_1000:+.1f} %")
    alone = machinery_alone(c, args.repeats)
    m_draw = statistics.median(alone) / args.draws
    print(f"  the machinery alone (the flights replayed from memory): {m_draw * 1e3:.2f} ms per draw "
          f"(min {min(alone) / args.draws * 1e3:.2f}), {100.0 * m_draw / (t_only / args.draws):+.1f} % of "
          "the flights' cost per draw")
    if args.alone_draws > args.draws:
        # the machinery alone at a second size, and the straight line through the two: its cost
        # per campaign (opening the directory, the consolidation's set-up: ~40 ms, which 24
        # draws share and 1000 hardly feel) apart from its cost per draw
        big = dataclasses.replace(c, spec=c.spec.model_copy(update={"draws": args.alone_draws}))
        alone_big = machinery_alone(big, args.repeats)
        a_small, a_big = statistics.median(alone), statistics.median(alone_big)
        slope = (a_big - a_small) / (args.alone_draws - args.draws)
        once = a_small - slope * args.draws
        print(f"  the machinery alone at {args.alone_draws} draws: {a_big / args.alone_draws * 1e3:.2f} ms per draw; "
              f"through both sizes {once * 1e3:.0f} ms per campaign + {slope * 1e3:.2f} ms per draw; at 1000 draws "
              f"{100.0 * (once + 1000 * slope) / (1000 * t_only / args.draws):+.1f} % of the flights' cost")
    st = {k: statistics.median(d[k] for d in stages) for k in stages[0]}
    print("chunk stages (wall s, median): " + ", ".join(f"{k} {v:.3f}" for k, v in st.items()))
    print(f"  of which outside simulate: {100.0 * (st['chunks_s'] - st['flight_s']) / st['flight_s']:.1f} % "
          "(sampling + vehicle build + detection + tables)")
    t_c = statistics.median(c_ref)
    print(f"C reference: {t_c * 1e3:.1f} ms CPU per flight (median of {len(c_ref)} runs, one per repetition); "
          f"ours/C per flight: {t_single / t_c:.2f} single, {t_only / n_flights / t_c:.2f} in the campaign's "
          f"batches of {c.spec.chunk_size}, {t_camp / n_flights / t_c:.2f} with all the machinery")
    if args.wall_draws > 0:
        n = args.wall_draws

        def wall_of(draws: int) -> float:
            cw = dataclasses.replace(c, spec=c.spec.model_copy(update={"draws": draws}))
            with tempfile.TemporaryDirectory() as tmp:
                w0 = time.perf_counter()
                run_campaign(cw, Path(tmp) / "wall", workers=args.workers, progress=False)
                return time.perf_counter() - w0

        c_before = c_flight_s(c_exe)
        if n >= 1000:
            w = wall_of(n)
            est, how = w * 1000.0 / n, f"measured ({n} draws)"
        else:  # a straight line through N/2 and N draws: the fixed cost (pool start-up) apart
            n1 = max(1, n // 2)
            w1, w = wall_of(n1), wall_of(n)
            slope = (w - w1) / (n - n1) if n > n1 else w / n
            est = w + slope * (1000 - n)
            how = (f"extrapolated from {n1} draws ({w1:.1f} s) and {n} draws ({w:.1f} s): "
                   f"{slope * 1e3:.0f} ms per draw, {w - slope * n:.1f} s fixed")
        c_after = c_flight_s(c_exe)
        print(f"1000 paired draws ({len(c.models)} models, {1000 * len(c.models)} flights), {args.workers} workers: "
              f"{est:.1f} s wall, {how} (target < 60 s); C reference {c_before * 1e3:.1f} / {c_after * 1e3:.1f} ms "
              f"per flight before / after; {1000 * len(c.models)} C flights would take "
              f"{1000 * len(c.models) * statistics.median([c_before, c_after]) / args.workers:.1f} s on "
              f"{args.workers} cores")
    print(f"load average before / after: {' '.join(f'{x:.1f}' for x in load_before)} / "
          f"{' '.join(f'{x:.1f}' for x in os.getloadavg())} (2 cores)")
    ctmp.cleanup()


if __name__ == "__main__":
    main()
