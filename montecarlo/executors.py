"""Where chunks run: in this process, a process pool, or a Dask cluster.

Every executor takes a list of chunks (lists of run ids) and yields
:class:`~montecarlo.runner.ChunkResult` as they complete, in any order; results never
depend on where or in what order a chunk ran (see :mod:`montecarlo.runner`).

* ``serial``  in this process (what ``workers=1`` with the process executor uses);
* ``process`` a pool of ``workers`` processes (:class:`WorkerPool`, ``spawn`` start method:
  no state inherited from the parent's threads), one chunk at a time per worker;
* ``dask``    ``dask.distributed``: a ``LocalCluster`` (``processes=True``,
  ``n_workers=workers``, ``threads_per_worker=1``, dashboard off) when no scheduler address
  is given, else the cluster at that address. Workers of an existing cluster must be able
  to import ``delta_sim`` and ``montecarlo`` (same installation).

Faults. A pool worker that dies (the out-of-memory killer's SIGKILL, a crash) costs only
its chunk: the pool knows which chunk each worker holds, starts a fresh worker and flies
the chunk again. A chunk that killed its worker ``MAX_ATTEMPTS`` times is flown run by run
(so that one poisonous run does not take its chunk-mates with it), and a run that kills its
worker ``MAX_ATTEMPTS`` times alone is recorded as failed rows (status ``worker_lost``,
:func:`montecarlo.runner.lost_chunk`); the campaign goes on. Dask re-runs the task of a
lost worker itself (``distributed.scheduler.allowed-failures``); a task it gives up on
(``KilledWorker``) becomes failed rows too. What the campaign cannot survive (a lost
scheduler, no Dask worker left) raises :class:`CampaignInterrupted` with one line.
Pool workers die with the campaign process (:mod:`montecarlo.parent_watch`: ``PR_SET_PDEATHSIG`` on Linux, and a watchdog
thread polling the parent's pid everywhere), and ignore SIGINT (the parent handles Ctrl-C);
so do the worker processes of the campaign's own Dask ``LocalCluster``
(:class:`montecarlo.dask_plugin.DieWithCampaign`, a worker plugin).
"""

from __future__ import annotations

import collections
import multiprocessing
import os
import signal
import sys
import time
import traceback
import warnings
from multiprocessing.connection import wait
from typing import Iterator

from delta_sim.errors import InputError
from montecarlo.parent_watch import die_with_parent
from montecarlo.runner import ChunkResult, lost_chunk, run_chunk

EXECUTORS = ("process", "dask")
MAX_ATTEMPTS = 2  #: worker deaths a chunk (then each of its runs alone) may cause before it is given up


class CampaignInterrupted(Exception):
    """The campaign stopped before its end for a reason outside it (Ctrl-C, SIGTERM, a lost
    Dask scheduler or its last worker). Everything stored so far is kept; ``--resume``
    finishes the campaign. The message is one line saying what happened; ``exit_status`` is
    the command line's (130 Ctrl-C, 143 SIGTERM, 1 otherwise)."""

    def __init__(self, message: str, exit_status: int = 1):
        super().__init__(message)
        self.exit_status = exit_status


class ChunkError(RuntimeError):
    """A chunk raised an exception in a worker (a bug: flight failures are rows, not errors);
    the message holds the worker's traceback."""


def run_serial(campaign, chunks: list[list[int]], backend=None) -> Iterator[ChunkResult]:
    for ids in chunks:
        yield run_chunk(campaign, ids, backend)


# ---------------------------------------------------------------------------- pool workers
def _worker_main(conn, parent_pid: int) -> None:
    """A pool worker: receives ``(campaign, backend)`` once, then run-id lists; answers each
    with ``("ok", ChunkResult)`` or ``("error", traceback text)``; ``None`` ends it."""
    die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group: the parent decides
    campaign, backend = conn.recv()
    conn.send(("ready", None))
    while True:
        try:
            ids = conn.recv()
        except EOFError:
            return
        if ids is None:
            return
        try:
            conn.send(("ok", run_chunk(campaign, ids, backend)))
        except Exception:  # noqa: BLE001 - reported to the parent with its traceback
            conn.send(("error", traceback.format_exc()))


def _death(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        hint = " (the out-of-memory killer sends it)" if -exitcode == signal.SIGKILL else ""
        return f"killed by {name}{hint}"
    return f"exited with status {exitcode}"


class WorkerPool:
    """``workers`` spawned processes, one chunk at a time each, replaced when they die.

    Chunks are handed out in order; results are yielded as they complete, a worker being
    sent its next chunk as its result arrives (before the caller stores it). A chunk's
    attempts are counted per worker death (see the module docstring for what happens
    after ``MAX_ATTEMPTS``): a worker that dies right after sending a result is charged to
    the chunk it was sent next, which is flown again on a fresh worker. The results never
    depend on which worker flew a chunk.
    """

    def __init__(self, workers: int):
        self.workers = workers
        self.ctx = multiprocessing.get_context("spawn")
        self.procs: dict = {}  # conn -> (process, run ids or None)
        self.ready: dict = {}  # conn -> whether the worker has loaded the campaign
        self.start_failures = 0  # workers in a row that died before they were ready
        self.loaded = None  # (campaign, backend) the workers were started with
        self.leaving: list = []  # (process, conn) of released workers, not yet reaped

    #: workers in a row that may die before they are ready (a broken environment, not a chunk)
    MAX_START_FAILURES = 3

    def _start(self, campaign, backend):
        parent, child = self.ctx.Pipe(duplex=True)
        proc = self.ctx.Process(target=_worker_main, args=(child, os.getpid()), daemon=True,
                                name="delta-sim-campaign-worker")
        proc.start()
        child.close()
        parent.send((campaign, backend))
        self.procs[parent] = [proc, None]
        self.ready[parent] = False
        return parent

    def run(self, campaign, chunks, backend=None) -> Iterator[ChunkResult]:
        """Yield the chunks' results as they complete. The workers stay up after a run that
        completed (a campaign with a stopping rule runs once per segment: restarting them
        cost ~2 s each time) unless the next run is another campaign's; an interrupted
        run (an exception, or the caller closing this generator) stops them."""
        if self.procs and (self.loaded[0] is not campaign or self.loaded[1] is not backend):
            self.close()  # the workers hold another campaign
        self.loaded = (campaign, backend)
        queue = collections.deque((list(ids), 0, True) for ids in chunks)  # ids, deaths, whole chunk
        busy = {}  # conn -> (ids, deaths, whole)
        completed = False
        try:
            while queue or busy:
                self._hand_out(queue, busy, campaign, backend)
                sentinels = {self.procs[c][0].sentinel: c for c in busy}
                for ready in wait(list(busy) + list(sentinels)):
                    conn = sentinels.get(ready, ready)
                    if conn not in busy:
                        continue  # its pipe and its sentinel were both ready
                    msg = None
                    try:
                        while conn.poll():
                            msg = conn.recv()
                            if msg[0] != "ready":
                                break
                            self.ready[conn], self.start_failures, msg = True, 0, None
                    except (EOFError, OSError):
                        msg = None
                    if msg is None:
                        if self.procs[conn][0].is_alive() and ready is conn:
                            continue  # spurious wake-up
                        yield from self._lost(conn, busy.pop(conn), queue, campaign)
                        continue
                    busy.pop(conn)
                    self.procs[conn][1] = None
                    kind, payload = msg
                    if kind == "error":
                        raise ChunkError(f"a chunk failed in a worker process:\n{payload}")
                    # the next chunk goes out before the caller stores this one: the worker
                    # flies while the parent writes (storing a chunk took ~5 % of its flight
                    # time). Only to a worker that is up: starting one can fail, and this
                    # result must reach the caller first (replacements start at the loop's top)
                    self._hand_out(queue, busy, campaign, backend, start=False)
                    yield payload
            completed = True
        finally:
            if not completed:
                self.close()

    def _hand_out(self, queue, busy, campaign, backend, start: bool = True) -> None:
        """Send queued chunks to idle workers (and, with ``start``, start workers up to
        ``workers``)."""
        while queue and len(busy) < self.workers:
            idle = [c for c, (_, held) in self.procs.items() if held is None]
            if not idle and not start:
                return
            conn = idle[0] if idle else self._start(campaign, backend)
            task = queue.popleft()
            try:
                conn.send(task[0])
            except OSError:  # died while idle: replace it, keep the task
                self._drop(conn)
                queue.appendleft(task)
                continue
            self.procs[conn][1] = task[0]
            busy[conn] = task

    def _lost(self, conn, task, queue, campaign) -> Iterator[ChunkResult]:
        ids, deaths, whole = task
        proc = self.procs[conn][0]
        proc.join(5)
        how = _death(proc.exitcode)
        was_ready = self.ready.get(conn, False)
        self._drop(conn)
        if not was_ready:  # died while starting: the environment's fault, not the chunk's
            self.start_failures += 1
            if self.start_failures >= self.MAX_START_FAILURES:
                raise CampaignInterrupted(
                    f"{self.start_failures} worker processes in a row died while starting ({how}): "
                    "check that `python -c 'import montecarlo'` works here and that the calling "
                    "script guards its main code with `if __name__ == \"__main__\":`"
                )
            queue.appendleft(task)
            return
        deaths += 1
        span = f"runs {ids[0]}-{ids[-1]}" if len(ids) > 1 else f"run {ids[0]}"
        print(f"campaign: the worker flying {span} died ({how}); ", end="", file=sys.stderr)
        if deaths < MAX_ATTEMPTS:
            print("flying them again on a fresh worker", file=sys.stderr)
            queue.append((ids, deaths, whole))
        elif whole and len(ids) > 1:
            print(f"{MAX_ATTEMPTS} deaths: flying them one by one", file=sys.stderr)
            queue.extend(([r], 0, False) for r in ids)
        else:
            print(f"{MAX_ATTEMPTS} deaths: recorded as failed (status worker_lost)", file=sys.stderr)
            yield lost_chunk(campaign, ids, f"the worker process flying this run died {deaths} times "
                             f"(last: {how}); delta-sim campaign --resume tries again")

    def _drop(self, conn) -> None:
        proc, _ = self.procs.pop(conn)
        self.ready.pop(conn, None)
        conn.close()
        if proc.is_alive():
            proc.kill()
        proc.join(5)

    def release(self) -> None:
        """Ask the idle workers to exit, without waiting for them (the campaign consolidates
        its table meanwhile; :meth:`close` reaps them). A later :meth:`run` starts new ones."""
        for conn, (proc, held) in list(self.procs.items()):
            if held is None:
                try:
                    conn.send(None)
                except OSError:
                    pass
                del self.procs[conn]
                self.ready.pop(conn, None)
                self.leaving.append((proc, conn))

    def close(self) -> None:
        """Stop every worker: idle ones are asked to exit (:meth:`release`) and reaped, busy
        ones (an interruption) killed."""
        self.release()
        for conn, (proc, _) in self.procs.items():  # still busy: an interruption
            proc.kill()
            proc.join(5)
            conn.close()
        deadline = time.monotonic() + 5.0
        for proc, conn in self.leaving:  # asked to exit: given until the deadline
            proc.join(max(deadline - time.monotonic(), 0.0))
            if proc.is_alive():
                proc.kill()
                proc.join(5)
            conn.close()
        self.procs.clear()
        self.ready.clear()
        self.leaving.clear()


def _identity(x):
    return x


class DaskExecutor:
    """A connection to a Dask cluster (made at construction, so that a bad address is
    reported before any result is written); ``run`` yields chunk results."""

    def __init__(self, workers: int, scheduler: str | None = None):
        from dask.distributed import Client, LocalCluster

        self.cluster = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError, ValueError) as exc:  # ValueError: a malformed address
                raise InputError("scheduler", f"cannot reach a Dask scheduler at {scheduler!r}: {exc}") from None
        else:
            from montecarlo.dask_plugin import DieWithCampaign

            with warnings.catch_warnings():
                # with the dashboard off the scheduler still serves HTTP (health checks) and
                # warns when another cluster holds its default port: noise for a campaign
                warnings.filterwarnings("ignore", message="Port .* is already in use", category=UserWarning)
                self.cluster = LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                )
            self.client = Client(self.cluster)
            # the cluster's worker processes are children of this one: they die with it
            self.client.register_plugin(DieWithCampaign(os.getpid()))

    #: seconds without a single worker before the campaign gives up
    NO_WORKER_TIMEOUT_S = 30.0
    #: seconds between looks at the cluster's health while waiting for results
    POLL_S = 2.0

    def _check_health(self, no_worker_since: float | None) -> float | None:
        """Raise :class:`CampaignInterrupted` when the scheduler is gone or the cluster has had
        no worker for ``NO_WORKER_TIMEOUT_S``; return since when it has had none (or None)."""
        if self.client.status not in ("running", "connecting"):
            raise CampaignInterrupted(f"lost the Dask scheduler (client {self.client.status})")
        if self.client.scheduler_info().get("workers"):
            return None
        no_worker_since = no_worker_since or time.monotonic()
        if time.monotonic() - no_worker_since > self.NO_WORKER_TIMEOUT_S:
            raise CampaignInterrupted(f"the Dask cluster has had no worker for {self.NO_WORKER_TIMEOUT_S:.0f} s")
        return no_worker_since

    def _result(self, fut, no_worker_since: float | None):
        """``fut.result()``, looking at the cluster's health every ``POLL_S``: a task that
        finished on a worker which died before its result was gathered is computed again by
        the scheduler, which needs a worker (without the timeout, the wait for it had no end
        when the last worker was gone). Returns the result and the no-worker time."""
        while True:
            try:
                return fut.result(timeout=self.POLL_S), None
            except TimeoutError:
                no_worker_since = self._check_health(no_worker_since)

    def run(self, campaign, chunks, backend=None) -> Iterator[ChunkResult]:
        from dask.distributed import KilledWorker, wait as dask_wait

        if not chunks:
            return
        futures = {}
        try:
            # the campaign as a task (sent once), not scattered data: a lost worker's copy is
            # recomputed by the scheduler, where scattered data would be gone for good
            camp = self.client.submit(_identity, campaign, pure=False)
            futures = {self.client.submit(run_chunk, camp, ids, backend, pure=False): ids for ids in chunks}
            pending = set(futures)
            no_worker_since = None
            while pending:
                try:
                    done, pending = dask_wait(pending, timeout=self.POLL_S, return_when="FIRST_COMPLETED")
                except TimeoutError:  # nothing finished within POLL_S: look at the cluster's health
                    done = set()
                for fut in done:
                    try:
                        result, no_worker_since = self._result(fut, no_worker_since)
                        yield result
                    except KilledWorker as exc:
                        ids = futures[fut]
                        print(f"campaign: Dask gave up on runs {ids[0]}-{ids[-1]} ({exc}); recorded as failed "
                              "(status worker_lost)", file=sys.stderr)
                        yield lost_chunk(campaign, ids, f"Dask workers flying this chunk kept dying ({exc}); "
                                         "delta-sim campaign --resume tries again")
                if pending and not done:
                    no_worker_since = self._check_health(no_worker_since)
        except (OSError, TimeoutError) as exc:  # CommClosedError is an OSError
            first = str(exc).splitlines()[0] if str(exc) else ""
            raise CampaignInterrupted(f"lost the Dask scheduler ({type(exc).__name__}: {first})") from None
        except Exception as exc:  # noqa: BLE001 - a cancelled future: the scheduler went away
            if "Cancelled" in type(exc).__name__:  # CancelledError, FuturesCancelledError
                if self.client.status == "running":
                    raise CampaignInterrupted("the Dask scheduler cancelled the campaign's tasks") from None
                raise CampaignInterrupted("lost the Dask scheduler (the client lost its connection and "
                                          "cancelled the tasks)") from None
            raise
        finally:
            try:
                self.client.cancel(list(futures))
            except Exception:  # noqa: BLE001 - the scheduler may be gone
                pass

    def release(self) -> None:
        """No chunk left to fly; the cluster is closed by :meth:`close`."""

    def close(self) -> None:
        try:
            self.client.close()
        except Exception:  # noqa: BLE001 - a lost scheduler: nothing left to close
            pass
        if self.cluster is not None:
            try:
                self.cluster.close()
            except Exception:  # noqa: BLE001
                pass


class LocalExecutor:
    """In this process (``workers == 1``) or a process pool of ``workers``."""

    def __init__(self, workers: int):
        self.workers = workers
        self.pool = WorkerPool(workers) if workers > 1 else None

    def run(self, campaign, chunks, backend=None) -> Iterator[ChunkResult]:
        if self.pool is None:
            return run_serial(campaign, chunks, backend)
        return self.pool.run(campaign, chunks, backend)

    def release(self) -> None:
        """No chunk left to fly: let the workers go (see :meth:`WorkerPool.release`)."""
        if self.pool is not None:
            self.pool.release()

    def close(self) -> None:
        if self.pool is not None:
            self.pool.close()


def open_executor(executor: str = "process", workers: int = 1, scheduler: str | None = None):
    """The executor object (``run(campaign, chunks, backend)``, ``close()``)."""
    if executor == "process":
        return LocalExecutor(workers)
    if executor == "dask":
        return DaskExecutor(workers, scheduler)
    raise InputError("executor", f"must be one of {', '.join(EXECUTORS)}, got {executor!r}")
