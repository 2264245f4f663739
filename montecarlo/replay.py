"""Exact replay of one stored run: rebuild it from the stored campaign and seed, fly it
again (alone, N = 1), compare every stored column, plot its histories.

The rebuilt run uses the campaign and vehicle files stored with the results (not the
files in ``configs/`` now), so a replay checks the machinery and the simulator, not a
changed input. Because a run's draws depend only on ``(seed, run_id)`` and a lockstep
batch never couples its members, the replayed row must equal the stored one exactly.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from delta_sim.errors import InputError
from montecarlo.runner import run_chunk
from montecarlo.schema import load_campaign
from montecarlo.store import MANIFEST, read_manifest, read_runs


@dataclass
class Replay:
    run_id: int
    models: tuple[str, ...]
    stored: pd.DataFrame  #: the stored rows of the run (one per model)
    replayed: pd.DataFrame  #: the rows computed again
    diffs: dict  #: model -> list of (column, stored, replayed) that differ
    flights: dict  #: model -> FlightResult of the replayed run
    tank_names: tuple[str, ...]
    radii_m: dict  #: tank -> radius, m

    @property
    def match(self) -> bool:
        return not any(self.diffs.values())

    def to_json(self) -> dict:
        def clean(v):
            if isinstance(v, (np.bool_, bool)):
                return bool(v)
            if isinstance(v, (np.integer,)):
                return int(v)
            if isinstance(v, (np.floating, float)):
                return None if math.isnan(v) else float(v)
            return v

        return {
            "run_id": self.run_id,
            "match": self.match,
            "models": {
                m: {
                    "match": not self.diffs[m],
                    "diffs": [{"column": c, "stored": clean(a), "replayed": clean(b)} for c, a, b in self.diffs[m]],
                    "row": {k: clean(v) for k, v in self.replayed[self.replayed.model == m].iloc[0].items()},
                }
                for m in self.models
            },
        }


def _same(a, b) -> bool:
    na = a is None or (isinstance(a, float) and math.isnan(a))
    nb = b is None or (isinstance(b, float) and math.isnan(b))
    if na or nb:
        return na and nb
    return a == b


def load_stored_campaign(out_dir: str | os.PathLike, backend=None):
    d = Path(out_dir)
    if not (d / MANIFEST).exists():
        raise InputError("out_dir", f"{d} is not a campaign output directory (no {MANIFEST})")
    stored_hash = read_manifest(d).get("config_hash")  # a damaged manifest: one line, no traceback
    campaign = load_campaign(d / "campaign.yaml", vehicle_path=d / "vehicle.yaml", backend=backend)
    if stored_hash != campaign.config_hash:
        raise InputError("out_dir", f"{d}: the stored campaign files do not match the manifest's config hash")
    return campaign


def replay(out_dir: str | os.PathLike, run_id: int, model: str | None = None, backend=None) -> Replay:
    """Fly run ``run_id`` again with ``model`` (default every model) and compare."""
    campaign = load_stored_campaign(out_dir, backend)
    if not 0 <= run_id < campaign.spec.draws:
        raise InputError("run_id", f"must be a run id in [0, {campaign.spec.draws - 1}], got {run_id}")
    runs = read_runs(out_dir, run_id=run_id)  # that run's rows only, whatever the campaign's size
    if model is not None and model not in campaign.models:
        raise InputError("model", f"must be one of the campaign's models ({', '.join(campaign.models)}), got {model!r}")
    models = (model,) if model else campaign.models
    stored = runs[(runs.run_id == run_id) & runs.model.isin(models)].reset_index(drop=True)
    if len(stored) != len(models):
        raise InputError("run_id", f"run {run_id} is not in {out_dir}/runs.parquet")
    # Fly only the models asked for: a campaign restricted to them (same draws).
    sub = dataclasses.replace(campaign, spec=campaign.spec.model_copy(update={"models": list(models)}))
    res = run_chunk(sub, [run_id], backend, keep_flights=True)
    replayed = res.rows.to_pandas()
    diffs: dict = {}
    for m in models:
        a = stored[stored.model == m].iloc[0]
        b = replayed[replayed.model == m].iloc[0]
        cols = list(dict.fromkeys(list(stored.columns) + list(replayed.columns)))
        diffs[m] = [(c, a.get(c), b.get(c)) for c in cols if not _same(a.get(c), b.get(c))]
    flights = {}
    radii = {}
    for m, (ids, results) in (res.flights or {}).items():
        if ids and not isinstance(results[0], Exception):
            flights[m] = results[0]
            for t in campaign.tank_names:
                r = (results[0].summary or {}).get(f"tank.{t}.radius_m")
                if r is not None:
                    radii[t] = float(r)
    return Replay(run_id, models, stored, replayed, diffs, flights, campaign.tank_names, radii)


def plot_replay(rep: Replay, path: str | os.PathLike):
    """The replayed run's histories, every model overlaid (the baseline model on top).

    One row per tank: the slosh-mass path seen from the nose over the whole flight, the
    path during the first detected rotary episode (the paper's Fig 8; zoomed, since rotary
    motion may be a small fraction of the radius), and the radial amplitude with rotary
    episodes shaded. Last row: roll rate, attitude errors and gimbal angles.
    """
    import matplotlib

    from delta_sim.plotting.canvas import subplots

    tanks = rep.tank_names
    nrows = len(tanks) + 1
    fig, axes = subplots(nrows, 3, figsize=(15, 3.6 * nrows), squeeze=False)
    colors = dict(zip(rep.models, matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]))
    rows = {m: rep.replayed[rep.replayed.model == m].iloc[0] for m in rep.models}

    def square(ax, lim, a, title):
        if a > 0 and lim > 0.5 * a:
            lim = 1.05 * max(a, lim)
            th = np.linspace(0, 2 * np.pi, 200)
            ax.plot(a * np.cos(th), a * np.sin(th), color="0.6", lw=0.8)
            note = "grey: tank wall"
        else:
            note = f"tank radius {a:.3g} m, off scale"
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("y (m)")
        ax.set_ylabel("z (m)")
        ax.set_title(f"{title}\n({note})", fontsize=10)

    for i, tank in enumerate(tanks):
        a = rep.radii_m.get(tank, math.nan)
        ax_all, ax_rot, ax_amp = axes[i]
        reach = reach_rot = 0.0
        episode = None  # (model, onset, end) of the earliest rotary episode of any model
        for m in rep.models:
            row = rows[m]
            if bool(row.get(f"{tank}.rotary", False)):
                on, du = float(row[f"{tank}.rotary_onset_s"]), float(row[f"{tank}.rotary_duration_s"])
                if episode is None or on < episode[1]:
                    episode = (m, on, on + du)
        for m, res in rep.flights.items():
            y, z = res.channels.get(f"tank.{tank}.y_m"), res.channels.get(f"tank.{tank}.z_m")
            if y is None:
                continue
            t = np.asarray(res.t_s)
            c = colors[m]
            zo = 3 + len(rep.models) - rep.models.index(m)
            r = np.hypot(y, z)
            reach = max(reach, float(np.nanmax(r, initial=0.0)))
            ax_all.plot(y, z, lw=0.6, color=c, label=m, zorder=zo)
            ax_amp.plot(t, r, lw=0.8, color=c, label=m, zorder=zo)
            row = rows[m]
            if bool(row.get(f"{tank}.rotary", False)):
                on, du = float(row[f"{tank}.rotary_onset_s"]), float(row[f"{tank}.rotary_duration_s"])
                ax_amp.axvspan(on, on + du, color=c, alpha=0.15, lw=0)
            if episode is not None:
                sel = (t >= episode[1]) & (t <= episode[2])
                if sel.any():
                    ax_rot.plot(y[sel], z[sel], lw=0.6, color=c, label=m, zorder=zo)
                    reach_rot = max(reach_rot, float(np.nanmax(np.abs(np.r_[y[sel], z[sel]]), initial=0.0)))
        square(ax_all, 1.1 * reach or 1.0, a, f"{tank}: slosh-mass path seen from the nose")
        if episode is None:
            ax_rot.axis("off")
            ax_rot.text(0.5, 0.5, f"{tank}: no rotary limit cycle detected", ha="center", va="center")
        else:
            square(ax_rot, 1.1 * reach_rot or 1.0, a,
                   f"{tank}: during the rotary episode of {episode[0]}, {episode[1]:.0f}-{episode[2]:.0f} s")
        ax_amp.set_xlabel("t (s)")
        ax_amp.set_ylabel("radial amplitude (m)")
        ax_amp.set_title(f"{tank}: radial amplitude of the slosh mass (shaded: rotary)", fontsize=10)

    ax_roll, ax_att, ax_gim = axes[-1]
    for m, res in rep.flights.items():
        c = colors[m]
        t = np.asarray(res.t_s)
        ch = res.channels
        if "roll_rate_rad_s" in ch:
            ax_roll.plot(t, np.degrees(ch["roll_rate_rad_s"]), lw=0.8, color=c, label=m)
        for axis, ls in (("pitch", "-"), ("yaw", "--")):
            if f"attitude_error_{axis}_rad" in ch:
                ax_att.plot(t, np.degrees(ch[f"attitude_error_{axis}_rad"]), ls, lw=0.8, color=c, label=f"{m} {axis}")
            if f"gimbal_{axis}_rad" in ch:
                ax_gim.plot(t, np.degrees(ch[f"gimbal_{axis}_rad"]), ls, lw=0.8, color=c, label=f"{m} {axis}")
    for ax, lab in ((ax_roll, "roll rate (deg/s)"), (ax_att, "attitude error (deg)"), (ax_gim, "gimbal angle (deg)")):
        ax.set_xlabel("t (s)")
        ax.set_ylabel(lab)
    txt = [f"run {rep.run_id}: " + ("replay matches the stored row" if rep.match else "REPLAY DIFFERS from the stored row")]
    for m in rep.models:
        row = rows[m]
        txt.append(f"{m}: {row['status']}, rotary {bool(row['rotary'])}, unstable {bool(row['unstable'])}, "
                   f"diverged {bool(row['diverged'])}")
    fig.suptitle("   |   ".join(txt), fontsize=10)
    for ax in axes.ravel():
        if ax.has_data():
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return fig  # on its own Agg canvas (delta_sim.plotting.canvas): the backend is left alone
