"""Speed benchmark (not a test): cold and warm wall times of the ``delta-sim`` commands a
user waits on, beside the C reference's time measured in the same rounds.

    python benchmarks/bench_cli.py [--rounds 3] [--warm 3] [--no-cold]

Commands (each a fresh process, ``delta-sim`` as installed, else ``python -m delta_sim``):

* ``delta-sim fly vehicles/representative_booster.yaml --json`` (designed autopilot, to
  burnout, about 159 s of flight);
* ``delta-sim tank --radius 1.83 --fill-height 10 --accel 9.80665 --json``;
* ``delta-sim replay DIR --run 0 --json``, DIR a tiny campaign (2 draws of
  configs/quickstart.yaml, 30 s flights) made in a temporary folder before the timing;
* the **numba floor**: a fresh Python process that loads one trivial cached numba function
  (``x + 1.0``) and calls it. Every command above pays this start-up (numba's import, its
  target's initialisation and, through numba's BLAS check, scipy.linalg's import), which this
  package cannot shorten without patching numba; ``warm - floor`` is the part that is ours.

**Cold**: empty numba cache (``NUMBA_CACHE_DIR``) and empty design cache
(``DELTA_SIM_CACHE_DIR``), both new temporary folders, so the checkout's and the user's
caches are neither used nor touched. **Warm**: the same folders after the cold run, the
median of ``--warm`` runs. Each round starts with a run of the C reference
(``../shared/perfref/sim.c``, gcc -O2, three 150 s flights): the CPU time of one of its
flights, and the wall time of the whole ``sim 1 30000`` process (the C reference's own
"answer one flight from the command line"), reported beside ours. The load average is
recorded before and after: on a shared box wall times move with it (the CPU seconds of each
command, user + system of it and its children, are printed beside); compare the C time of
the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from _perfref import build_c_reference, c_flight_s  # noqa: E402

VEHICLE = ROOT / "vehicles" / "representative_booster.yaml"

FLOOR_SCRIPT = """from numba import njit


@njit(cache=True)
def f(x):
    return x + 1.0


print(f(1.0))
"""


def delta_sim_cmd() -> list[str]:
    exe = Path(sys.executable).with_name("delta-sim")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "delta_sim"]


def env_with(**kw) -> dict:
    """This process's environment, this checkout first on ``PYTHONPATH`` (the code timed is
    the checkout's, whatever the installed ``delta-sim`` points at), plus ``kw``, without
    ``PYTHONDONTWRITEBYTECODE``: a warm command reads its modules' bytecode from
    ``__pycache__`` as an installed package's do (with it set, every run compiles ~40 of
    this package's modules from source: ~0.09 s of a warm ``fly``)."""
    pp = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    env = dict(os.environ, PYTHONPATH=pp, **kw)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def timed(cmd: list[str], env: dict) -> tuple[float, float]:
    """Wall seconds of ``cmd`` (must exit 0) and the CPU seconds (user + system) of it and
    of the children it waited for."""
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    w = time.perf_counter()
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=ROOT)
    t = time.perf_counter() - w
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr[-800:]}")
    return t, (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)


def tiny_campaign(tmp: Path, env: dict) -> Path:
    """A 2-draw, 30 s campaign of configs/quickstart.yaml's dispersions, flown in ``tmp`` (30 s:
    longer than the file's growth window, 27 s, which validation requires)."""
    import yaml

    cfg = yaml.safe_load((ROOT / "configs" / "quickstart.yaml").read_text())
    cfg.update(name="bench-cli", draws=2, duration_s=30.0, chunk_size=2,
               vehicle=str(VEHICLE), output={**cfg["output"], "keep_histories": "none"})
    path = tmp / "tiny.yaml"
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    out = tmp / "tiny"
    r = subprocess.run([*delta_sim_cmd(), "campaign", str(path), "--out", str(out), "--workers", "1",
                        "--no-progress"], env=env, capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        raise SystemExit(f"bench_cli: the tiny campaign failed (status {r.returncode}): {r.stderr.strip()}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="rounds, each with its own C run and fresh caches (count)")
    ap.add_argument("--warm", type=int, default=3, help="warm runs per command and round (count)")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold runs (warm only, from a cache made once)")
    args = ap.parse_args(argv)
    if args.rounds < 1 or args.warm < 1:
        ap.error("--rounds and --warm must be positive counts")
    ds = delta_sim_cmd()
    load_before = os.getloadavg()
    res: dict = {"c_cpu_s_per_flight": [], "c_process_wall_s": []}
    with tempfile.TemporaryDirectory() as tmp_s:
        tmp = Path(tmp_s)
        exe = build_c_reference(tmp_s)
        setup = tmp / "setup"
        env0 = env_with(NUMBA_CACHE_DIR=str(setup / "numba"), DELTA_SIM_CACHE_DIR=str(setup / "design"))
        camp = tiny_campaign(tmp, env0)
        floor = tmp / "numba_floor.py"
        floor.write_text(FLOOR_SCRIPT)
        commands = {
            "fly --json": [*ds, "fly", str(VEHICLE), "--json"],
            "tank --json": [*ds, "tank", "--radius", "1.83", "--fill-height", "10", "--accel", "9.80665", "--json"],
            "replay --json": [*ds, "replay", str(camp), "--run", "0", "--json"],
            "numba floor": [sys.executable, str(floor)],
        }
        for name in commands:
            for k in ("cold_wall_s", "cold_cpu_s", "warm_wall_s", "warm_cpu_s"):
                res[f"{name} {k}"] = []
        for r in range(args.rounds):
            res["c_cpu_s_per_flight"].append(c_flight_s(exe))
            w = time.perf_counter()
            subprocess.run([exe, "1", "30000"], check=True, capture_output=True)
            res["c_process_wall_s"].append(time.perf_counter() - w)
            for name, cmd in commands.items():
                if args.no_cold:
                    env = env0
                else:
                    cache = tmp / f"round{r}-{name.split()[0]}"
                    env = env_with(NUMBA_CACHE_DIR=str(cache / "numba"), DELTA_SIM_CACHE_DIR=str(cache / "design"))
                    w, c = timed(cmd, env)
                    res[f"{name} cold_wall_s"].append(w)
                    res[f"{name} cold_cpu_s"].append(c)
                warm = [timed(cmd, env) for _ in range(args.warm)]
                res[f"{name} warm_wall_s"].append(statistics.median(w for w, _ in warm))
                res[f"{name} warm_cpu_s"].append(statistics.median(c for _, c in warm))
                if not args.no_cold:
                    shutil.rmtree(cache, ignore_errors=True)
    med = {k: statistics.median(v) for k, v in res.items() if v}
    report = {"medians": med, "rounds": res, "load_average_before": load_before, "load_average": os.getloadavg()}
    print(json.dumps(report, indent=2))
    err = sys.stderr
    print(f"load average before / after: {' '.join(f'{x:.1f}' for x in load_before)} / "
          f"{' '.join(f'{x:.1f}' for x in report['load_average'])} (2 cores); medians of {args.rounds} rounds",
          file=err)
    print(f"C reference: {med['c_cpu_s_per_flight'] * 1e3:.1f} ms CPU per flight; the 'sim 1 30000' process "
          f"{med['c_process_wall_s'] * 1e3:.0f} ms wall", file=err)
    print("  command          cold wall s (CPU s)   warm wall s (CPU s)   warm wall / C process", file=err)
    nan = float("nan")
    for name in commands:
        cold, cold_c = med.get(f"{name} cold_wall_s", nan), med.get(f"{name} cold_cpu_s", nan)
        warm, warm_c = med[f"{name} warm_wall_s"], med[f"{name} warm_cpu_s"]
        print(f"  {name:15s}  {cold:11.2f} ({cold_c:5.2f})   {warm:11.2f} ({warm_c:5.2f})   "
              f"{warm / med['c_process_wall_s']:10.1f}", file=err)
    fl = med["numba floor warm_wall_s"]
    print(f"  warm fly - numba floor: {med['fly --json warm_wall_s'] - fl:.2f} s (ours); the floor {fl:.2f} s", file=err)
    print("targets (issue 15): warm fly < 1 s wall, cold fly < 10 s wall", file=err)
    return 0


if __name__ == "__main__":
    sys.exit(main())
