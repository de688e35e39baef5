"""Real processes and real signals: Ctrl-C, SIGTERM, concurrent writers, killed sweeps and workers.

Runs go through ``tests/_killable_run.py`` (``ailc_mj.cli.main`` with a pause patched in at a
known point; the production CLI has no test hooks) in a process group of their own.
Process trees are read from /proc (Linux).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ailc_mj.cli import main
from ailc_mj.io.atomic import is_temp
from ailc_mj.io.rundir import LOCK, STAGING

ROOT = Path(__file__).resolve().parents[1]
HELPER = Path(__file__).resolve().parent / "_killable_run.py"
ENV = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "CI": "true", "OPENBLAS_NUM_THREADS": "1"}

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process trees from /proc")

RUN = '[plant]\nkind = "linear"\nnoise_std = 1e-4\n[controller]\nlam = 0.5\n[trial]\nduration = 1.0\niterations = 6\n'


def _start(args: list[str], *pause: str, go: Path | None = None) -> subprocess.Popen[str]:
    cmd = [sys.executable, str(HELPER), *pause, *(["--go", str(go)] if go else []), "--", *args]
    return subprocess.Popen(
        cmd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )


def _wait_for(proc: subprocess.Popen[str], text: str, timeout: float = 120) -> None:
    assert proc.stdout is not None
    deadline = time.monotonic() + timeout
    for line in proc.stdout:
        if line.startswith(text):
            return
        assert time.monotonic() < deadline, f"no {text!r} in time"
    pytest.fail(f"the process ended before {text!r}: {proc.stderr.read() if proc.stderr else ''}")


def _finish(proc: subprocess.Popen[str], timeout: float = 120) -> tuple[int, str]:
    try:
        _, err = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode, err


def _ppid(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


def _pool_workers(pid: int, descendants: set[int]) -> list[int]:
    """The pool's workers among ``descendants`` of the sweep ``pid``: forked by its fork server
    (a child of ``pid`` running multiprocessing.forkserver), or spawned (``spawn_main``)."""
    cmd = {p: Path(f"/proc/{p}/cmdline").read_bytes() for p in descendants}
    servers = {p for p in descendants if b"multiprocessing.forkserver" in cmd[p] and _ppid(p) == pid}
    return sorted(p for p in descendants if b"spawn_main" in cmd[p] or _ppid(p) in servers)


def _leftovers(d: Path) -> list[Path]:
    return [p for p in d.rglob("*") if is_temp(p.name) or p.name in (LOCK, STAGING)]


def _children(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (from /proc; zombies count as ended)."""
    parents: dict[int, int] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parents[int(d.name)] = int(fields[1])
    out, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, pp in parents.items() if pp in frontier} - out
        out |= frontier
    return out


def _ended(pids: set[int], within: float = 3.0) -> bool:
    """True when every process of ``pids`` has ended within ``within`` seconds."""
    deadline = time.monotonic() + within
    while _alive(pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    return not _alive(pids)


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for p in pids:
        try:
            state = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.add(p)
    return alive


# --- runs ----------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signalled_run_says_one_line_leaves_no_temp_file_and_resumes(sig, code, tmp_path: Path) -> None:
    toml = tmp_path / "exp.toml"
    toml.write_text(RUN)
    out, whole = tmp_path / "killed", tmp_path / "whole"
    proc = _start(["run", "--config", str(toml), "--out", str(out), "--quiet"], "--pause-after", "2")
    _wait_for(proc, "paused after trial 2")
    os.killpg(proc.pid, sig)  # Ctrl-C reaches the whole foreground group
    rc, err = _finish(proc)
    assert rc == code
    assert err == f"ailc-mj: interrupted after trial 2; continue with: ailc-mj run --resume {out}\n"
    assert not _leftovers(out)
    assert json.loads((out / "summary.json").read_text())["status"] == "running"
    assert (out / "recording.rrd").is_file()
    assert main(["run", "--resume", str(out), "--quiet"]) == 0
    assert main(["run", "--config", str(toml), "--out", str(whole), "--quiet"]) == 0
    from test_resume import assert_same_run

    assert_same_run(out, whole)


# A process that signals itself when the import of a module starts (a meta-path hook): the
# interruption lands inside the console script's imports, at a known point, every time.
_SELF_SIGNAL = """
import os, signal, sys
class _Kill:
    def find_spec(self, name, path=None, target=None):
        if name == {module!r}:
            sys.meta_path.remove(self)
            os.kill(os.getpid(), signal.{sig})
        return None
import ailc_mj.console
assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # importing it installs nothing
sys.meta_path.insert(0, _Kill())
sys.argv = ["ailc-mj", "presets"]
sys.exit(ailc_mj.console.main())
"""


@pytest.mark.parametrize("module", ["ailc_mj.cli", "ailc_mj.config", "argparse"])
@pytest.mark.parametrize(("sig", "code"), [("SIGINT", 130), ("SIGTERM", 143)])
def test_a_signal_during_the_console_scripts_imports_is_one_line(module: str, sig: str, code: int) -> None:
    """ailc_mj.console handles Ctrl-C before ailc_mj.cli is imported: no traceback (issue 9)."""
    proc = subprocess.run(
        [sys.executable, "-c", _SELF_SIGNAL.format(module=module, sig=sig)],
        capture_output=True,
        text=True,
        env=ENV,
        timeout=120,
    )
    assert (proc.returncode, proc.stdout, proc.stderr) == (code, "", "ailc-mj: interrupted\n")


@pytest.mark.slow
def test_ctrl_c_before_trial_0_leaves_no_directory(tmp_path: Path) -> None:
    toml = tmp_path / "exp.toml"
    toml.write_text(RUN)
    out = tmp_path / "new" / "run"
    proc = _start(["run", "--config", str(toml), "--out", str(out), "--quiet"], "--pause-at-start")
    _wait_for(proc, "paused at start")
    os.killpg(proc.pid, signal.SIGINT)
    rc, err = _finish(proc)
    assert (rc, err) == (130, f"ailc-mj: interrupted before trial 0 finished; {out} left as it was\n")
    assert not (tmp_path / "new").exists()


@pytest.mark.slow
def test_two_runs_into_one_directory_the_second_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    toml = tmp_path / "exp.toml"
    toml.write_text(RUN)
    out, whole, go = tmp_path / "shared", tmp_path / "whole", tmp_path / "go"
    first = _start(["run", "--config", str(toml), "--out", str(out), "--quiet"], "--pause-after", "1", go=go)
    try:
        _wait_for(first, "paused after trial 1")
        for extra in ([], ["--force"], ["--resume"]):  # the second writer: this process
            capsys.readouterr()
            assert main(["run", "--config", str(toml), "--out", str(out), *extra]) == 2
            assert capsys.readouterr().err == (
                f"ailc-mj: error: output directory {str(out)!r} is in use by another ailc-mj process "
                f"(pid {first.pid}, ailc-mj run); wait for it to finish or choose another directory\n"
            )
    finally:
        go.write_text("")
    rc, err = _finish(first)
    assert (rc, err) == (0, "")
    assert main(["run", "--config", str(toml), "--out", str(whole), "--quiet"]) == 0
    from test_resume import assert_same_run

    assert_same_run(out, whole)


# --- sweeps ----------------------------------------------------------------------------------

SPEC = (
    'name = "tiny"\nbase = "paper-case1"\nrepetitions = 2\nseed = 7\n'
    '[set]\n"trial.duration" = 2.0\n"trial.iterations" = 2\n"plant.noise_std" = 1e-4\n'
    '[[axis]]\nkey = "controller.zeta0"\nvalues = [0.1, 5.0]\n'
    '[[axis]]\nkey = "controller.mode"\nvalues = ["ailc", "ilc"]\n'
)


def _spec(tmp_path: Path) -> Path:
    pytest.importorskip("pyarrow")
    p = tmp_path / "tiny.toml"
    p.write_text(SPEC)
    return p


def _sweep(spec: Path, out: Path, *extra: str) -> list[str]:
    return ["sweep", str(spec), "--out", str(out), "--no-figures", *extra]


@pytest.fixture(scope="module")
def whole_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The uninterrupted sweep every interrupted one is compared with."""
    d = tmp_path_factory.mktemp("whole")
    spec = _spec(d)
    assert main(_sweep(spec, d / "whole", "--workers", "2")) == 0
    return d / "whole"


def _same_sweep(a: Path, b: Path) -> None:
    from ailc_mj.sweep.store import read_tables
    from test_sweep import _same_tables

    ta, tb = read_tables(a), read_tables(b)
    assert ta[0].num_rows == 8
    _same_tables(ta[0], tb[0])
    _same_tables(ta[1], tb[1])


@pytest.mark.slow
def test_two_sweeps_into_one_directory_the_second_is_refused(
    tmp_path: Path, whole_sweep: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = _spec(tmp_path)
    out, go = tmp_path / "shared", tmp_path / "go"
    first = _start(_sweep(spec, out, "--workers", "1", "--chunk-size", "2"), "--pause-after-chunk", "1", go=go)
    try:
        _wait_for(first, "paused after chunk 1")
        capsys.readouterr()
        assert main(_sweep(spec, out, "--resume", "--workers", "1")) == 2  # the second writer: this process
        err = capsys.readouterr().err
        assert f"is in use by another ailc-mj process (pid {first.pid}, ailc-mj sweep)" in err
        assert err.count("\n") == 1
    finally:
        go.write_text("")
    rc, err = _finish(first)
    assert rc == 0, err
    _same_sweep(out, whole_sweep)


@pytest.mark.slow
def test_no_worker_outlives_a_sigkilled_sweep(tmp_path: Path) -> None:
    spec = _spec(tmp_path)
    out, go = tmp_path / "s", tmp_path / "go"
    proc = _start(_sweep(spec, out, "--workers", "2", "--chunk-size", "1"), "--pause-after-chunk", "1", go=go)
    family: set[int] = set()
    try:
        _wait_for(proc, "paused after chunk 1")
        family = _children(proc.pid)
        assert len(family) >= 3  # the pool's workers, its fork server (and multiprocessing's resource tracker)
        os.kill(proc.pid, signal.SIGKILL)  # the main process only
        proc.wait()
        time.sleep(3.0)
        assert not _alive(family), f"orphans 3 s after SIGKILL: {_alive(family)}"
    finally:
        go.write_text("")
        if proc.poll() is None:
            proc.kill()
        for p in _alive(family | _children(proc.pid)):  # what a failure left
            os.kill(p, signal.SIGKILL)


@pytest.mark.slow
def test_a_killed_worker_ends_the_sweep_in_one_line_and_it_resumes(tmp_path: Path, whole_sweep: Path) -> None:
    spec = _spec(tmp_path)
    out, go = tmp_path / "s", tmp_path / "go"
    proc = _start(_sweep(spec, out, "--workers", "2", "--chunk-size", "1"), "--pause-after-chunk", "1", go=go)
    try:
        _wait_for(proc, "paused after chunk 1")
        workers = _children(proc.pid)
        pool = _pool_workers(proc.pid, workers)
        assert len(pool) == 2
        os.kill(pool[0], signal.SIGKILL)
        time.sleep(0.5)
    finally:
        go.write_text("")
    rc, err = _finish(proc)
    assert rc == 1
    # One line. A one-frame `File "<string>", line 36` BrokenPipeError once came before it, from
    # pyGLFW's version-check child of `import mujoco` in a starting worker: the workers import
    # MuJoCo without OpenGL now (ailc_mj.sweep.executors.NO_GL_ENV), and nothing else may print.
    assert err.count("\n") == 1, err
    assert err.startswith("ailc-mj: error: a worker process died (killed, or out of memory)")
    assert "continue with --resume" in err
    assert not _leftovers(out) and _ended(workers)
    assert main(_sweep(spec, out, "--resume", "--workers", "2")) == 0
    _same_sweep(out, whole_sweep)


@pytest.mark.slow
def test_ctrl_c_ends_a_sweep_in_one_line_and_it_resumes(tmp_path: Path, whole_sweep: Path) -> None:
    spec = _spec(tmp_path)
    out = tmp_path / "s"
    proc = _start(_sweep(spec, out, "--workers", "2", "--chunk-size", "1"), "--pause-after-chunk", "2")
    _wait_for(proc, "paused after chunk 2")
    workers = _children(proc.pid)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: to every process of the group
    rc, err = _finish(proc)
    assert rc == 130
    assert err.startswith("ailc-mj: interrupted; ") and err.count("\n") == 1, err
    assert f"runs are stored in {out}: continue with: ailc-mj sweep {spec} --out {out} --resume" in err
    assert not _leftovers(out)
    assert _ended(workers)
    assert main(_sweep(spec, out, "--resume", "--workers", "2")) == 0
    _same_sweep(out, whole_sweep)
