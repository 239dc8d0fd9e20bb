"""Runs independent tasks in parallel, and derives their seeds: the one pool of the package.

Campaigns (chains), loop-transmission sweeps (frequencies) and identification studies (runs)
all go through :func:`run_parallel`; every per-task seed comes from :func:`derive_seed`, a
function of the base seed and the task's index only, so that results are bitwise the same for
any number of workers and in any order of completion.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import numpy as np

from niasa._args import integer
from niasa.errors import ParameterError

__all__ = [
    "derive_seed",
    "generator",
    "numpy_seed",
    "progress_bar",
    "run_parallel",
    "worker_count",
]

T = TypeVar("T")
Item = TypeVar("Item")


def derive_seed(seed: int, *path: int) -> int:
    """The 64-bit seed of task ``path`` (e.g. a run index) under base ``seed``:
    ``SeedSequence([seed, *path])``'s first state word."""
    return int(np.random.SeedSequence([seed, *path]).generate_state(1, np.uint64)[0])


def numpy_seed(value: Any, limit: int) -> int | None:
    """The base seed [0, ``limit``) a numpy ``SeedSequence`` (its first 64-bit state word, the
    sequence unchanged) or ``Generator`` (one draw, which advances it) stands for; ``None``
    for anything else."""
    if isinstance(value, np.random.SeedSequence):
        return int(value.generate_state(1, np.uint64)[0])
    if isinstance(value, np.random.Generator):
        return int(value.integers(limit, dtype=np.uint64))
    return None


def generator(seed: int, *path: int) -> np.random.Generator:
    """The random generator of stream ``path`` under base ``seed``:
    ``default_rng(SeedSequence([seed, *path]))``."""
    return np.random.default_rng(np.random.SeedSequence([seed, *path]))


def progress_bar(**kwargs: Any) -> Any:
    """A tqdm bar: the notebook widget where ipywidgets is installed, the text bar otherwise
    (``tqdm.auto`` would warn "IProgress not found" in a notebook without ipywidgets)."""
    import importlib.util

    if importlib.util.find_spec("ipywidgets") is not None:
        from tqdm.auto import tqdm
    else:
        from tqdm.std import tqdm
    return tqdm(**kwargs)


THREAD_LIMIT = 256
"""Most threads a default pool starts, whatever ``workers`` asks for (more than the cores only
costs memory: every task is CPU-bound)."""


def worker_count(workers: Any) -> int:
    """``workers`` threads (default: every core), an integer >= 1."""
    n = (os.cpu_count() or 1) if workers is None else workers
    return integer("workers", n, 1)


def _executor(executor: Any, workers: Any, tasks: int) -> tuple[cf.Executor | None, bool]:
    """The executor to use (None: run in this thread) and whether this call owns it; a pool
    of its own has min(``workers``, ``tasks``, :data:`THREAD_LIMIT`) threads."""
    if executor is None:
        n = min(worker_count(workers), tasks, THREAD_LIMIT)
        if n <= 1:
            return None, False
        return cf.ThreadPoolExecutor(max_workers=n, thread_name_prefix="niasa"), True
    if hasattr(executor, "get_executor") and not isinstance(executor, cf.Executor):
        return executor.get_executor(), False  # a dask.distributed Client
    if isinstance(executor, cf.Executor):
        return executor, False
    raise ParameterError(
        f"invalid executor = {executor!r}: must be a concurrent.futures.Executor or a "
        "dask.distributed Client",
        "executor",
    )


def run_parallel(
    fn: Callable[[Item], T],
    items: Sequence[Item],
    *,
    workers: int | None = None,
    executor: Any = None,
    progress: bool | None = False,
    desc: str = "",
    unit: str = "run",
    size: Callable[[Item], int] | None = None,
    total: int | None = None,
    on_result: Callable[[Item, T], None] | None = None,
) -> list[T]:
    """``[fn(item) for item in items]``, computed in parallel, in the order of ``items``.

    Parameters
    ----------
    fn : callable
        The task; with a process-based ``executor`` it and the items must pickle.
    items : sequence
        One task each, submitted in this order (put the longest first).
    workers : int, optional
        Threads of the default pool (default: every core); 1 runs in the calling thread.
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        Where to run instead of the default pool (not shut down here).
    progress : bool or None, default False
        A tqdm progress bar; None: only on an interactive terminal.
    desc, unit : str
        The bar's label and unit.
    size : callable, optional
        How many units an item counts for on the bar (default 1).
    total : int, optional
        The bar's total, when it counts units done earlier too (default: the items' sizes).
    on_result : callable, optional
        Called with ``(item, result)`` in the calling thread as each task completes.

    Notes
    -----
    On an exception or Ctrl-C, the tasks not yet started are cancelled and the call returns
    at once (tasks in flight finish on their own threads); the exception propagates.
    """
    weight = size or (lambda _: 1)
    todo = sum(weight(it) for it in items)
    pool, owned = _executor(executor, workers, len(items))
    out: list[Any] = [None] * len(items)
    bar = progress_bar(
        total=todo if total is None else total,
        initial=0 if total is None else total - todo,
        desc=desc,
        unit=unit,
        disable=None if progress is None else not progress,
    )
    try:
        if pool is None:
            for j, it in enumerate(items):
                out[j] = fn(it)
                if on_result is not None:
                    on_result(it, out[j])
                bar.update(weight(it))
            return out
        futures: dict[cf.Future[T], int] = {}
        try:
            try:
                for j, it in enumerate(items):
                    futures[pool.submit(fn, it)] = j
            except RuntimeError as e:  # "can't start new thread": the system's thread limit
                if "thread" not in str(e):
                    raise
                raise MemoryError(
                    f"cannot start the worker threads ({e}); give fewer workers"
                ) from None
            for fut in cf.as_completed(futures):
                j = futures[fut]
                out[j] = fut.result()
                if on_result is not None:
                    on_result(items[j], out[j])
                bar.update(weight(items[j]))
        except BaseException:
            for fut in futures:
                fut.cancel()
            if owned:
                pool.shutdown(wait=False, cancel_futures=True)
            raise
        if owned:
            pool.shutdown(wait=True)
        return out
    finally:
        bar.close()
