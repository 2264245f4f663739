"""Campaign faults (issue 14, defects 1-6): damaged parts and histories on resume, pool
workers killed mid-campaign, Ctrl-C / SIGTERM / SIGKILL of the campaign process, two
campaigns on one directory, non-finite flights. Each test reproduces the reported defect
with the stand-in flight (montecarlo.testing), a 6-draw campaign of 2-run chunks; the
result must always equal an uninterrupted campaign's, bit for bit.
"""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest

from delta_sim.errors import InputError
from montecarlo.engine import _Abort, run_campaign
from montecarlo.executors import MAX_ATTEMPTS, CampaignInterrupted
from montecarlo.runner import detect_flight
from montecarlo.schema import load_campaign
from montecarlo.store import ResultStore, read_histories, read_manifest
from montecarlo.testing import FAKE_BACKEND, FakeBackend, WorkerKillingBackend

DATA = Path(__file__).parent / "data" / "campaigns"
ROOT = Path(__file__).resolve().parents[1]
FAKE = FAKE_BACKEND


def make_campaign(tmp_path, text_subs=None, backend=FAKE):
    text = (DATA / "fake_campaign.yaml").read_text().replace("keep_histories: flagged", "keep_histories: all")
    for old, new in (text_subs or {}).items():
        assert old in text
        text = text.replace(old, new)
    shutil.copy(DATA / "fake_vehicle.yaml", tmp_path / "fake_vehicle.yaml")
    (tmp_path / "c.yaml").write_text(text)
    return load_campaign(tmp_path / "c.yaml", backend=backend)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted serial campaign (6 draws x 2 models, chunks of 2, every history kept)."""
    tmp = tmp_path_factory.mktemp("ref")
    c = make_campaign(tmp)
    s = run_campaign(c, tmp / "out", workers=1, backend=FAKE, progress=False)
    return c, tmp / "out", s.runs


def histories_of(out):
    h = read_histories(out)
    h["model"] = h["model"].astype(str)
    return h.sort_values(["model", "run_id", "t_s"]).reset_index(drop=True)


def assert_same_as_reference(reference, out, runs):
    _, ref_out, ref = reference
    pd.testing.assert_frame_equal(runs, ref, check_exact=True)
    assert pq.read_table(out / "runs.parquet").equals(pq.read_table(ref_out / "runs.parquet"))
    pd.testing.assert_frame_equal(histories_of(out), histories_of(ref_out), check_exact=True)


# ---------------------------------------------------------------- defects 1 and 2: damaged files
@pytest.mark.parametrize("damaged", ["parts/runs-000002-000003.parquet", "histories/model=bauer_split/part-000004-000005.parquet"])
@pytest.mark.parametrize("manifest_kind", ["checksums", "legacy"])
def test_a_damaged_file_is_reported_and_its_chunk_flown_again(reference, tmp_path, capsys, damaged, manifest_kind):
    c, ref_out, _ = reference
    out = tmp_path / "o"
    shutil.copytree(ref_out, out)
    if manifest_kind == "legacy":  # a manifest written before sizes and checksums were recorded
        m = json.loads((out / "manifest.json").read_text())
        for chunk in m["chunks"].values():
            chunk.pop("sha256"), chunk.pop("bytes")
        (out / "manifest.json").write_text(json.dumps(m))
    os.truncate(out / damaged, 100)
    good_table = (out / "runs.parquet").read_bytes()

    # a resume killed right after re-flying the damaged chunk: the intact runs.parquet is
    # still there, untouched (never deleted before its replacement is complete)
    with pytest.raises(_Abort):
        run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True, abort_after_chunks=1)
    err = capsys.readouterr().err
    assert f"damaged chunk {Path(damaged).stem.split('-', 1)[1]}" in err and damaged in err and "flown again" in err
    assert (out / "runs.parquet").read_bytes() == good_table
    assert (out / "damaged" / damaged).stat().st_size == 100  # moved aside, not deleted

    s = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    assert s.flown_runs == 0 and not s.repaired  # the damaged chunk was stored by the first resume
    assert_same_as_reference(reference, out, s.runs)
    # a later report-style read of every history file works
    assert len(pq.read_table(out / "histories", partitioning="hive")) == len(pq.read_table(ref_out / "histories", partitioning="hive"))


def test_a_missing_file_and_a_changed_byte_are_found(reference, tmp_path):
    c, ref_out, _ = reference
    out = tmp_path / "o"
    shutil.copytree(ref_out, out)
    (out / "parts" / "runs-000000-000001.parquet").unlink()
    p = out / "histories" / "model=pendulum" / "part-000004-000005.parquet"
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0x01  # one flipped bit, same size: only the checksum sees it
    p.write_bytes(bytes(data))
    s = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    assert s.flown_runs == 4 and len(s.repaired) == 2
    assert "missing" in s.repaired[0] and "SHA-256" in s.repaired[1]
    assert_same_as_reference(reference, out, s.runs)


# ---------------------------------------------------------------- the manifest's journal
def test_the_journal_after_a_kill_a_torn_line_and_a_repeated_entry(reference, tmp_path):
    # a campaign killed after two of its three chunks: manifest.json lists the first, the
    # journal the second, then an append the kill cut short (no newline) and, as after a kill
    # between the journal's fold into manifest.json and its removal, the first chunk again
    from montecarlo.report.load import load_results

    c, ref_out, _ = reference
    out = tmp_path / "o"
    with pytest.raises(_Abort):
        run_campaign(c, out, workers=1, backend=FAKE, progress=False, abort_after_chunks=2)
    assert not (out / "manifest.journal").exists()  # folded in when the store closed
    m = json.loads((out / "manifest.json").read_text())
    (first, e1), (second, e2) = sorted(m["chunks"].items())
    del m["chunks"][second]
    (out / "manifest.json").write_text(json.dumps(m))
    line = lambda name, e: json.dumps({"chunk": name, "entry": e}).encode() + b"\n"  # noqa: E731
    (out / "manifest.journal").write_bytes(line(second, e2) + line(first, e1) + line("000004-000005", e2)[:40])
    assert sorted(read_manifest(out)["chunks"]) == [first, second]
    res = load_results(out)  # the report of the killed campaign reads the journal's chunk too
    assert sorted(res.runs["run_id"].unique()) == [0, 1, 2, 3] and not res.finished
    s = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    assert s.flown_runs == 2  # the torn line's chunk is not done
    assert_same_as_reference(reference, out, s.runs)
    assert not (out / "manifest.journal").exists()
    assert len(json.loads((out / "manifest.json").read_text())["chunks"]) == 3


def test_a_damaged_journal_line_is_one_error_naming_it(reference, tmp_path):
    c, ref_out, _ = reference
    out = tmp_path / "o"
    shutil.copytree(ref_out, out)
    m = json.loads((out / "manifest.json").read_text())
    name, entry = sorted(m["chunks"].items())[0]
    good = json.dumps({"chunk": name, "entry": entry}).encode() + b"\n"
    # not a chunk entry: no entry; no run ids (read as one, it would list none of the chunk's
    # runs and leave its files to be deleted as orphans); nesting deeper than the parser goes
    for bad in (b'{"chunk": 7}', json.dumps({"chunk": name, "entry": {"files": entry["files"]}}).encode(),
                b"[" * 100_000):
        (out / "manifest.journal").write_bytes(good + bad + b"\n")
        with pytest.raises(InputError, match=r"manifest\.journal is damaged at line 2"):
            read_manifest(out)
    with pytest.raises(InputError, match=r"manifest\.journal is damaged at line 2"):
        run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    # (the CLI's one line and exit status 2: tests/test_input_handling.py)



@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")
def test_a_manifest_that_is_not_a_file_is_not_opened(reference, tmp_path):
    # a FIFO named manifest.json would block a reader that opened it: the report lists every
    # part instead (as for a damaged manifest) and the store refuses it, both at once
    from montecarlo.report.load import load_results
    _, ref_out, _ = reference
    out = tmp_path / "o"
    shutil.copytree(ref_out, out)
    expected = load_results(out).runs.sort_values(["run_id", "model"]).reset_index(drop=True)
    (out / "manifest.json").unlink()
    os.mkfifo(out / "manifest.json")
    done = {}

    def read_both():  # in a thread: a reader that opened the FIFO would never return
        try:
            read_manifest(out)
        except InputError as exc:
            done["store"] = str(exc)
        done["report"] = load_results(out).runs

    reader = threading.Thread(target=read_both, daemon=True)
    reader.start()
    reader.join(timeout=60.0)
    assert not reader.is_alive(), "a reader opened the FIFO and blocked"
    assert re.search(r"manifest\.json is damaged or unreadable \(OSError\)", done["store"])
    got = done["report"].sort_values(["run_id", "model"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(got, expected)

def test_storing_a_chunk_appends_a_line_and_leaves_manifest_json_alone(tmp_path, monkeypatch):
    # rewriting the whole manifest after every chunk made a campaign quadratic in its chunks
    from delta_sim import files

    writes = []
    real = files.write_bytes
    monkeypatch.setattr(files, "write_bytes", lambda path, data: (writes.append(path.name), real(path, data)))
    c = make_campaign(tmp_path)
    run_campaign(c, tmp_path / "o", workers=1, backend=FAKE, progress=False)
    assert writes.count("manifest.json") == 2  # opened, and the journal folded in at the end
    assert len(json.loads((tmp_path / "o" / "manifest.json").read_text())["chunks"]) == 3


# ---------------------------------------------------------------- defect 3: pool workers killed
def test_a_killed_pool_worker_costs_only_its_chunk(reference, tmp_path, capsys):
    c, _, _ = reference
    b = WorkerKillingBackend(runs=[2, 5], marker_dir=tmp_path)  # two workers SIGKILLed once each
    s = run_campaign(c, tmp_path / "o", workers=2, backend=b, progress=False)
    err = capsys.readouterr().err
    assert err.count("killed by SIGKILL") == 2 and "flying them again on a fresh worker" in err
    assert s.flown_runs == c.spec.draws
    assert_same_as_reference(reference, tmp_path / "o", s.runs)


def test_a_run_that_always_kills_its_worker_becomes_failed_rows(reference, tmp_path, capsys):
    c, _, ref = reference
    b = WorkerKillingBackend(runs=[3], marker_dir=tmp_path, times=None)
    s = run_campaign(c, tmp_path / "o", workers=2, backend=b, progress=False)
    err = capsys.readouterr().err
    assert err.count("killed by SIGKILL") == 2 * MAX_ATTEMPTS  # the chunk, then run 3 alone
    df = s.runs
    lost = df[df.status == "worker_lost"]
    assert set(lost.run_id) == {3} and len(lost) == len(c.models)
    assert lost.message.str.contains("died").all() and lost.message.str.contains("--resume").all()
    # its dispersed values are still recorded; every other run (run 2, its chunk-mate, too) is flown
    for p in c.dispersed_paths:
        assert (lost[p].to_numpy() == ref[ref.run_id == 3][p].to_numpy()).all()
    others = df[df.run_id != 3].reset_index(drop=True)
    pd.testing.assert_frame_equal(others[ref.columns], ref[ref.run_id != 3].reset_index(drop=True), check_exact=True)
    # --resume tries the lost run again; once it flies the campaign equals the reference
    s2 = run_campaign(c, tmp_path / "o", workers=1, backend=FAKE, progress=False, resume=True)
    assert s2.flown_runs == 1 and "lost its worker" in s2.repaired[0]
    assert_same_as_reference(reference, tmp_path / "o", s2.runs)


# ------------------------------------------- defects 3 and 4: Ctrl-C, SIGTERM, SIGKILL of the campaign
CLI_SCRIPT = """
import functools, sys
import montecarlo.engine as E, montecarlo.schema as S
from montecarlo.testing import FakeBackend
b = FakeBackend(delay_s=float(sys.argv[1]))
E.run_campaign = functools.partial(E.run_campaign, backend=b)
S.load_campaign = functools.partial(S.load_campaign, backend=b)
from delta_sim.cli import main
sys.exit(main(sys.argv[2:]))
"""


def start_cli(c, out, *extra, delay_s=0.4):
    """``delta-sim campaign`` (stand-in flight) in a new session: its own process group."""
    return subprocess.Popen(
        [sys.executable, "-c", CLI_SCRIPT, str(delay_s), "campaign", c.source, "--out", str(out), "--workers", "2",
         "--no-progress", *extra],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )


def wait_for_chunks(out, n=1, timeout=90):
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            if len(read_manifest(out)["chunks"]) >= n:  # manifest.json and its journal
                return
        except (OSError, InputError):
            pass
        time.sleep(0.02)
    raise AssertionError("the campaign stored no chunk")


def live_processes(pgid):
    """Processes of a process group that are alive (zombies excluded), from /proc."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == pgid and fields[0] != "Z":
                out.append(int(d.name))
    return out


def wait_until_gone(pgid, timeout=10):
    deadline = time.time() + timeout
    while live_processes(pgid) and time.time() < deadline:
        time.sleep(0.05)
    return live_processes(pgid)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux)")
@pytest.mark.parametrize("executor", ["process", "dask"])
@pytest.mark.parametrize("how", ["ctrl-c", "sigterm"])
def test_interrupt_ends_with_one_line_and_resume_finishes(reference, tmp_path, how, executor):
    """With Dask, before the fix: Ctrl-C reached the LocalCluster's workers too, and each
    printed a KeyboardInterrupt traceback; on SIGTERM they logged the cancelled tasks."""
    c, _, _ = reference
    out = tmp_path / "o"
    proc = start_cli(c, out, "--executor", executor)
    try:
        wait_for_chunks(out)
        if how == "ctrl-c":  # the terminal sends SIGINT to the whole foreground group
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == (130 if how == "ctrl-c" else 143)
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert ("Ctrl-C" if how == "ctrl-c" else "SIGTERM") in lines[0] and "--resume" in lines[0]
    assert "draws are stored" in lines[0]
    assert not wait_until_gone(proc.pid)  # workers and the resource tracker ended too
    s = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    assert 0 < s.flown_runs < c.spec.draws
    assert_same_as_reference(reference, out, s.runs)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux)")
def test_workers_die_with_a_killed_campaign_and_the_lock_with_it(reference, tmp_path):
    c, _, _ = reference
    out = tmp_path / "o"
    proc = start_cli(c, out)
    try:
        wait_for_chunks(out)
        assert len(live_processes(proc.pid)) >= 3  # the campaign, its 2 workers (and the resource tracker)
        # defect 5: a second campaign on the directory being written is refused (OS file lock)
        with pytest.raises(InputError, match=f"being written by another campaign \\(process {proc.pid}\\)"):
            run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
        proc.send_signal(signal.SIGKILL)  # as the OOM killer or `kill -9` does
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert not wait_until_gone(proc.pid, timeout=10)  # no orphaned worker holds memory or pipes
    s = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)  # the lock died with it
    assert_same_as_reference(reference, out, s.runs)


class CtrlCBackend(FakeBackend):
    """Ctrl-C arrives while the third batch is flying (in this process: ``--workers 1``)."""

    def __init__(self):
        super().__init__()
        self.calls = 0

    def simulate(self, vehicles, **kw):
        self.calls += 1
        if self.calls == 5:  # 2 models per chunk: chunk 3, first model
            raise KeyboardInterrupt
        return super().simulate(vehicles, **kw)


def test_ctrl_c_in_the_library_is_one_interruption_and_resume_finishes(reference, tmp_path):
    c, _, _ = reference
    out = tmp_path / "o"
    with pytest.raises(CampaignInterrupted) as exc:
        run_campaign(c, out, workers=1, backend=CtrlCBackend(), progress=False)
    assert exc.value.exit_status == 130
    assert str(exc.value) == (f"interrupted (Ctrl-C); 4 of 6 draws are stored in {out}: "
                              "run the campaign again with --resume to finish it")
    s = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    assert s.flown_runs == 2
    assert_same_as_reference(reference, out, s.runs)


# ---------------------------------------------------------------- defect 5: one campaign per directory
def test_a_second_campaign_on_a_locked_directory_is_refused(reference, tmp_path, capsys):
    c, _, _ = reference
    out = tmp_path / "o"
    with pytest.raises(_Abort):
        run_campaign(c, out, workers=1, backend=FAKE, progress=False, abort_after_chunks=1)
    holder = ResultStore.open(out, c, resume=True)  # a campaign writing there
    try:
        before = sorted(p.name for p in (out / "parts").iterdir())
        with pytest.raises(InputError, match="being written by another campaign") as exc:
            run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
        assert exc.value.field == "out_dir" and "\n" not in str(exc.value)
        assert sorted(p.name for p in (out / "parts").iterdir()) == before  # nothing touched
    finally:
        holder.close()
    s = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    assert_same_as_reference(reference, out, s.runs)


# ---------------------------------------------------------------- defect 6: non-finite is diverged
def test_a_non_finite_flight_is_diverged(tmp_path):
    # zeta_r = -0.45 makes the hutton tank grow as exp(0.45 omega t) until the state is
    # non-finite; the stand-in, like delta_sim.sim, records the history only up to the last
    # finite state, so the detector alone never sees a non-finite sample.
    c = make_campaign(tmp_path, {"""  - path: tanks.hutton.zeta_r
    dist: uniform
    low: 0.001
    high: 0.04""": """  - path: tanks.hutton.zeta_r
    dist: choice
    values: [-0.45, 0.01]"""})
    s = run_campaign(c, tmp_path / "o", workers=1, backend=FAKE, progress=False)
    nf = s.runs[s.runs.status == "nonfinite"]
    assert len(nf) and (nf["tanks.hutton.zeta_r"] == -0.45).all()
    assert nf.diverged.all() and nf["hutton.diverged"].all()
    assert (nf["hutton.diverged_s"] > 0).all() and (nf["hutton.diverged_s"] <= c.spec.duration_s).all()
    damped = s.runs[s.runs["tanks.hutton.zeta_r"] == 0.01]
    assert len(damped) and (damped.status == "ok").all() and not damped.diverged.any()


def test_a_rigid_body_non_finite_flight_is_diverged_in_no_particular_tank():
    import numpy as np

    t = np.arange(0.0, 3.25, 0.05)

    class Result:  # what delta_sim.sim returns for a flight whose attitude went non-finite
        status = "nonfinite"
        message = "the state became non-finite at t = 3.250 s (first: q0)"
        t_s = t
        channels = {f"tank.lox.{c}": np.zeros(len(t)) for c in ("y_m", "z_m", "ydot_m_s", "zdot_m_s")}
        summary = {"tank.lox.radius_m": 1.8}

    from montecarlo.detect import Thresholds

    row = detect_flight(Result(), ("lox",), Thresholds())
    assert row["diverged"] and not row["lox.diverged"]
    Result.message = "the state became non-finite at t = 3.250 s (first: tank.lox.ydot_m_s)"
    row = detect_flight(Result(), ("lox",), Thresholds())
    assert row["diverged"] and row["lox.diverged"] and row["lox.diverged_s"] == 3.25


def test_a_real_non_finite_flight_is_diverged():
    # The 6-DoF propagator (delta_sim.sim) with a spherical pendulum started outside its
    # hemisphere (as tests/test_flight_ascent.py): the flight stops non-finite and its
    # recorded history is finite throughout, which the detector alone called not diverged.
    import numpy as np

    from delta_sim.kernel_interface import StateLayout
    from delta_sim.sim import prepare, results_from, run_prepared
    from delta_sim.vehicle import load_vehicle
    from montecarlo.detect import Thresholds

    booster = load_vehicle(ROOT / "vehicles" / "representative_booster.yaml")
    prep = prepare([booster], "spherical", 5.0)
    lay = StateLayout(prep.batch.tanks)
    prep.X[0, lay.slosh("lox").start] = 1.5
    run_prepared(prep)
    res = results_from(prep)[0]
    assert res.status == "nonfinite"
    assert all(np.isfinite(res.channels[f"tank.lox.{c}"]).all() for c in ("y_m", "z_m", "ydot_m_s", "zdot_m_s"))
    row = detect_flight(res, tuple(booster.tank_names), Thresholds())
    assert row["diverged"] and row["lox.diverged"] and not row["fuel.diverged"]
    assert 0.0 <= row["lox.diverged_s"] <= 5.0


# ------------------------------------------- defects 3 and 4 with --executor dask (a LocalCluster)
GIL_SCRIPT = """
import functools, sys
import montecarlo.engine as E, montecarlo.schema as S
from montecarlo.testing import GILHoldingBackend
b = GILHoldingBackend(float(sys.argv[1]), sys.argv[2])
E.run_campaign = functools.partial(E.run_campaign, backend=b)
S.load_campaign = functools.partial(S.load_campaign, backend=b)
from delta_sim.cli import main
sys.exit(main(sys.argv[3:]))
"""


def test_a_killed_dask_worker_costs_only_its_chunk(reference, tmp_path):
    c, _, _ = reference
    b = WorkerKillingBackend(runs=[2, 5], marker_dir=tmp_path)  # two Dask workers SIGKILLed once each
    s = run_campaign(c, tmp_path / "o", workers=2, executor="dask", backend=b, progress=False)
    assert sorted(p.name for p in tmp_path.glob("killed-*")) == ["killed-2", "killed-5"]  # the kills happened
    assert s.flown_runs == c.spec.draws
    assert_same_as_reference(reference, tmp_path / "o", s.runs)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux)")
@pytest.mark.parametrize("executor", ["dask", "process"])
def test_workers_die_with_a_killed_campaign_even_mid_flight(reference, tmp_path, executor):
    """The workers (a LocalCluster's, or the pool's) are flying batches that hold the GIL (as
    the compiled flight does) when the campaign is SIGKILLed: Dask's own watchdog thread
    cannot run then, and before the fix its workers lived on (holding the campaign's output
    pipes) until the batch ended. The pool's workers had the kernel's parent-death signal."""
    c, _, _ = reference
    out = tmp_path / "o"
    with open(tmp_path / "stdout", "w") as so, open(tmp_path / "stderr", "w") as se:
        proc = subprocess.Popen(
            [sys.executable, "-c", GIL_SCRIPT, "120", str(tmp_path), "campaign", c.source, "--out", str(out),
             "--workers", "2", "--executor", executor, "--no-progress"],
            cwd=ROOT, stdout=so, stderr=se, start_new_session=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    try:
        deadline = time.time() + 120
        while not list(tmp_path.glob("holding-*")) and time.time() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert list(tmp_path.glob("holding-*")), (tmp_path / "stderr").read_text()
        deadline = time.time() + 10  # the other worker too, most often (Dask places the tasks)
        while len(list(tmp_path.glob("holding-*"))) < 2 and time.time() < deadline:
            time.sleep(0.05)
        assert len(live_processes(proc.pid)) >= 3  # the campaign and its 2 workers (and the resource tracker)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        assert not wait_until_gone(proc.pid, timeout=10)  # the 120 s batches did not keep them alive
    finally:
        for pid in live_processes(proc.pid):
            os.kill(pid, signal.SIGKILL)
    s = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    assert_same_as_reference(reference, out, s.runs)


def _die_with_this_process():
    """(In a child before exec) the kernel kills it if the test process dies first."""
    import ctypes

    ctypes.CDLL(None).prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG


class _LostResult:
    """A finished task whose result went with its worker: ``result`` waits for ever."""

    def result(self, timeout=None):
        time.sleep(min(timeout or 0.0, 0.01))
        raise TimeoutError


class _NoWorkerClient:
    status = "running"

    def scheduler_info(self):
        return {"workers": {}}


def test_a_lost_result_with_no_worker_left_ends_the_wait():
    """The hang seen once in the test below under load: the last worker died between
    finishing a chunk and the client gathering its result; ``fut.result()`` then waited for
    a recomputation no worker could do. Now the wait looks at the cluster's health."""
    from montecarlo.executors import DaskExecutor

    ex = DaskExecutor.__new__(DaskExecutor)  # no cluster: the client is a stand-in
    ex.client, ex.NO_WORKER_TIMEOUT_S, ex.POLL_S = _NoWorkerClient(), 0.2, 0.01
    t0 = time.monotonic()
    with pytest.raises(CampaignInterrupted, match="no worker for 0 s"):
        ex._result(_LostResult(), None)
    assert time.monotonic() - t0 < 5


def _external_cluster(nanny=True):
    """A Dask scheduler and one worker (1 thread) as separate processes, as a user's cluster;
    returns its address and the two processes (each in its own process group)."""
    import socket

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    quiet = dict(env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True, cwd=ROOT,
                 preexec_fn=_die_with_this_process)
    sch = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                            "--port", str(port), "--no-dashboard"], **quiet)
    wk = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", f"tcp://127.0.0.1:{port}",
                           "--nthreads", "1", "--no-dashboard", *([] if nanny else ["--no-nanny"])], **quiet)
    return f"tcp://127.0.0.1:{port}", (sch, wk)


def _stop(procs):
    for p in procs:
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except OSError:
            pass
        p.wait(timeout=30)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="process groups (POSIX)")
def test_a_lost_dask_scheduler_is_one_line_and_resume_finishes(reference, tmp_path):
    c, _, _ = reference
    out = tmp_path / "o"
    addr, procs = _external_cluster()
    try:
        proc = start_cli(c, out, "--executor", "dask", "--scheduler", addr, delay_s=0.5)
        try:
            wait_for_chunks(out)
            os.killpg(procs[0].pid, signal.SIGKILL)  # the scheduler
            _, stderr = proc.communicate(timeout=120)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
    finally:
        _stop(procs)
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert proc.returncode == 1 and len(lines) == 1 and "Traceback" not in stderr, stderr
    assert "lost the Dask scheduler" in lines[0] and "--resume" in lines[0]
    s = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    assert 0 < s.flown_runs < c.spec.draws
    assert_same_as_reference(reference, out, s.runs)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="process groups (POSIX)")
def test_the_last_dask_worker_lost_is_one_interruption(reference, tmp_path, monkeypatch):
    from montecarlo.executors import DaskExecutor

    c, _, _ = reference
    out = tmp_path / "o"
    monkeypatch.setattr(DaskExecutor, "NO_WORKER_TIMEOUT_S", 3.0)
    addr, procs = _external_cluster(nanny=False)  # no nanny: a dead worker is not restarted
    try:
        b = WorkerKillingBackend(runs=[2], marker_dir=tmp_path, times=None)
        with pytest.raises(CampaignInterrupted) as exc:
            run_campaign(c, out, workers=1, executor="dask", scheduler=addr, backend=b, progress=False)
    finally:
        _stop(procs)
    msg = str(exc.value)
    assert "no worker for 3 s" in msg and "--resume" in msg and "\n" not in msg and exc.value.exit_status == 1
    s = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    assert_same_as_reference(reference, out, s.runs)


def test_the_campaigns_dask_workers_drop_only_the_closing_schedulers_heartbeat_error():
    """The campaign's own workers keep the error a worker logs when the campaign closes the
    scheduler between two heartbeats (a ~30-line traceback after the one-line report, seen
    in ~1 of 20 SIGTERMs of test_interrupt_ends_with_one_line_and_resume_finishes[sigterm-dask])
    out of the campaign's stderr, and nothing else."""
    import logging

    from montecarlo.dask_plugin import _drop_heartbeat_failures

    def rec(msg):
        return logging.LogRecord("distributed.worker", logging.ERROR, __file__, 1, msg, None, None)

    assert not _drop_heartbeat_failures(rec("Failed to communicate with scheduler during heartbeat."))
    assert _drop_heartbeat_failures(rec("Compute Failed"))
    assert _drop_heartbeat_failures(rec("Failed to deserialize task"))
