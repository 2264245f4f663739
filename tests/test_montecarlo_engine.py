"""Campaign machinery with the stand-in flight (montecarlo.testing.FakeBackend): pairing,
determinism across executors / workers / chunking, crash-safe resume, replay, failures.

The stand-in flies real slosh physics (Hutton-size tanks near resonance, base-excited) so
that runs differ and some are flagged; the same machinery flies the 6-DoF propagator in
tests/test_montecarlo_flight.py.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from delta_sim.errors import InputError
from montecarlo.engine import _Abort, run_campaign
from montecarlo.replay import plot_replay, replay
from montecarlo.sampling import draw_run
from montecarlo.schema import load_campaign
from montecarlo.store import read_histories, read_manifest, read_provenance, read_runs
from montecarlo.testing import FAKE_BACKEND

DATA = Path(__file__).parent / "data" / "campaigns"
ROOT = Path(__file__).resolve().parents[1]
FAKE = FAKE_BACKEND


def make_campaign(tmp_path, name="c.yaml", **replace):
    """The fake campaign with text replacements (``old=new`` pairs via a dict)."""
    text = (DATA / "fake_campaign.yaml").read_text()
    for old, new in replace.get("subs", {}).items():
        assert old in text
        text = text.replace(old, new)
    shutil.copy(DATA / "fake_vehicle.yaml", tmp_path / "fake_vehicle.yaml")
    (tmp_path / name).write_text(text)
    return load_campaign(tmp_path / name, backend=FAKE)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted serial run of the fake campaign (6 draws x 2 models, chunks of 2)."""
    tmp = tmp_path_factory.mktemp("ref")
    c = make_campaign(tmp, subs={"keep_histories: flagged": "keep_histories: all"})
    s = run_campaign(c, tmp / "out", workers=1, backend=FAKE, progress=False)
    return c, tmp / "out", s.runs


def assert_same_table(a: pd.DataFrame, b: pd.DataFrame):
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_one_row_per_run_and_model_with_paired_values(reference):
    c, out, df = reference
    assert len(df) == c.spec.draws * len(c.models)
    assert list(df[["run_id", "model"]].itertuples(index=False, name=None)) == sorted(
        (r, m) for r in range(c.spec.draws) for m in c.models
    )
    for path in c.dispersed_paths:
        assert path in df.columns
        wide = df.pivot(index="run_id", columns="model", values=path)
        assert (wide["pendulum"] == wide["bauer_split"]).all()  # paired: the same dispersed vehicle
    for rid in range(c.spec.draws):  # the stored values are the seeded draws
        row = df[(df.run_id == rid) & (df.model == "bauer_split")].iloc[0]
        assert {p: row[p] for p in c.dispersed_paths} == draw_run(c, rid)
    for tank in c.tank_names:
        for col in ("rotary", "rotary_onset_s", "max_amplitude_m", "unstable", "rotary_direction"):
            assert f"{tank}.{col}" in df.columns
    assert (df.rotary == df[[f"{t}.rotary" for t in c.tank_names]].any(axis=1)).all()
    # the physics shows through: the linear pendulum never swirls into a rotary cycle,
    # the Bauer model does for some draws of this near-resonant forcing
    assert not df[df.model == "pendulum"].rotary.any()
    assert df[df.model == "bauer_split"].rotary.any()
    assert (df.status == "ok").all()


def test_dispersed_values_reach_the_flown_vehicle(reference):
    # Read back from the built (fake) vehicle's compiled parameter table, not the sampler.
    from delta_sim.slosh import excitation as ex
    from montecarlo.sampling import dispersed_mapping

    c, _, df = reference
    for rid in (0, 5):
        mapping, _ = dispersed_mapping(c, rid)
        v = FAKE.build_vehicle(mapping, "test")
        row = df[(df.run_id == rid) & (df.model == "bauer_split")].iloc[0]
        i = v.tanks.index("hutton")
        assert v.params[i, ex.P_ZETA_R] == row["tanks.hutton.zeta_r"]
        assert v.params[i, ex.P_ZETA_T] == row["tanks.hutton.zeta_t"]
        assert v.params[i, ex.P_ALPHA] == row["tanks.hutton.alpha_s"]
        j = v.tanks.index("second")
        assert v.params[j, ex.P_ALPHA] == row["tanks.second.alpha_s"]


def test_identical_between_workers_executors_and_chunking(reference, tmp_path):
    c, _, ref = reference
    s2 = run_campaign(c, tmp_path / "p2", workers=2, executor="process", backend=FAKE, progress=False)
    assert_same_table(s2.runs, ref)
    # the stored files are identical too (no time or host in them)
    assert pq.read_table(tmp_path / "p2" / "runs.parquet").equals(pq.read_table(reference[1] / "runs.parquet"))
    c3 = make_campaign(tmp_path, subs={"keep_histories: flagged": "keep_histories: all", "chunk_size: 2": "chunk_size: 4"})
    s3 = run_campaign(c3, tmp_path / "chunk4", workers=1, backend=FAKE, progress=False)
    assert_same_table(s3.runs, ref)


def test_dask_local_cluster_gives_the_same_table(reference, tmp_path):
    import dask.distributed  # noqa: F401  (a declared dependency: an import error must fail)

    c, _, ref = reference
    s = run_campaign(c, tmp_path / "dask", workers=2, executor="dask", backend=FAKE, progress=False)
    assert_same_table(s.runs, ref)


def test_histories_dataset_partitioned_by_model_and_decimated(reference):
    c, out, df = reference
    assert sorted(p.name for p in (out / "histories").iterdir()) == ["model=bauer_split", "model=pendulum"]
    h = read_histories(out, run_id=3)
    assert set(h["model"].astype(str)) == {"bauer_split", "pendulum"}
    hb = h[h["model"].astype(str) == "bauer_split"]
    np.testing.assert_allclose(np.diff(hb.t_s.to_numpy()), 1.0 / c.spec.output.history_rate_hz, rtol=1e-9)
    assert hb.t_s.iloc[-1] == pytest.approx(c.spec.duration_s)
    for col in ("tank.hutton.y_m", "tank.second.zdot_m_s", "roll_rate_rad_s"):
        assert col in h.columns


@pytest.mark.parametrize("keep", ["flagged", "none"])
def test_history_selection(tmp_path, keep):
    c = make_campaign(tmp_path, subs={"keep_histories: flagged": f"keep_histories: {keep}", "draws: 6": "draws: 4"})
    s = run_campaign(c, tmp_path / "o", workers=1, backend=FAKE, progress=False)
    h = read_histories(tmp_path / "o")
    if keep == "none":
        assert h.empty
    else:
        flagged = set(s.runs[s.runs.rotary | s.runs.unstable | s.runs.diverged].run_id)
        assert flagged and set(h.run_id) == flagged


def test_provenance_in_schema_metadata(reference):
    c, out, _ = reference
    prov = read_provenance(out)
    from delta_sim import __version__

    assert prov["version"] == __version__ and prov["config_hash"] == c.config_hash
    assert prov["git_revision"]
    meta = pq.read_schema(out / "runs.parquet").metadata
    assert meta[b"delta_sim.campaign_yaml"].decode() == c.text
    assert (out / "campaign.yaml").read_text() == c.text
    assert json.loads((out / "provenance.json").read_text())["config_hash"] == c.config_hash


def test_resume_after_an_abort_equals_an_uninterrupted_run(reference, tmp_path):
    c, _, ref = reference
    out = tmp_path / "o"
    with pytest.raises(_Abort):
        run_campaign(c, out, workers=1, backend=FAKE, progress=False, abort_after_chunks=1)
    assert not (out / "runs.parquet").exists()
    # a stray part and a temporary from a chunk being written when the process died
    (out / "parts" / "runs-000004-000005.parquet").write_bytes(b"partial")
    (out / "parts" / ".runs-000002-000003.parquet.tmp").write_bytes(b"partial")
    with pytest.raises(InputError, match="resume=True") as ei:
        run_campaign(c, out, workers=1, backend=FAKE, progress=False)  # no resume: refused
    assert ei.value.field == "out_dir"  # the library names its argument, the CLI its flag
    s = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    assert s.flown_runs == c.spec.draws - c.spec.chunk_size  # the first chunk was not flown again
    assert_same_table(s.runs, ref)
    assert not list((out / "parts").glob(".*.tmp"))
    # resuming a finished campaign flies nothing and rewrites the same table
    s2 = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    assert s2.flown_runs == 0
    assert_same_table(s2.runs, ref)


def test_resume_with_another_configuration_is_refused(reference, tmp_path):
    c, _, _ = reference
    out = tmp_path / "o"
    with pytest.raises(_Abort):
        run_campaign(c, out, workers=1, backend=FAKE, progress=False, abort_after_chunks=1)
    other = make_campaign(tmp_path, name="other.yaml", subs={"seed: 12345": "seed: 999"})
    with pytest.raises(InputError, match="different campaign configuration"):
        run_campaign(other, out, workers=1, backend=FAKE, progress=False, resume=True)
    # a comment does not change the configuration
    plain = make_campaign(tmp_path, name="plain.yaml")
    same = make_campaign(tmp_path, name="same.yaml", subs={"# Machinery-test": "# edited comment. Machinery-test"})
    assert same.config_hash == plain.config_hash != c.config_hash


KILL_SCRIPT = """
import sys
from montecarlo.engine import run_campaign
from montecarlo.schema import load_campaign
from montecarlo.testing import FakeBackend
b = FakeBackend(delay_s=0.4)
c = load_campaign(sys.argv[1], backend=b)
run_campaign(c, sys.argv[2], workers=1, backend=b, progress=False, resume=True)
"""


def test_kill_and_resume(reference, tmp_path):
    c, _, ref = reference
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-c", KILL_SCRIPT, c.source, str(out)], cwd=ROOT)
    manifest = out / "manifest.json"
    deadline = time.time() + 60
    try:
        while time.time() < deadline:
            if manifest.exists():
                try:  # manifest.json and the journal of the chunks stored since
                    if read_manifest(out)["chunks"]:
                        break
                except InputError:
                    pass  # cannot happen with atomic writes and whole lines; tolerated to fail below instead
            time.sleep(0.01)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(30)
    done = read_manifest(out)["chunks"]
    assert not json.loads(manifest.read_text())["chunks"]  # the chunks were in the journal only
    assert 1 <= len(done) < 3 and not (out / "runs.parquet").exists()  # killed mid-campaign
    s = run_campaign(c, out, workers=1, backend=FAKE, progress=False, resume=True)
    assert s.flown_runs == c.spec.draws - sum(len(v["run_ids"]) for v in done.values())
    assert_same_table(s.runs, ref)


def test_replay_matches_and_detects_a_changed_row(reference, tmp_path):
    c, out, ref = reference
    rep = replay(out, 2, backend=FAKE)
    assert rep.match and set(rep.models) == set(c.models)
    png = tmp_path / "r.png"
    plot_replay(rep, png)
    assert png.stat().st_size > 10_000
    one = replay(out, 2, model="bauer_split", backend=FAKE)
    assert one.match and one.models == ("bauer_split",)
    # tamper with the stored table: replay reports the difference
    bad = tmp_path / "bad"
    shutil.copytree(out, bad)
    t = pq.read_table(bad / "runs.parquet")
    df = t.to_pandas()
    df.loc[(df.run_id == 2) & (df.model == "bauer_split"), "hutton.max_amplitude_m"] *= 1.0 + 1e-12
    pq.write_table(pa_table(df, t.schema.metadata), bad / "runs.parquet")
    rep = replay(bad, 2, backend=FAKE)
    assert not rep.match
    assert [d[0] for d in rep.diffs["bauer_split"]] == ["hutton.max_amplitude_m"] and not rep.diffs["pendulum"]
    with pytest.raises(InputError) as ei:
        replay(out, 99, backend=FAKE)
    assert ei.value.field == "run_id"  # the library names its argument (the CLI: --run)
    with pytest.raises(InputError) as ei:
        replay(out, 1, model="spring", backend=FAKE)
    assert ei.value.field == "model"


def pa_table(df, meta):
    import pyarrow as pa

    return pa.Table.from_pandas(df, preserve_index=False).replace_schema_metadata(meta)


def test_failed_runs_are_recorded_and_the_campaign_goes_on(tmp_path):
    # zeta_r = -0.45 makes the fake's hutton tank grow as exp(0.45 omega t): non-finite.
    # radius normal(0.15, 0.2): some draws are negative, which the vehicle rejects.
    subs = {
        "draws: 6": "draws: 8",
        """  - path: tanks.hutton.zeta_r
    dist: uniform
    low: 0.001
    high: 0.04""": """  - path: tanks.hutton.zeta_r
    dist: choice
    values: [-0.45, 0.01]
  - path: tanks.second.radius_m
    dist: normal
    mean: 0.15
    std: 0.2""",
    }
    c = make_campaign(tmp_path, subs=subs)
    s = run_campaign(c, tmp_path / "o", workers=1, backend=FAKE, progress=False)
    df = s.runs
    assert len(df) == 16
    bad_vehicle = df[df.status == "invalid_vehicle"]
    assert len(bad_vehicle) and (bad_vehicle["tanks.second.radius_m"] < 1e-3).all()
    assert bad_vehicle.message.str.contains("tanks.second.radius_m").all()
    nonfinite = df[df.status == "nonfinite"]
    assert len(nonfinite) and (nonfinite["tanks.hutton.zeta_r"] == -0.45).all()
    assert nonfinite["hutton.diverged"].all() and (nonfinite.message != "").all()
    flown = df[df.status != "invalid_vehicle"]
    neg = flown["tanks.hutton.zeta_r"] == -0.45
    assert flown[neg]["hutton.diverged"].all()  # non-finite, or beyond the tank wall
    assert not flown[~neg]["hutton.diverged"].any() and (flown[~neg].status == "ok").all()
