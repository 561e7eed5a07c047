"""Running a study's independent pieces on several cores, or on a Dask cluster.

Every study that runs a grid hands its pieces to :func:`run_map`: a module-level function and
the argument tuples of its calls. The results come back in the order of the items, whatever
order the workers finish in, and each piece builds its own envs and policies from its
arguments, so a grid gives the same results (byte for byte in the studies' files) with one
job, with several, or on a cluster.

- ``jobs=1``: a plain loop in this process;
- ``jobs=N``: ``N`` worker processes on this machine (joblib's ``loky`` backend);
- ``scheduler="tcp://host:8786"``: the workers of a running Dask cluster (joblib's ``dask``
  backend through a ``distributed.Client``; the ``cluster`` extra). Every worker needs the
  project installed, and the user's own policy modules importable.

Worker processes share the cores: each one's 3D vector envs default to its share of threads
(``SPHEREROLL_THREADS``; one per worker on a cluster, which runs a worker per core).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterable, Sequence
from typing import Any

__all__ = ["add_arguments", "check_jobs", "default_jobs", "run_map"]


def default_jobs() -> int:
    """All the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def check_jobs(jobs) -> int:
    """``jobs`` as a number of worker processes (None: :func:`default_jobs`), else ValueError."""
    if jobs is None:
        return default_jobs()
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    return jobs


def add_arguments(parser) -> None:
    """The ``--jobs`` and ``--scheduler`` options of a study's command line."""
    parser.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="worker processes (default: every core; 1: this process only)",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask cluster whose scheduler is at ADDRESS (tcp://host:8786)",
    )


def _call(function: Callable, args: Sequence, path: Sequence[str], threads: int) -> Any:
    """One piece in a worker: the caller's import path first (its own policy modules), and
    the worker's share of the cores for the 3D vector env's default thread count."""
    for entry in reversed(path):
        if entry not in sys.path:
            sys.path.insert(0, entry)
    os.environ["SPHEREROLL_THREADS"] = str(threads)
    return function(*args)


def run_map(
    function: Callable,
    items: Iterable[Sequence],
    jobs: int | None = 1,
    scheduler: str | None = None,
    progress: bool = False,
    desc: str | None = None,
) -> list:
    """``[function(*args) for args in items]``, on ``jobs`` processes or a Dask cluster.

    Parameters
    ----------
    function : callable
        A module-level function (it is pickled by reference).
    items : iterable of tuples
        The arguments of each call; they and the results must pickle.
    jobs : int or None
        Worker processes on this machine (None: every core); 1 runs in this process.
    scheduler : str, optional
        The address of a Dask scheduler (``tcp://host:8786``); ``jobs`` is then ignored.
    progress : bool
        One progress bar (tqdm) over all the items.
    desc : str, optional
        The progress bar's label.

    Returns
    -------
    list
        The results, in the order of ``items``.
    """
    items = [tuple(args) for args in items]
    jobs = check_jobs(jobs)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(items), desc=desc)

    def collect(results) -> list:
        out = []
        for result in results:
            out.append(result)
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        return out

    if scheduler is None and (jobs == 1 or len(items) <= 1):
        return collect(function(*args) for args in items)

    import joblib

    path = [p for p in sys.path if p]
    if scheduler is None:
        workers = min(jobs, len(items))
        share = max(1, default_jobs() // workers)
        calls = (joblib.delayed(_call)(function, args, path, share) for args in items)
        parallel = joblib.Parallel(n_jobs=workers, return_as="generator")
        return collect(parallel(calls))
    calls = (joblib.delayed(_call)(function, args, path, 1) for args in items)
    try:
        from distributed import Client
    except ImportError as exc:
        raise ValueError(
            "scheduler needs dask.distributed: pip install 'sphereroll[cluster]'"
        ) from exc
    with Client(scheduler) as client, joblib.parallel_config(backend="dask"):
        client.wait_for_workers(1, timeout=60)
        return collect(joblib.Parallel(return_as="generator")(calls))
