"""Running a campaign end to end: open the store, fly the chunks not yet done, consolidate."""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass

import pandas as pd

from delta_sim.errors import InputError
from montecarlo import stopping
from montecarlo.consolidate import read_part
from montecarlo.executors import CampaignInterrupted, open_executor
from montecarlo.runner import flagged_run_ids
from montecarlo.store import ResultStore


@dataclass(frozen=True)
class CampaignSummary:
    out_dir: str
    flown_runs: int  #: runs flown by this call (the rest were done before a resume)
    flight_s: float  #: wall time inside simulate, summed over chunks (all workers), s
    chunk_s: float  #: wall time of the chunks, summed (all workers), s
    repaired: tuple[str, ...] = ()  #: damaged chunks found on resume and flown again (one line each)

    @property
    def runs(self) -> pd.DataFrame:
        """The consolidated table, read from runs.parquet when asked for (a campaign of any
        size finishes without holding it: ``montecarlo.consolidate``)."""
        from montecarlo.store import read_runs

        return read_runs(self.out_dir)


def resolve_workers(workers: int | None) -> int:
    """The worker count: ``None`` -> the number of CPUs; else a positive integer (InputError
    naming ``workers``). The CLI calls it before loading the campaign (no heavy work first)."""
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError("workers", f"must be a positive integer, got {workers!r}")
    return workers


def plan_chunks(run_ids: list[int], chunk_size: int) -> list[list[int]]:
    """Consecutive groups of ``chunk_size`` of the (sorted) runs still to fly."""
    ids = sorted(run_ids)
    return [ids[i : i + chunk_size] for i in range(0, len(ids), chunk_size)]


class _Abort(Exception):
    """Raised by the test hook ``abort_after_chunks`` (simulates a kill between chunks)."""


def run_campaign(
    campaign,
    out_dir: str | os.PathLike,
    *,
    workers: int | None = None,
    executor: str = "process",
    scheduler: str | None = None,
    resume: bool = False,
    backend=None,
    progress: bool = True,
    abort_after_chunks: int | None = None,
) -> CampaignSummary:
    """Fly every (draw, model) of ``campaign`` not yet stored in ``out_dir``; return the table.

    ``workers``: processes (default: the number of CPUs, as ``delta-sim campaign``; 1 flies in
    this process). ``executor``: "process" (a local pool) or "dask" (``scheduler``: the address
    of an existing cluster). ``resume``: finish the campaign already in ``out_dir``.

    ``abort_after_chunks`` (tests only) stops with :class:`_Abort` after that many chunks
    were stored, leaving the directory as a kill between chunks would.

    Ctrl-C (``KeyboardInterrupt``) and what the executor cannot survive end in
    :class:`~montecarlo.executors.CampaignInterrupted` with one line saying what happened
    and how much is stored; ``resume=True`` finishes the campaign.
    """
    workers = resolve_workers(workers)
    stores: list[ResultStore] = []  # the store, once open (for the interruption message)
    try:
        if backend is None and executor == "process" and workers > 1:
            # a cold cache: compile once here (on both cores) rather than in every worker
            from delta_sim.sim import compile_flight

            def announce():
                print("compiling the flight kernels (first run; cached for later runs) ...", file=sys.stderr)

            compile_flight(on_cold=announce if progress else None)
        pool = open_executor(executor, workers, scheduler)  # a bad scheduler fails before writing
        try:
            return _run(campaign, out_dir, pool, resume, backend, progress, abort_after_chunks, stores)
        finally:
            pool.close()
    except (KeyboardInterrupt, CampaignInterrupted) as exc:
        what = str(exc) if isinstance(exc, CampaignInterrupted) else "interrupted (Ctrl-C)"
        status = getattr(exc, "exit_status", 130)
        n = len(stores[0].done_run_ids()) if stores else 0
        raise CampaignInterrupted(
            f"{what}; {n} of {campaign.spec.max_draws} draws are stored in {out_dir}: "
            "run the campaign again with --resume to finish it",
            exit_status=status,
        ) from None


def _staged(campaign, store, pool, todo, backend, progress):
    """The chunk results of ``todo``, flown one stopping segment at a time
    (:mod:`montecarlo.stopping`): after each segment's results were yielded (and stored by
    the caller) the rule is judged at its checkpoint; a stop is recorded in the manifest."""
    tally = stopping.Tally(campaign) if campaign.spec.stop is not None else None
    if tally is not None:  # rows stored before a resume count at the checkpoints (their columns only)
        for f in (f for c in store.manifest["chunks"].values() for f in c["files"] if f.startswith("parts/")):
            tally.add(read_part(store.root / f, select=tally.columns))
    for n, ids in stopping.segments(campaign.spec, todo):
        chunks = plan_chunks(ids, campaign.spec.chunk_size)
        for result in pool.run(campaign, chunks, backend) if chunks else ():
            if tally is not None:
                tally.add(result.rows)
            yield result
        decision = tally.decide(n) if tally is not None else None
        if decision is not None and decision.stop:
            store.manifest["stopped"] = decision.as_dict()
            store._save_manifest()
            if progress and n < campaign.spec.max_draws:
                print(f"\nstopped after {n} draws: {decision.reason}", file=sys.stderr)
            return


def _run(campaign, out_dir, pool, resume, backend, progress, abort_after_chunks, stores) -> CampaignSummary:
    store = ResultStore.open(out_dir, campaign, resume=resume)
    stores.append(store)
    try:
        return _fly_chunks(store, campaign, out_dir, pool, backend, progress, abort_after_chunks)
    finally:
        store.close()


def _fly_chunks(store, campaign, out_dir, pool, backend, progress, abort_after_chunks) -> CampaignSummary:
    for line in store.repaired:
        print(f"campaign: {line}", file=sys.stderr)
    done = store.done_run_ids()
    todo = [r for r in range(campaign.spec.max_draws) if r not in done]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=campaign.spec.max_draws, initial=len(done), unit="run", desc=campaign.spec.name,
                   dynamic_ncols=True)
        bar.set_postfix(flags=store.flag_count())
    flight_s = chunk_s = 0.0
    flown = 0
    try:
        for i, result in enumerate(_staged(campaign, store, pool, todo, backend, progress)):
            store.write_chunk(result, len(flagged_run_ids(result.rows)))
            flight_s += result.flight_s
            chunk_s += result.total_s
            flown += len(result.run_ids)
            if bar is not None:
                bar.update(len(result.run_ids))
                bar.set_postfix(flags=store.flag_count())
            if abort_after_chunks is not None and i + 1 >= abort_after_chunks:
                raise _Abort(f"aborted after {i + 1} chunks (test hook)")
    finally:
        if bar is not None:
            bar.close()
    pool.release()  # the workers exit while the table is consolidated
    store.consolidate(campaign)
    return CampaignSummary(str(out_dir), flown, flight_s, chunk_s, tuple(store.repaired))
