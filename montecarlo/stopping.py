"""Stopping a campaign once its answer is known (the ``stop`` block; docs/campaigns.md).

The rule is judged only at fixed draw counts ``n = check_every, 2 check_every, ...`` (and
``max_draws``), each time on the runs with ``run_id < n`` and only once all of them are
complete. Run ids are the draw order, every run's rows depend on its seed and run id alone,
so the decision, the draw count it stops at and the table it leaves are the same whatever
the worker count, the executor, the chunking or the order in which chunks complete.

At a checkpoint ``n`` the campaign stops when any enabled rule holds:

* ``rotary_ci_width: W``: for every model the exact two-sided Clopper-Pearson interval
  (at ``stop.confidence``) of P(rotary) over its ``n`` runs is narrower than ``W``;
* ``requirements: true``: every requirement of the campaign has, for every model it
  judges, the verdict "met" or "failed" (:func:`montecarlo.tolerance.verdict`, at the
  requirement's own coverage and confidence);
* ``n == max_draws`` (``stop.max_draws``, else ``draws``): the campaign's plan is flown.

A note on what a stopped campaign's interval means: evaluating a rule repeatedly and
stopping on success (optional stopping) lets the stated confidence slip a little below
nominal for the rate itself; the checkpoints are few and fixed in advance, and the report
states the stopping draw count and rule so an analyst can judge it.

:class:`Tally` keeps only the columns the rules need (run id, model, the rotary flag and
each requirement's quantity), so memory stays bounded by draws x models x a few numbers.
Pure logic: no I/O; the engine feeds it each completed chunk's rows.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import pyarrow as pa

from montecarlo.schema import requirement_column
from montecarlo.tolerance import FAILED, MET, verdict


@dataclass(frozen=True)
class Decision:
    stop: bool
    draws: int  #: the checkpoint judged (draws 0 .. draws-1)
    reason: str  #: which rule held, in words ("" when not stopping)
    widths: dict = field(default_factory=dict)  #: model -> width of the P(rotary) interval
    verdicts: dict = field(default_factory=dict)  #: "<requirement> | <model>" -> verdict

    def as_dict(self) -> dict:
        return {"draws": self.draws, "reason": self.reason, "rotary_ci_width": self.widths,
                "requirements": self.verdicts}


def checkpoints(spec) -> list[int]:
    """The draw counts at which the rule is judged (the last is the maximum)."""
    last = spec.max_draws
    if spec.stop is None:
        return [last]
    pts = list(range(spec.stop.check_every, last, spec.stop.check_every))
    return pts + [last]


def segments(spec, todo: list[int]) -> list[tuple[int, list[int]]]:
    """``(checkpoint, run ids still to fly below it and at or above the previous one)``."""
    out, prev = [], 0
    todo = sorted(todo)
    for n in checkpoints(spec):
        out.append((n, [r for r in todo if prev <= r < n]))
        prev = n
    return out


class Tally:
    """The columns the stopping rule reads, of every completed run."""

    def __init__(self, campaign):
        self.spec = campaign.spec
        self.models = tuple(campaign.models)
        self.frames: list[pd.DataFrame] = []

    def columns(self, names) -> list[str]:
        """The columns of a table with columns ``names`` that the rule reads."""
        keep = ["run_id", "model", "rotary"]
        for r in self.spec.requirements:
            c = requirement_column(r.quantity, names)
            if c is not None and c not in keep:
                keep.append(c)
        return [c for c in keep if c in names]

    def add(self, rows: pa.Table) -> None:
        """Keep the rule's columns of a chunk's rows (:func:`montecarlo.runner.tabulate`)."""
        self.frames.append(rows.select(self.columns(rows.column_names)).to_pandas())

    def decide(self, n: int) -> Decision:
        """Judge the rule on the runs with ``run_id < n`` (all of them must be complete)."""
        # the one Clopper-Pearson of the package (imported here: the campaign process need
        # not import the report's plotting stack)
        from montecarlo.report.stats import clopper_pearson

        df = pd.concat(self.frames, ignore_index=True) if self.frames else pd.DataFrame(columns=["run_id", "model"])
        df = df[df["run_id"] < n]
        st = self.spec.stop
        reasons = []
        widths, verdicts = {}, {}
        for m in self.models:
            rows = df[df["model"] == m]
            if len(rows) != n:
                raise RuntimeError(f"checkpoint {n}: {len(rows)} runs of {m} complete, expected {n}")
            if st is not None and st.rotary_ci_width is not None:
                lo, hi = clopper_pearson(int(rows["rotary"].astype(bool).sum()), n, st.confidence)
                widths[m] = hi - lo
        if widths and all(w < st.rotary_ci_width for w in widths.values()):
            reasons.append(f"the {st.confidence:.0%} interval of P(rotary) of every model is narrower "
                           f"than {st.rotary_ci_width:g}")
        for req in self.spec.requirements:
            col = requirement_column(req.quantity, df.columns)
            for m in req.models or self.models:
                vals = df.loc[df["model"] == m, col].to_numpy(float) if col else np.full(n, np.nan)
                v = verdict(vals, req.limit, req.sense, req.coverage, req.confidence)
                verdicts[f"{req.label} | {m}"] = v.verdict
        if st is not None and st.requirements and verdicts and all(v in (MET, FAILED) for v in verdicts.values()):
            reasons.append("every requirement is shown met or failed")
        if n >= self.spec.max_draws:
            reasons.append(f"the maximum of {self.spec.max_draws} draws is flown")
        return Decision(bool(reasons), n, "; ".join(reasons), widths, verdicts)
