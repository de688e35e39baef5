"""Where a sweep's tasks run: a local process pool (workers forked from a fork server that has the run
machinery imported), or a Dask cluster.

Worker lifetime: pool workers ignore SIGINT (a terminal sends it to the whole process group:
the parent decides what to do), and end when the sweep's process does: a thread in each waits
for it (a pidfd on Linux, polling elsewhere), and on Linux the kernel SIGKILLs a worker whose
own parent (the fork server) exits (``PR_SET_PDEATHSIG``), so that not even a SIGKILLed
sweep leaves workers behind. When the sweep is interrupted or fails, the pool's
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
import multiprocessing.forkserver
import os
import select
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
    """Initializer of a pool worker of the process ``parent`` (the sweep's): it ends with it.

    Its own parent is ``parent`` (spawned) or the fork server (forked, which lives while any
    worker does): a thread waits for ``parent`` to end and ends the worker then, and on Linux
    the kernel also SIGKILLs it when its own parent exits.
    """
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
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="parent-watch").start()
    if not _alive(parent):  # it died before the watch began
        os._exit(1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - another user's process has the pid now
        return False
    return True


def _watch_parent(parent: int, period: float = 0.2) -> None:
    """End this process when ``parent`` ends: at once where a pidfd can wait for it (Linux
    5.3+), else within ``period`` seconds."""
    try:
        fd = os.pidfd_open(parent)
    except (AttributeError, OSError):  # pragma: no cover - not Linux, or an old kernel
        fd = None
    if fd is not None:
        select.select([fd], [], [])  # readable once the process has ended
    else:  # pragma: no cover
        while _alive(parent):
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


PRELOAD = ("ailc_mj.sweep.task", "ailc_mj.sweep.metrics", "ailc_mj.experiment", "ailc_mj.loop.drivers")
"""What a worker imports to run a task (numpy, scipy, MuJoCo and the run machinery: ~0.45 s)."""


def _context() -> multiprocessing.context.BaseContext:
    """Where POSIX has it, the fork server: it imports :data:`PRELOAD` once and each worker is
    forked from it, ready at once, instead of importing it all again (on 2 cores the second
    worker's imports took ~0.45 s of the CPU the sweep runs on). Else fresh spawned processes.

    The fork server is one per process, started with the first pool: its environment, and so
    its workers', is the one :func:`worker_env` gives then.
    """
    if "forkserver" not in multiprocessing.get_all_start_methods():  # pragma: no cover - Windows
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(list(PRELOAD))
    return ctx


def stop_fork_server() -> None:
    """Stop this process's fork server if it runs, and wait for it (a command about to exit:
    then its CPU time and its workers' count among this process's children's, as a spawned
    pool's did). The next pool starts a new one."""
    server = getattr(multiprocessing.forkserver, "_forkserver", None)
    stop = getattr(server, "_stop", None)  # CPython's own (its tests use it)
    if callable(stop):
        try:
            stop()
        except OSError:  # pragma: no cover - it is gone already
            pass


@contextmanager
def local_pool(workers: int) -> Iterator[concurrent.futures.Executor]:
    """A process pool of ``workers`` processes with single-threaded BLAS and no OpenGL for
    MuJoCo (:data:`WORKER_ENV`), forked from a fork server that has imported the run
    machinery (:func:`_context`).

    The workers end with this process (:func:`worker_init`); on an exception leaving the
    block (an interrupt included) they are terminated, not awaited.
    """
    with worker_env():
        pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=workers, mp_context=_context(), initializer=worker_init, initargs=(os.getpid(),)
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
    "PRELOAD",
    "SINGLE_THREAD_ENV",
    "WORKER_ENV",
    "SweepWorkerError",
    "dask_executor",
    "local_pool",
    "stop_fork_server",
    "worker_env",
    "worker_init",
]
