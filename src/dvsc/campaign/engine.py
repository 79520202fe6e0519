"""Running a campaign's chunks: on Dask (``distributed``), or one after another in this process.

The engine is Dask's: by default an in-process :class:`distributed.LocalCluster`
sized to the machine (one single-threaded worker process per usable core,
:func:`local_cluster`), or an existing cluster by address (``tcp://host:port``,
:func:`connect`; it is used unchanged: nothing is started or stopped there).
The campaign's task data (:class:`~dvsc.campaign.plan.Common`) is scattered
to every worker once; each chunk is one task, :func:`dvsc.campaign.runs.run_chunk`,
which the worker runs and which writes its own region of the store. The client
keeps a bounded window of tasks in flight (twice the worker threads), so a
campaign of a million chunks holds a few futures at a time, and collects the
completions in any order (each completion calls ``on_done``, which feeds the
progress bar). A worker that dies (killed, out of memory) loses its task in
progress: the scheduler runs it again elsewhere, and the rewritten region is
identical.

``engine="local"`` runs the same tasks in this process, in order (the plain
loop the Dask results are compared with; no cluster at all).
"""

from __future__ import annotations

import itertools
import logging
import os
import secrets
import time
from dataclasses import dataclass
from typing import Any, Callable

from .._faults import checkpoint
from ..errors import DvscError, InputError
from .plan import Common
from .runs import run_chunk

__all__ = ["Progress", "local_cluster", "connect", "execute", "check_workers", "ChunkFailed"]


class ChunkFailed(DvscError):
    """A chunk's task raised (not a diverging run: a problem the simulator refuses); the message names the chunk.

    Attributes
    ----------
    args : tuple
        The message.

    Examples
    --------
    >>> str(ChunkFailed("chunk (member 0:4, ...) failed: ..."))[:5]
    'chunk'
    """


@dataclass(frozen=True)
class Progress:
    """Where a campaign stands (what the progress bar shows).

    Parameters
    ----------
    done, total : int
        Chunks completed (including those kept from an earlier run) and in all.
    runs_done, runs_total : int
    new_runs : int
        Runs computed by this run of the command (for the rate).
    elapsed : float
        Seconds since the chunks started.

    Examples
    --------
    >>> p = Progress(2, 4, 200, 400, 100, 2.0)
    >>> p.runs_per_s, p.eta
    (50.0, 4.0)
    """

    done: int
    total: int
    runs_done: int
    runs_total: int
    new_runs: int
    elapsed: float

    @property
    def runs_per_s(self) -> float:
        """Runs computed per second by this run of the command."""
        return self.new_runs / self.elapsed if self.elapsed > 0 else 0.0

    @property
    def eta(self) -> float | None:
        """Seconds left at the current rate (None before the first completion)."""
        r = self.runs_per_s
        return (self.runs_total - self.runs_done) / r if r > 0 else None


def local_cluster(workers: int | None = None, *, dashboard: bool = True) -> tuple[Any, Any]:
    """Start an in-process :class:`distributed.LocalCluster` and its client.

    Parameters
    ----------
    workers : int, optional
        Worker processes, one thread each (default: the usable cores).
    dashboard : bool
        Serve the Dask dashboard (on a free port; its link is ``client.dashboard_link``).

    Returns
    -------
    (LocalCluster, Client)
        Close both when done (``client.close(); cluster.close()``).

    Raises
    ------
    InputError
        ``workers`` not a positive integer.

    Examples
    --------
    >>> local_cluster(0)
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: --workers must be a positive integer; got 0
    """
    n = len(os.sched_getaffinity(0)) if workers is None else workers
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InputError(f"--workers must be a positive integer; got {workers!r}")
    from distributed import Client, LocalCluster  # optional dependency (the campaign extra); ~1 s to import

    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0" if dashboard else None, silence_logs=logging.ERROR)
    return cluster, Client(cluster)


def connect(scheduler: str, timeout: float = 30.0) -> Any:
    """A client of the existing Dask cluster at ``scheduler`` (``tcp://host:port``), used unchanged.

    Parameters
    ----------
    scheduler : str
    timeout : float
        Seconds to wait for the scheduler.

    Returns
    -------
    distributed.Client

    Raises
    ------
    InputError
        No scheduler answers at that address.
    """
    from distributed import Client  # optional dependency (the campaign extra)

    try:
        return Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise InputError(f"--scheduler {scheduler}: no Dask scheduler answers there ({exc})") from None


def _probe(store: str) -> dict:
    """Run on each worker: its dvsc version and whether it sees the store."""
    import dvsc

    return {"dvsc": dvsc.__version__, "store": os.path.isdir(store)}


def check_workers(client: Any, store: str) -> int:
    """The worker threads of ``client``'s cluster, after checking that every worker runs this dvsc and sees ``store``.

    Parameters
    ----------
    client : distributed.Client
    store : str

    Returns
    -------
    int

    Raises
    ------
    InputError
        No workers, another dvsc version on a worker, or a worker that does not see the store
        (with ``--scheduler``, ``--out`` must be on a file system every worker mounts at the same path).
    """
    from .. import __version__

    info = client.scheduler_info(n_workers=-1)
    if not info.get("workers"):
        client.wait_for_workers(1, timeout=60)
        info = client.scheduler_info(n_workers=-1)
    got = client.run(_probe, store)
    for w, r in got.items():
        if r["dvsc"] != __version__:
            raise InputError(f"worker {w} runs dvsc {r['dvsc']}; this client runs {__version__} (results would differ: "
                             "install the same version on every worker)")
        if not r["store"]:
            raise InputError(f"worker {w} does not see {store}: with --scheduler, --out must be on a file system "
                             "every worker mounts at the same path")
    return sum(int(w.get("nthreads", 1)) for w in info["workers"].values())


def execute(common: Common, todo: list[int], *, client: Any = None,
            on_done: Callable[[dict], None] | None = None) -> list[dict]:
    """Run the chunks ``todo`` (see the module docstring) and return their completion records.

    Parameters
    ----------
    common : Common
    todo : list of int
        Chunk ids.
    client : distributed.Client, optional
        None runs the chunks here, one after another.
    on_done : callable, optional
        Called with each completion record (in completion order).

    Returns
    -------
    list of dict
        :func:`~dvsc.campaign.runs.run_chunk`'s records.

    Raises
    ------
    ChunkFailed
        A task raised; the others are cancelled.
    """
    on_done = on_done or (lambda r: None)
    out: list[dict] = []
    if client is None:
        for cid in todo:
            r = run_chunk(common, cid)
            checkpoint("campaign.collected")
            out.append(r)
            on_done(r)
        return out
    from distributed import as_completed  # optional dependency (the campaign extra)

    threads = check_workers(client, common.store)
    shared = client.scatter(common, broadcast=True, hash=False)
    token = secrets.token_hex(4)
    pending = iter(todo)

    def submit(cid: int) -> Any:
        return client.submit(run_chunk, shared, cid, key=f"dvsc-chunk-{common.key[:8]}-{token}-{cid}", pure=False,
                             retries=0)

    first = [submit(c) for c in itertools.islice(pending, max(4, 2 * threads))]
    ac = as_completed(first)
    try:
        for fut in ac:
            try:
                r = fut.result()
            except Exception as exc:  # the task's own error: report the chunk, stop the campaign
                region = common.region(int(str(fut.key).rsplit("-", 1)[1]))
                where = ", ".join(f"{d} {s.start}:{s.stop}" for d, s in zip(common.dims, region))
                raise ChunkFailed(f"chunk ({where}) failed: {type(exc).__name__}: "
                                  f"{(str(exc).strip().splitlines() or [''])[0]}") from exc
            checkpoint("campaign.collected")
            out.append(r)
            on_done(r)
            nxt = next(pending, None)
            if nxt is not None:
                ac.add(submit(nxt))
    finally:  # stop what is still queued (a task already running finishes: its region is the same anyway)
        with ac.lock:  # the completions thread updates ac.futures
            left = list(ac.futures)
        client.cancel(left + [shared])
    return out


def wall_clock() -> float:
    """Monotonic seconds (one clock for the progress and the benchmark)."""
    return time.perf_counter()
