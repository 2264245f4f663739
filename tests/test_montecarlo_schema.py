"""Campaign files: validation (every problem, with lines), distributions, seeding, paths."""

import math
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from delta_sim.cli import main
from montecarlo import distributions as D
from montecarlo.paths import PathError, get_path, path_problem, set_paths
from montecarlo.sampling import draw_run, run_rng
from montecarlo.schema import CampaignError, load_campaign
from montecarlo.testing import FAKE_BACKEND
from montecarlo.yamlmarks import line_of, load_marked

DATA = Path(__file__).parent / "data" / "campaigns"
ROOT = Path(__file__).resolve().parents[1]


# ------------------------------------------------------------------- validation
def _problems(name):
    with pytest.raises(CampaignError) as ei:
        load_campaign(DATA / name)
    return {(p.line, p.field) for p in ei.value.problems}, ei.value


def test_every_problem_reported_together_with_its_line():
    found, err = _problems("bad_many.yaml")
    expected = {
        (4, "draws"),  # bad type
        (7, "models[2]"),  # unknown model
        (8, "colour"),  # unknown top-level key
        (15, "dispersions[0].std"),  # invalid parameter
        (16, "dispersions[1].path"),  # path not in the vehicle
        (23, "dispersions[2].high"),  # low > high
        (25, "dispersions[3].dist"),  # unknown distribution
        (30, "dispersions[4].cov"),  # not PSD
        (35, "dispersions[5].colour"),  # unknown key in a dispersion
        (39, "dispersions[6].weights"),  # weights / values mismatch
    }
    assert found == expected
    text = str(err)
    assert "10 problems" in text and f"bad_many.yaml:30: dispersions[4].cov" in text
    assert "no key 'no_such_key'" in text


def test_vehicle_dependent_problems():
    found, err = _problems("bad_ranges.yaml")
    assert found == {
        (7, "models"),  # twice
        (13, "detection.min_duration_s"),  # shorter than a window
        (15, "dispersions[0]"),  # uniform bound 1.5 is not a damping ratio (the vehicle says so)
        (19, "dispersions[1]"),  # 'water' is not a propellant
        (27, "dispersions[3].path"),  # offset on a non-numeric nominal ('smooth_wall')
        (32, "dispersions[4].paths"),  # same path twice in a group
        (36, "dispersions[5].path"),  # engines.thrust_vac_n already dispersed by [2]
    }
    assert "must be a damping ratio" in str(err)


def test_yaml_syntax_and_missing_vehicle():
    found, _ = _problems("bad_yaml.yaml")
    assert found == {(7, "<yaml>")}
    found, err = _problems("bad_vehicle_ref.yaml")
    assert found == {(2, "vehicle")} and "no_such_vehicle.yaml" in str(err)


def test_asymmetric_covariance_and_semidefinite_factor():
    assert "not symmetric" in D.psd_problem(np.array([[1.0, 0.5], [0.4, 1.0]]))
    assert "not positive semi-definite" in D.psd_problem(np.array([[1.0, 2.0], [2.0, 1.0]]))
    singular = np.array([[1.0, 1.0], [1.0, 1.0]])  # PSD, rank 1: Cholesky fails
    assert D.psd_problem(singular) is None
    L = D.covariance_factor(singular)
    np.testing.assert_allclose(L @ L.T, singular, atol=1e-12)


@pytest.mark.parametrize("name", ["bad_many.yaml", "bad_ranges.yaml", "bad_yaml.yaml", "bad_vehicle_ref.yaml"])
def test_cli_exit_2_and_nothing_written(tmp_path, capsys, name):
    out = tmp_path / "out"
    rc = main(["campaign", str(DATA / name), "--out", str(out), "--workers", "1", "--no-progress"])
    assert rc == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert "Traceback" not in err
    first = err.splitlines()[0]
    assert first.startswith("delta-sim campaign: error:") and "problem" in first
    # each problem on its own line: file:line: field: message
    assert all(re.match(r".*\.yaml:\d+: \S+: ", ln) for ln in err.splitlines()[1:])


def test_line_lookup_and_yaml12_floats():
    d = load_marked("a: 1\nb:\n  - x: 8.2e6\n    y: 1e-5\n  - 3\n")
    assert d["b"][0]["x"] == 8.2e6 and d["b"][0]["y"] == 1e-5  # YAML 1.1 would give strings
    assert line_of(d, ("b", 0, "y")) == 4
    assert line_of(d, ("b", 1)) == 5
    assert line_of(d, ("b", 0, "tag", "missing")) == 3  # unknown parts fall back to the parent


# ------------------------------------------------------------------------ paths
def test_paths_get_set_copy_on_write():
    m = {"tanks": {"lox": {"zeta_r": 0.01}}, "g": {"man": [{"t": 1.0}, {"t": 2.0}]}}
    out = set_paths(m, {"tanks.lox.zeta_r": 0.02, "g.man.1.t": 5.0})
    assert get_path(out, "tanks.lox.zeta_r") == 0.02 and get_path(out, "g.man.1.t") == 5.0
    assert m["tanks"]["lox"]["zeta_r"] == 0.01 and m["g"]["man"][1]["t"] == 2.0  # input untouched
    assert out["g"]["man"][0] is m["g"]["man"][0]  # untouched branches shared, not copied
    assert "no key 'fuel'" in path_problem(m, "tanks.fuel.zeta_r")
    assert "not an index" in path_problem(m, "g.man.2.t")
    assert "mapping" in path_problem(m, "tanks.lox")
    with pytest.raises(PathError):
        set_paths(m, {"tanks.lox.zeta_x": 1.0})  # dispersions never add keys


# ------------------------------------------------------------------ distributions
N = 20000


def _sample(f, *args):
    rng = np.random.default_rng(1)
    return np.array([f(rng, *args) for _ in range(N)])


def test_distributions_match_their_laws():
    # Kolmogorov-Smirnov against scipy's CDFs; at N = 20000 a correct sampler fails
    # p < 1e-3 once in a thousand seeds, a wrong one (e.g. std doubled) gives p ~ 0.
    x = _sample(D.normal, 2.0, 0.5)
    assert stats.kstest(x, stats.norm(2.0, 0.5).cdf).pvalue > 1e-3
    x = _sample(D.truncated_normal, 0.01, 0.004, 0.005, 0.03)
    assert x.min() >= 0.005 and x.max() <= 0.03
    a, b = (0.005 - 0.01) / 0.004, (0.03 - 0.01) / 0.004
    assert stats.kstest(x, stats.truncnorm(a, b, 0.01, 0.004).cdf).pvalue > 1e-3
    x = _sample(D.uniform, -1.0, 3.0)
    assert stats.kstest(x, stats.uniform(-1.0, 4.0).cdf).pvalue > 1e-3
    x = _sample(D.lognormal, 2.0, 0.3)
    assert stats.kstest(x, stats.lognorm(0.3, scale=2.0).cdf).pvalue > 1e-3
    x = _sample(D.choice, ["a", "b", "c"], [1.0, 2.0, 1.0])
    counts = np.array([(x == v).sum() for v in "abc"])
    assert stats.chisquare(counts, N * np.array([0.25, 0.5, 0.25])).pvalue > 1e-3


@pytest.mark.parametrize("a,b", [(-1.0, 1.0), (0.5, 3.0), (-3.0, -0.5), (-np.inf, 0.2), (1.0, np.inf), (8.0, 9.0), (-9.0, -8.0), (-2.0, 30.0)])
def test_truncated_quantile_agrees_with_scipy(a, b):
    # scipy.stats.truncnorm.ppf as the reference; 1e-9 relative (both are double-precision
    # evaluations of the same quantile; they differ only for u within 1e-9 of 0 or 1).
    u = np.linspace(1e-6, 1 - 1e-6, 101)
    ours = np.array([D.truncated_std_ppf(v, a, b) for v in u])
    np.testing.assert_allclose(ours, stats.truncnorm.ppf(u, a, b), rtol=1e-9, atol=1e-12)


def test_truncated_normal_far_tail_stays_in_bounds():
    # Bounds 8-9 sigma out: the naive inverse-CDF formula returns inf/NaN here.
    x = _sample(D.truncated_normal, 0.0, 1.0, 8.0, 9.0)
    assert np.all((x >= 8.0) & (x <= 9.0)) and np.all(np.isfinite(x))


def test_multivariate_normal_covariance():
    cov = np.array([[4.0, 1.2, 0.0], [1.2, 1.0, -0.3], [0.0, -0.3, 0.25]])
    L = D.covariance_factor(cov)
    rng = np.random.default_rng(3)
    x = np.array([D.multivariate_normal(rng, np.array([1.0, 2.0, 3.0]), L) for _ in range(N)])
    # sample covariance standard error ~ sqrt(2/N) * scale: 1 % of the diagonal; 5 sigma bound
    np.testing.assert_allclose(np.cov(x.T), cov, atol=0.05 * np.sqrt(np.outer(np.diag(cov), np.diag(cov))).max())
    np.testing.assert_allclose(x.mean(axis=0), [1.0, 2.0, 3.0], atol=5 * 2.0 / np.sqrt(N))


# ------------------------------------------------------------------------ seeding
@pytest.fixture(scope="module")
def fake_campaign():
    return load_campaign(DATA / "fake_campaign.yaml", backend=FAKE_BACKEND)


def test_run_draws_depend_on_seed_and_run_id_only(fake_campaign, tmp_path):
    c = fake_campaign
    a = draw_run(c, 3)
    assert draw_run(c, 3) == a
    assert draw_run(c, 4) != a
    # a campaign with 10x the draws and the dispersions in another order: same run 3
    text = (DATA / "fake_campaign.yaml").read_text().replace("draws: 6", "draws: 60")
    head, disp = text.split("dispersions:\n")
    entries = ["  - " + e for e in disp.split("  - ")[1:]]
    shutil.copy(DATA / "fake_vehicle.yaml", tmp_path / "fake_vehicle.yaml")
    (tmp_path / "c.yaml").write_text(head + "dispersions:\n" + "".join(reversed(entries)))
    c2 = load_campaign(tmp_path / "c.yaml", backend=FAKE_BACKEND)
    assert c2.spec.draws == 60 and c2.dispersed_paths != c.dispersed_paths
    assert draw_run(c2, 3) == a
    # dropping a dispersion leaves the others unchanged
    (tmp_path / "d.yaml").write_text(head + "dispersions:\n" + "".join(entries[1:]))
    c3 = load_campaign(tmp_path / "d.yaml", backend=FAKE_BACKEND)
    b = draw_run(c3, 3)
    assert "tanks.hutton.zeta_r" not in b and all(b[k] == a[k] for k in b)
    # another seed changes everything
    (tmp_path / "e.yaml").write_text(text.replace("seed: 12345", "seed: 12346"))
    c4 = load_campaign(tmp_path / "e.yaml", backend=FAKE_BACKEND)
    assert all(draw_run(c4, 3)[k] != a[k] for k in a if k != "tanks.second.alpha_s")


def test_stream_is_numpy_seedsequence_with_run_id_spawn_key():
    import zlib

    g = run_rng(7, 11, "tanks.lox.zeta_r")
    ref = np.random.Generator(np.random.PCG64(np.random.SeedSequence(7, spawn_key=(11, zlib.crc32(b"tanks.lox.zeta_r")))))
    assert g.random() == ref.random()


def test_correlated_group_and_applied_values(fake_campaign):
    c = fake_campaign
    runs = [draw_run(c, k) for k in range(400)]
    a = np.array([[r["tanks.second.zeta_r"], r["tanks.hutton.alpha_s"]] for r in runs])
    # cov [[1e-5, 1e-5], [1e-5, 4e-3]]: correlation 0.05; means 0.03, 0.6667 (5-sigma bounds)
    assert abs(a[:, 0].mean() - 0.03) < 5 * math.sqrt(1e-5 / 400)
    assert abs(a[:, 1].mean() - 0.6667) < 5 * math.sqrt(4e-3 / 400)
    assert set(r["tanks.second.alpha_s"] for r in runs) == {0.5, 0.6667, 0.8}
    assert all(0.0005 <= r["tanks.hutton.zeta_t"] <= 0.004 for r in runs)


def test_apply_scale_and_offset(tmp_path):
    shutil.copy(DATA / "fake_vehicle.yaml", tmp_path / "fake_vehicle.yaml")
    (tmp_path / "c.yaml").write_text(
        "vehicle: fake_vehicle.yaml\ndraws: 3\nseed: 1\nduration_s: 30\nmodels: [pendulum]\n"
        "detection: {window_s: 3.0, min_duration_s: 10.0}\n"
        "dispersions:\n"
        "  - {path: tanks.hutton.radius_m, dist: uniform, low: 0.9, high: 1.1, apply: scale}\n"
        "  - {path: tanks.hutton.alpha_s, dist: uniform, low: -0.1, high: 0.1, apply: offset}\n"
    )
    c = load_campaign(tmp_path / "c.yaml", backend=FAKE_BACKEND)
    for k in range(3):
        v = draw_run(c, k)
        r = run_rng(1, k, "tanks.hutton.radius_m").random()
        assert v["tanks.hutton.radius_m"] == 0.1519 * (0.9 + 0.2 * r)
        assert -0.1 <= v["tanks.hutton.alpha_s"] - 0.6667 <= 0.1


# ---------------------------------------------------------------- shipped configs
@pytest.mark.parametrize("name,draws", [("quickstart.yaml", 20), ("rotary_ascent.yaml", 1000)])
def test_shipped_campaigns_validate(name, draws):
    c = load_campaign(ROOT / "configs" / name)
    assert c.spec.draws == draws
    assert {"pendulum", "bauer_split"} <= set(c.models)
    lox = next(d for d in c.dispersions if d.paths == ("tanks.lox.zeta_r",))
    assert lox.mean == pytest.approx(0.01)  # the paper's ~1 % radial damping
    assert {"tanks.lox.zeta_t", "tanks.lox.alpha_s", "tanks.lox.frequency_scale",
            "guidance.manoeuvres.0.start_s", "guidance.manoeuvres.0.amplitude_deg"} <= set(c.dispersed_paths)


def test_deeply_nested_campaign_file_is_a_user_error(tmp_path, capsys):
    """Lists nested thousands deep (hostile input): PyYAML's recursive parser raised
    RecursionError, and `delta-sim campaign` printed a traceback. Now it is a YAML problem of
    the file: exit status 2, the campaign's problem report (a count, then the problem at
    file:line), no traceback, nothing written."""
    deep = tmp_path / "deep.yaml"
    deep.write_text("name: " + "[" * 3000 + "]" * 3000 + "\n")
    found, err = _problems(deep)  # DATA / an absolute path is that path
    assert found == {(1, "<yaml>")} and "nested too deeply" in str(err)
    out = tmp_path / "out"
    assert main(["campaign", str(deep), "--out", str(out), "--no-progress"]) == 2
    err_text = capsys.readouterr().err
    lines = err_text.strip().splitlines()
    assert "Traceback" not in err_text and len(lines) == 2, lines
    assert "1 problem" in lines[0] and lines[1].strip().endswith(
        "deep.yaml:1: <yaml>: nested too deeply (lists or mappings inside each other, hundreds of levels)"), lines
    assert not out.exists()
    # nesting a campaign can hold is still read
    assert load_marked("a: " + "[" * 50 + "1" + "]" * 50 + "\n")["a"] is not None
    # the report's reader of a stored campaign file treats it as unreadable (no traceback)
    from montecarlo.report.load import _read_yaml

    assert _read_yaml(deep) is None
