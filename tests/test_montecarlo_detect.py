"""Rotary limit-cycle / instability / divergence detector (montecarlo.detect).

The rotary cases are the paper's standalone Hutton-tank runs (Section 4, Figs 4-6): water,
radius 0.1519 m, deep fill, eta = Omega / omega = 1.01, X0 = 0.0054 a, improved Bauer
model with split damping, near-zero initial state. Fig 4 (zeta_r = zeta_t = 0.184 %) and
Fig 6 (zeta_r = 3.7 %, zeta_t = 0.184 %) converge to a stable rotary limit cycle; Fig 5 is
chaotic. The paper's text and caption disagree on Fig 5's damping; the caption's values
(zeta_r = 0.184 %, zeta_t = 0.02 %) give the chaotic swirl reversals in our simulation
and are the ones tested here (the text's zeta_r = 0.02 % settles slowly into a
near-circular rotary motion instead).
"""

import math

import numpy as np
import pytest

from delta_sim.analysis import regime
from delta_sim.slosh import excitation as ex
from delta_sim.slosh.modal import tank_modes
from delta_sim.slosh.models import BAUER, SPRING
from montecarlo.detect import Thresholds, detect_tank, window_metrics

A = 0.1519  # Hutton tank radius, m
G = 9.81
OMEGA = tank_modes(A, 3.0 * A, G).first.omega_rad_s  # deep fill, h/a = 3
DT, T_END, REC = 0.002, 300.0, 10  # 290 steps per period; 28.8 samples per period
# Tank-scale thresholds: 3 s windows = 5.2 periods; 20 s = 35 periods.
TH = Thresholds(window_s=3.0, min_duration_s=20.0, growth_window_s=10.0)

CASES = {  # (zeta_r, zeta_t)
    "fig4": (0.00184, 0.00184),
    "fig5": (0.00184, 0.0002),
    "fig6": (0.037, 0.00184),
}


@pytest.fixture(scope="module")
def hutton():
    p = np.zeros((len(CASES), ex.N_PARAMS))
    for i, (zr, zt) in enumerate(CASES.values()):
        p[i] = [OMEGA, G, zr, zt, 2.0 / 3.0, A, 0.0054 * A, 1.01 * OMEGA]
    x0 = np.zeros((len(CASES), 4))
    x0[:, 0] = x0[:, 1] = 1e-4 * A
    hist, status = ex.integrate_base_excited(BAUER, p, x0, DT, int(T_END / DT), REC)
    assert (status == 0).all()
    t = np.arange(hist.shape[1]) * DT * REC
    return t, dict(zip(CASES, hist))


def _flags(t, h, th=TH):
    return detect_tank(t, h[:, 0], h[:, 1], h[:, 2], h[:, 3], A, th)


def test_fig4_symmetric_damping_converges_to_rotary_limit_cycle(hutton):
    t, h = hutton
    f = _flags(t, h["fig4"])
    assert f.rotary and f.rotary_direction in (1, -1)
    # The episode lasts to the end of the run once established (a stable limit cycle).
    assert f.rotary_onset_s + f.rotary_duration_s == pytest.approx(T_END, abs=TH.window_s)
    # Amplitude: the limit-cycle radius of the slosh mass, a fraction of the tank radius;
    # checked against the tail's own mean radius (independent of the windowing).
    ep = (t >= f.rotary_onset_s) & (t <= f.rotary_onset_s + f.rotary_duration_s + 1e-9)
    assert f.rotary_amplitude_m == pytest.approx(np.hypot(h["fig4"][ep, 0], h["fig4"][ep, 1]).mean(), rel=1e-9)
    assert 0.1 * A < f.rotary_amplitude_m < 0.4 * A
    assert not f.diverged


def test_fig5_chaotic_response_is_not_a_rotary_limit_cycle(hutton):
    t, h = hutton
    f = _flags(t, h["fig5"])
    assert not f.rotary
    # ... although it swirls strongly at times, in both directions (chaotic reversals).
    wm = window_metrics(t, *h["fig5"].T, TH.window_s)
    big = wm.mean_amplitude_m > 0.05 * A
    assert wm.swirl[big].max() > 0.9 and wm.swirl[big].min() < -0.9
    assert f.max_abs_swirl > 0.9


def test_fig6_baffle_damping_reaches_rotary_faster_than_fig4(hutton):
    t, h = hutton
    f4, f6 = _flags(t, h["fig4"]), _flags(t, h["fig6"])
    assert f6.rotary
    # Paper: "The response reaches the stable rotary limit cycle more quickly".
    assert f6.rotary_onset_s < f4.rotary_onset_s
    # Higher radial damping: the forced planar growth phase does not exceed the threshold.
    assert not f6.diverged


def test_direction_follows_the_sense_of_rotation(hutton):
    t, h = hutton
    s = h["fig6"]
    f = _flags(t, s)
    mirrored = s * np.array([1.0, -1.0, 1.0, -1.0])  # z -> -z reverses the rotation
    g = detect_tank(t, mirrored[:, 0], mirrored[:, 1], mirrored[:, 2], mirrored[:, 3], A, TH)
    assert g.rotary and g.rotary_direction == -f.rotary_direction
    assert g.rotary_onset_s == f.rotary_onset_s
    # sign convention: positive = angular momentum y zdot - z ydot > 0 (from +y toward +z)
    tail = t > f.rotary_onset_s
    lz = np.mean(s[tail, 0] * s[tail, 3] - s[tail, 1] * s[tail, 2])
    assert np.sign(lz) == f.rotary_direction


def test_planar_forced_response_is_not_rotary():
    # Same tank, forced along y only, started on the y axis with the linear spring model:
    # the motion stays in the y-z plane's y axis (exactly planar) and grows at resonance.
    p = np.array([[OMEGA, G, 0.01, 0.01, 2.0 / 3.0, A, 0.0054 * A, 0.9 * OMEGA]])
    x0 = np.array([[1e-3 * A, 0.0, 0.0, 0.0]])
    hist, _ = ex.integrate_base_excited(SPRING, p, x0, DT, int(60 / DT), REC)
    t = np.arange(hist.shape[1]) * DT * REC
    f = _flags(t, hist[0])
    assert not f.rotary and f.max_abs_swirl == 0.0
    wm = window_metrics(t, *hist[0].T, TH.window_s)
    assert np.all(wm.axis_ratio == 0.0)


def test_planar_bauer_is_not_rotary_below_resonance():
    # Nonlinear Bauer model, planar initial state and forcing at eta = 0.9 (branch I, the
    # stable in-plane response below resonance): planar, steady, not rotary.
    p = np.array([[OMEGA, G, 0.00184, 0.00184, 2.0 / 3.0, A, 0.0054 * A, 0.9 * OMEGA]])
    x0 = np.array([[1e-4 * A, 0.0, 0.0, 0.0]])
    hist, _ = ex.integrate_base_excited(BAUER, p, x0, DT, int(120 / DT), REC)
    t = np.arange(hist.shape[1]) * DT * REC
    f = _flags(t, hist[0])
    assert not f.rotary and not f.unstable and not f.diverged
    assert f.max_amplitude_m > 0.01 * A  # above the amplitude floor: judged, and found planar


def test_growth_rate_of_a_negatively_damped_mode():
    # Free linear mode with zeta = -0.5 %: envelope exp(+0.005 omega t), omega = 10.9 rad/s.
    zeta = -0.005
    p = np.array([[OMEGA, G, zeta, zeta, 0.0, A, 0.0, 0.0]])
    x0 = np.array([[1e-3 * A, 0.0, 0.0, 0.0]])
    hist, _ = ex.integrate_base_excited(SPRING, p, x0, DT, int(100 / DT), REC)
    t = np.arange(hist.shape[1]) * DT * REC
    th = Thresholds(window_s=3.0, min_duration_s=20.0, growth_window_s=10.0, growth_rate_min_1_s=0.02)
    f = _flags(t, hist[0], th)
    expected = -zeta * OMEGA  # 0.0545 1/s; envelope sampling at 20 Hz limits the fit to ~1 %
    assert f.unstable
    assert f.growth_rate_1_s == pytest.approx(expected, rel=0.03)
    # the same mode with positive damping decays: not unstable
    p[0, ex.P_ZETA_R] = p[0, ex.P_ZETA_T] = -zeta
    hist2, _ = ex.integrate_base_excited(SPRING, p, 100 * x0, DT, int(100 / DT), REC)  # 0.1 a
    g = _flags(t, hist2[0], th)
    assert not g.unstable and g.growth_rate_1_s == pytest.approx(-expected, rel=0.03)
    # growth of a tiny (sub-floor) oscillation is not flagged
    tiny = hist[0] * 1e-6
    assert not _flags(t, tiny, th).unstable


def test_divergence_non_finite_and_beyond_the_wall():
    t = np.arange(0, 30, 0.05)
    y = 0.01 * A * np.cos(3 * t)
    z = 0.01 * A * np.sin(3 * t)
    yd, zd = -0.03 * A * np.sin(3 * t), 0.03 * A * np.cos(3 * t)
    f = detect_tank(t, y, z, yd, zd, A, TH)
    assert not f.diverged and math.isnan(f.diverged_s)
    y2 = y.copy()
    y2[400:] = np.nan
    g = detect_tank(t, y2, z, yd, zd, A, TH)
    assert g.diverged and g.diverged_s == pytest.approx(t[400])
    y3 = y.copy()
    y3[300] = 1.2 * A
    h = detect_tank(t, y3, z, yd, zd, A, TH)
    assert h.diverged and h.diverged_s == pytest.approx(t[300])


def test_window_axis_ratio_equals_the_regime_module_on_each_window(hutton):
    # Equivalence of code paths: the vectorised window measure and T's per-array function.
    t, h = hutton
    s = h["fig5"]
    wm = window_metrics(t, *s.T, TH.window_s)
    n_w = int(round(TH.window_s / (t[1] - t[0])))
    hop = n_w // 4
    for k in range(0, len(wm.t_s), 97):
        seg = slice(k * hop, k * hop + n_w)
        assert wm.axis_ratio[k] == pytest.approx(regime.axis_ratio(s[seg, 0], s[seg, 1]), abs=1e-9)


def test_circle_and_ellipse_measures():
    # A harmonic ellipse with semi-axes 2, 1 swept counter-clockwise: q = 0.5 exactly.
    t = np.arange(0, 40, 0.01)
    w = 2.0
    y, z = 2.0 * np.cos(w * t), 1.0 * np.sin(w * t)
    yd, zd = -4.0 * np.sin(w * t), 2.0 * np.cos(w * t)
    wm = window_metrics(t, y, z, yd, zd, math.pi)  # one period per window
    assert np.allclose(wm.axis_ratio, 0.5, atol=2e-3)
    # S = A B w / mean(r |v|) for a harmonic ellipse; mean over one period by quadrature
    ph = np.linspace(0, 2 * math.pi, 100001)[:-1]
    c, s_ = np.cos(ph), np.sin(ph)
    expected = 2.0 / np.mean(np.sqrt((4 * c * c + s_ * s_) * (4 * s_ * s_ + c * c)))
    assert np.allclose(wm.swirl, expected, rtol=2e-3)  # windows hold 314 or 315 samples of a period
    assert np.allclose(-window_metrics(t, y, -z, yd, -zd, math.pi).swirl, wm.swirl)
    assert np.all(wm.amplitude_change[4:] < 1e-2)  # steady


def _numpy_window_measures(y, z, yd, zd, n_w, hop):
    """The window measures written with numpy on sliding-window views (the detector's form
    before it was compiled, issue 15): an independent evaluation of the same definitions."""
    from numpy.lib.stride_tricks import sliding_window_view

    def win(a):
        return sliding_window_view(a, n_w)[::hop]

    yw, zw = win(y), win(z)
    dy, dz = yw - yw.mean(axis=1, keepdims=True), zw - zw.mean(axis=1, keepdims=True)
    rho = np.hypot(dy, dz)
    lz = (dy * win(zd) - dz * win(yd)).sum(axis=1)
    norm = (rho * np.hypot(win(yd), win(zd))).sum(axis=1)
    syy, szz, syz = (dy * dy).mean(axis=1), (dz * dz).mean(axis=1), (dy * dz).mean(axis=1)
    half, disc = 0.5 * (syy + szz), np.sqrt((0.5 * (syy - szz)) ** 2 + syz * syz)
    with np.errstate(invalid="ignore", divide="ignore"):
        swirl = np.where(norm > 0, lz / norm, 0.0)
        q = np.where(half + disc > 0, np.sqrt(np.maximum(half - disc, 0.0) / (half + disc)), 0.0)
    return swirl, q, np.sqrt(syy + szz), rho.mean(axis=1), win(np.hypot(y, z)).max(axis=1)


def test_compiled_window_measures_equal_the_numpy_forms(hutton):
    # Equivalence of code paths on the three Hutton histories (rotary, chaotic, rotary) and
    # a planar one through the axis: the compiled sums run in another order than numpy's
    # pairwise ones, so agreement is to round-off (the swirl and axis ratio are O(1)).
    from delta_sim.analysis.windows import envelope_fits, window_measures

    t, h = hutton
    planar = np.stack([h["fig4"][:, 0], 0.0 * h["fig4"][:, 0], h["fig4"][:, 2], 0.0 * h["fig4"][:, 2]], axis=1)
    n_w = int(round(TH.window_s / (t[1] - t[0])))
    hop = n_w // 4
    for s in (*h.values(), planar):
        cols = [np.ascontiguousarray(s[:, j]) for j in range(4)]
        got = window_measures(*cols, np.hypot(cols[0], cols[1]), n_w, hop)
        want = _numpy_window_measures(*cols, n_w, hop)
        assert len(got[0]) == (len(t) - n_w) // hop + 1
        for g, w, scale in zip(got, want, (1.0, 1.0, A, A, A)):
            np.testing.assert_allclose(g, w, rtol=0, atol=1e-13 * scale)
    pcols = [np.ascontiguousarray(planar[:, j]) for j in range(4)]
    assert np.all(window_measures(*pcols, np.hypot(pcols[0], pcols[1]), n_w, hop)[1] == 0.0)
    bad = h["fig4"].copy()
    bad[500, 1] = np.nan  # the kernels do not propagate a NaN: the public function refuses it
    with pytest.raises(ValueError, match="finite"):
        window_metrics(t, *bad.T, TH.window_s)
    # the envelope fits against numpy's least squares on each span (polyfit: another method)
    wm = window_metrics(t, *h["fig6"].T, TH.window_s)
    m = 9
    sigma, r2, emin, at_end = envelope_fits(wm.t_s, wm.envelope_m, m)
    assert len(sigma) == len(wm.t_s) - m + 1
    for j in range(0, len(sigma), 37):
        tt, ln = wm.t_s[j:j + m], np.log(wm.envelope_m[j:j + m])
        slope, icpt = np.polyfit(tt, ln, 1)
        res = ln - (slope * tt + icpt)
        assert sigma[j] == pytest.approx(slope, rel=1e-9, abs=1e-12)
        assert r2[j] == pytest.approx(1.0 - (res @ res) / np.sum((ln - ln.mean()) ** 2), rel=1e-9, abs=1e-12)
        assert emin[j] == wm.envelope_m[j:j + m].min()
        assert at_end[j] == (wm.envelope_m[j + m - 1] == wm.envelope_m[j:j + m].max())
