"""The on-disk cache of designed autopilots (delta_sim.design_cache, used by
delta_sim.api.with_autopilot): a hit is bit-identical to a fresh design and needs neither
python-control nor the nominal flight; a changed vehicle or changed code misses; a damaged,
foreign or unwritable entry never changes a result."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from delta_sim import design_cache
from delta_sim.api import with_autopilot
from delta_sim.sim import simulate
from delta_sim.vehicle import Vehicle, load_vehicle
from delta_sim.vehicle.arrays import compile_batch

ROOT = Path(__file__).resolve().parents[1]
BOOSTER = ROOT / "vehicles" / "representative_booster.yaml"


@pytest.fixture(scope="module")
def booster():
    return load_vehicle(BOOSTER)


@pytest.fixture(scope="module")
def fresh(booster, tmp_path_factory):
    """A fresh design (the cache switched off), made once for this module."""
    mp = pytest.MonkeyPatch()
    mp.setenv("DELTA_SIM_CACHE_DIR", "off")
    try:
        return with_autopilot(booster, "designed")
    finally:
        mp.undo()


@pytest.fixture
def counted(monkeypatch, fresh):
    """Replace the design by a counter that returns the fresh design (the cache logic is
    tested without re-designing; bit-identity is tested against the real design)."""
    import delta_sim.control.schedule as sched
    import delta_sim.sim as sim

    calls = []

    def design(vehicle, *a, **k):
        calls.append(vehicle.to_mapping())
        mapping = vehicle.to_mapping()
        mapping["autopilot"] = fresh.to_mapping()["autopilot"]
        return Vehicle.from_mapping(mapping, source=f"{vehicle.source} (delta_sim.control autopilot)")

    monkeypatch.setattr(sched, "vehicle_with_designed_autopilot", design)
    monkeypatch.setattr(sim, "nominal_flight", lambda v, **k: None)
    return calls


def _entries(root: Path) -> list[Path]:
    return sorted((root / "autopilot").glob("*.json")) if (root / "autopilot").exists() else []


def _same_vehicle(a: Vehicle, b: Vehicle) -> None:
    assert a.to_mapping() == b.to_mapping()
    assert a.model == b.model and a.source == b.source
    ba, bb = compile_batch([a], 0), compile_batch([b], 0)
    for name in ("P", "TP", "ap_t", "ap_m", "x0"):
        x, y = getattr(ba, name), getattr(bb, name)
        assert x.shape == y.shape and np.array_equal(x.view(np.uint64), y.view(np.uint64)), name


def test_hit_is_bit_identical_to_a_fresh_design_and_skips_the_design(booster, fresh, tmp_path, monkeypatch):
    monkeypatch.setenv("DELTA_SIM_CACHE_DIR", str(tmp_path))
    import delta_sim.control.schedule as sched

    real = sched.vehicle_with_designed_autopilot
    calls = []
    monkeypatch.setattr(sched, "vehicle_with_designed_autopilot",
                        lambda *a, **k: calls.append(1) or real(*a, **k))
    miss = with_autopilot(booster, "designed")  # a real design, stored
    assert len(calls) == 1 and len(_entries(tmp_path)) == 1
    _same_vehicle(miss, fresh)

    def no_design(*a, **k):
        raise AssertionError("a cache hit must not design")

    monkeypatch.setattr(sched, "vehicle_with_designed_autopilot", no_design)
    hit = with_autopilot(booster, "designed")
    _same_vehicle(hit, fresh)
    # and the flights agree to the bit (every recorded channel of a short flight)
    ra, rb = simulate([hit, fresh], slosh_model="bauer", duration_s=3.0)
    assert set(ra.channels) == set(rb.channels)
    for k in ra.channels:
        assert np.array_equal(ra.channels[k], rb.channels[k], equal_nan=True), k


def test_changed_vehicle_or_code_misses(booster, counted, tmp_path, monkeypatch):
    monkeypatch.setenv("DELTA_SIM_CACHE_DIR", str(tmp_path))
    with_autopilot(booster, "designed")
    with_autopilot(booster, "designed")
    assert len(counted) == 1  # miss, then hit
    m = booster.to_mapping()
    m["autopilot"]["pd"]["damping_ratio"] += 0.01
    other = Vehicle.from_mapping(m, source=booster.source)
    with_autopilot(other, "designed")
    assert len(counted) == 2 and len(_entries(tmp_path)) == 2  # another vehicle: another entry
    monkeypatch.setattr(design_cache, "_code_hash", "0" * 64)  # as if a source file changed
    with_autopilot(booster, "designed")
    assert len(counted) == 3 and len(_entries(tmp_path)) == 3


def test_code_fingerprint_covers_the_sources_and_library_versions(monkeypatch):
    monkeypatch.setattr(design_cache, "_code_hash", None)
    a = design_cache.code_fingerprint()
    assert design_cache.code_fingerprint() == a and len(a) == 64
    from importlib import metadata

    real = metadata.version
    monkeypatch.setattr(design_cache, "_code_hash", None)
    monkeypatch.setattr(metadata, "version", lambda lib: "0" if lib == "control" else real(lib))
    assert design_cache.code_fingerprint() != a  # another python-control: another key
    monkeypatch.setattr(design_cache, "_code_hash", None)
    monkeypatch.setattr(metadata, "version", real)
    real_read = Path.read_bytes
    monkeypatch.setattr(Path, "read_bytes",
                        lambda p: real_read(p) + (b"#" if p.name == "schedule.py" else b""))
    assert design_cache.code_fingerprint() != a  # an edited design source: another key


@pytest.mark.parametrize("damage", ["garbage", "truncated", "foreign key", "wrong format", "not a dict",
                                    "invalid autopilot"])
def test_damaged_entry_is_ignored_and_rebuilt(booster, fresh, counted, tmp_path, monkeypatch, damage):
    monkeypatch.setenv("DELTA_SIM_CACHE_DIR", str(tmp_path))
    with_autopilot(booster, "designed")
    (entry,) = _entries(tmp_path)
    good = entry.read_text()
    e = json.loads(good)
    bad = {"garbage": "\x00\xffnot json", "truncated": good[: len(good) // 2],
           "foreign key": json.dumps({**e, "key": "f" * 64}),
           "wrong format": json.dumps({**e, "format": -1}), "not a dict": "[1, 2]",
           "invalid autopilot": json.dumps({**e, "value": {**e["value"], "autopilot": {"rate_hz": -1.0}}})}[damage]
    entry.write_text(bad)
    again = with_autopilot(booster, "designed")
    assert len(counted) == 2  # the damaged entry was not used
    _same_vehicle(again, fresh)
    assert json.loads(entry.read_text()) == e  # rebuilt in place
    assert not list(entry.parent.glob("*.tmp"))


def test_off_and_unwritable_cache_still_design(booster, fresh, counted, tmp_path, monkeypatch):
    monkeypatch.setenv("DELTA_SIM_CACHE_DIR", "off")
    assert design_cache.cache_dir() is None
    _same_vehicle(with_autopilot(booster, "designed"), fresh)
    blocker = tmp_path / "file"
    blocker.write_text("a file where the cache folder would be")
    monkeypatch.setenv("DELTA_SIM_CACHE_DIR", str(blocker / "cache"))
    _same_vehicle(with_autopilot(booster, "designed"), fresh)
    assert len(counted) == 2


def test_default_location_honours_xdg(monkeypatch, tmp_path):
    monkeypatch.delenv("DELTA_SIM_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert design_cache.cache_dir() == tmp_path / "delta-sim"


def test_file_autopilot_and_discrete_vehicles_bypass_the_cache(booster, fresh, counted, tmp_path, monkeypatch):
    monkeypatch.setenv("DELTA_SIM_CACHE_DIR", str(tmp_path))
    assert with_autopilot(booster, "file") is booster
    assert with_autopilot(fresh, "designed") is fresh  # already a design: flown as written
    assert not counted and not _entries(tmp_path)


def test_epsilon_1_is_the_first_bessel_root_to_the_bit():
    from delta_sim.slosh.modal import EPSILON_1, bessel_roots

    assert EPSILON_1 == float(bessel_roots(1)[0])


def test_warm_fly_imports_no_design_plotting_or_table_libraries(tmp_path):
    """With the design cached, ``delta-sim fly --json`` loads neither python-control nor
    matplotlib, pandas, pyarrow or scipy.special (what made a warm start 2.5-3.4 s), nor
    multiprocessing (only a cold compilation forks: ~90 ms)."""
    code = ("import sys, json\n"
            "from delta_sim.cli import main\n"
            f"rc = main(['fly', {str(BOOSTER)!r}, '--json', '--duration', '2'])\n"
            "heavy = ('control', 'delta_sim.control', 'matplotlib', 'pandas', 'pyarrow', 'scipy.special', 'scipy.signal',\n"
            "         'multiprocessing')\n"
            "print(json.dumps(sorted(m for m in heavy if m in sys.modules)))\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "DELTA_SIM_CACHE_DIR": str(tmp_path)}
    runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                           env=env, timeout=600) for _ in range(2)]
    for r in runs:
        assert r.returncode == 0, r.stderr
    first, second = (json.loads(r.stdout.strip().splitlines()[-1]) for r in runs)
    assert "control" in first  # the miss designed (python-control imported)
    assert second == []  # the hit did not
    summary = [json.loads(r.stdout[: r.stdout.rindex("\n[")]) for r in runs]
    assert summary[0] == summary[1]
