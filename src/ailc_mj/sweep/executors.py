"""Where a sweep's tasks run: a local process pool of fresh processes, or a Dask cluster.

Worker lifetime: pool workers ignore SIGINT (a terminal sends it to the whole process group:
the parent decides what to do), and ask the kernel to SIGKILL them when their parent dies
(Linux ``PR_SET_PDEATHSIG``; a thread polling the parent's pid elsewhere), so that not even a
SIGKILLed parent leaves workers behind. When the sweep is interrupted or fails, the pool's
workers are terminated at once rather than waited for. A worker that dies (killed, out of
memory) ends the sweep with :class:`SweepWorkerError`.

Worker processes run BLAS single-threaded (``OPENBLAS_NUM_THREADS=1`` and friends, the Dask
nanny's default too): a pool already uses every core, and multi-threaded BLAS on the tiny
matrices of the identification made each run several times slower on two cores. They import
MuJoCo without an OpenGL backend (``MUJOCO_GL=disable``, :data:`NO_GL_ENV`). Either is kept
where the user set it.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

SINGLE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
NO_GL_ENV = {"MUJOCO_GL": "disable"}
"""No OpenGL backend for ``import mujoco`` (ailc_mj never renders with MuJoCo; the recording
draws the scene in rerun). With one, the import loads pyGLFW, which starts a Python subprocess
per GLFW library candidate to read its version: ~45 ms per process, and a signal that reaches
that child (Ctrl-C to the process group) made it print a one-frame ``File "<string>", line 36``
BrokenPipeError / EOFError traceback into the sweep's stderr (tests/test_kill.py)."""
WORKER_ENV = {**SINGLE_THREAD_ENV, **NO_GL_ENV}
"""Set (where not set already) for the processes a pool or a local Dask cluster starts."""
_PR_SET_PDEATHSIG = 1


class SweepWorkerError(RuntimeError):
    """A worker process died before its runs finished (the chunks stored so far are kept)."""


def worker_init(parent: int) -> None:
    """Initializer of a pool worker whose parent process is ``parent``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    # A worker whose parent closed the result pipe (the pool broke: another worker died) ends
    # quietly, as Unix tools do, instead of printing a BrokenPipeError traceback into the
    # parent's stderr beside its one-line error.
    if hasattr(signal, "SIGPIPE"):  # not on Windows
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    else:  # pragma: no cover - not Linux
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="parent-watch").start()
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def _watch_parent(parent: int, period: float = 0.5) -> None:  # pragma: no cover - not Linux
    while os.getppid() == parent:
        time.sleep(period)
    os._exit(1)


def _terminate(pool: concurrent.futures.ProcessPoolExecutor) -> None:
    """Stop ``pool`` now: cancel what has not started, terminate the workers, do not wait for them."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=5)
        if p.is_alive():  # pragma: no cover - a worker stuck in uninterruptible I/O
            p.kill()


@contextmanager
def worker_env() -> Iterator[None]:
    """``os.environ`` with :data:`WORKER_ENV` where a key is not set, for processes started in
    the block (children inherit it when they start); restored after."""
    saved = {k: os.environ.get(k) for k in WORKER_ENV}
    for k, v in WORKER_ENV.items():
        os.environ.setdefault(k, v)
    try:
        yield
    finally:
        for key, old in saved.items():
            if old is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = old


@contextmanager
def local_pool(workers: int) -> Iterator[concurrent.futures.Executor]:
    """A process pool of ``workers`` fresh (spawned) processes with single-threaded BLAS and
    no OpenGL for MuJoCo (:data:`WORKER_ENV`).

    The workers end with this process (:func:`ailc_mj.signals.worker_init`); on an
    exception leaving the block (an interrupt included) they are terminated, not awaited.
    """
    with worker_env():
        ctx = multiprocessing.get_context("spawn")
        pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=workers, mp_context=ctx, initializer=worker_init, initargs=(os.getpid(),)
        )
        try:
            yield pool
        except BaseException:
            _terminate(pool)
            raise
        pool.shutdown(wait=True)


@contextmanager
def dask_executor(address: str, workers: int) -> Iterator[concurrent.futures.Executor]:
    """A ``concurrent.futures`` executor on a Dask cluster: ``"local"`` starts a LocalCluster."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - depends on the install
        raise ValueError("--dask needs dask[distributed]: pip install 'ailc_mj[sweep]'") from None
    if address == "local":
        with (
            worker_env(),
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
            Client(cluster) as client,
        ):
            yield client.get_executor(pure=False)
    else:
        with Client(address) as client:
            yield client.get_executor(pure=False)


__all__ = [
    "NO_GL_ENV",
    "SINGLE_THREAD_ENV",
    "WORKER_ENV",
    "SweepWorkerError",
    "dask_executor",
    "local_pool",
    "worker_env",
    "worker_init",
]
