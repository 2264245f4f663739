"""The worker plugin that makes a campaign's own Dask workers die with the campaign.

A ``LocalCluster`` (``--executor dask`` without ``--scheduler``) runs its nannies inside the
campaign process, and each nanny spawns one worker process: the campaign process is every
worker's parent. Dask ends a worker whose parent is gone through a pipe a watchdog thread
reads, which needs the GIL, and a worker flying a batch holds the GIL for the whole compiled
call (seconds to minutes). This plugin adds what the process pool's workers have
(:func:`montecarlo.parent_watch.die_with_parent`): ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` on
Linux, so the kernel kills the worker the moment the campaign process dies (SIGKILL
included) whatever it is doing, and a watchdog on the parent's pid elsewhere. It is
registered on the campaign's own cluster only (``Client.register_plugin``, the public API;
nothing of Dask is patched), so it reaches every worker, including those a nanny starts
again after a worker died. The workers of an external cluster (``--scheduler``) are not
the campaign's and are left alone. The plugin also makes the workers ignore Ctrl-C and
keeps their Dask warnings out of the campaign's stderr (:meth:`DieWithCampaign.setup`).

Kept apart from :mod:`montecarlo.executors` because it imports ``distributed`` at the top
(a plugin class must be importable by name in the workers).
"""

from __future__ import annotations

import logging
import signal
import threading

from distributed.diagnostics.plugin import WorkerPlugin

from montecarlo.parent_watch import die_with_parent


def _drop_heartbeat_failures(record: logging.LogRecord) -> bool:
    """A :mod:`logging` filter: False for a worker's "Failed to communicate with scheduler
    during heartbeat" (the campaign's own scheduler closing), True for everything else."""
    return not str(record.msg).startswith("Failed to communicate with scheduler during heartbeat")


class DieWithCampaign(WorkerPlugin):
    """Exit this worker when the process ``campaign_pid`` (its parent) dies; leave Ctrl-C
    and the reporting of lost work to the campaign process."""

    name = "delta-sim-die-with-campaign"

    def __init__(self, campaign_pid: int):
        self.campaign_pid = int(campaign_pid)

    def setup(self, worker) -> None:
        die_with_parent(self.campaign_pid)
        # As the pool's workers: Ctrl-C reaches the whole process group, and the campaign
        # process decides (it closes the cluster and prints one line); a worker left to
        # itself would print a KeyboardInterrupt traceback into the campaign's stderr. Only
        # the main thread may set a handler (the worker's event loop runs there).
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        # The campaign reports lost and cancelled chunks itself, in one line; this worker
        # process is the campaign's own, so its Dask warnings (tasks cancelled while the
        # campaign stops) stay out of the campaign's stderr.
        logging.getLogger("distributed").setLevel(logging.ERROR)
        # and the one error a worker logs when the campaign closes the scheduler (which lives
        # in the campaign process) between two of its heartbeats: a traceback of ~30 lines
        # after the campaign's own one-line report (seen in ~1 of 20 SIGTERMs under load)
        logging.getLogger("distributed.worker").addFilter(_drop_heartbeat_failures)
