"""SIGINT, SIGTERM and SIGKILL during a command: one line, the usual exit status, the old
output intact and no temporary file left (a SIGKILL's is removed by the next write)."""

import os
import pathlib
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from tactile import cli
from tactile.cli import main
from tactile.fileio import temporary_name, write_text

#: Left out of the fast loop (``pytest -m "not slow"``); in the default run.
pytestmark = pytest.mark.slow

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "single_post_whisk.toml"
STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143}
linux_only = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="reads the process table in /proc"
)


def _temporaries(folder: pathlib.Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if re.fullmatch(r"\..*\.tmp", p.name))


def _long_scene(folder: pathlib.Path, duration: float) -> pathlib.Path:
    longer, count = re.subn(r"duration = [0-9.]+", f"duration = {duration}", SCENE.read_text())
    assert count == 1
    path = folder / "long.toml"
    path.write_text(longer)
    return path


def _catches_sigterm(pid: int) -> bool:
    """Whether process ``pid`` has a handler for SIGTERM: main() has started."""
    try:
        status = pathlib.Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = int(re.search(r"^SigCgt:\s*([0-9a-f]+)$", status, re.M).group(1), 16)
    return bool(caught >> (signal.SIGTERM - 1) & 1)


def _children(pid: int) -> list[int]:
    """The live processes whose parent is ``pid``."""
    found = []
    for entry in pathlib.Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        state, parent = stat.rsplit(")", 1)[1].split()[:2]
        if int(parent) == pid and state != "Z":
            found.append(int(entry.name))
    return found


def _wait_for(condition, proc: subprocess.Popen, what: str, timeout: float = 60.0) -> None:  # type: ignore[no-untyped-def]
    end = time.monotonic() + timeout
    while not condition():
        if proc.poll() is not None:
            pytest.fail(f"ended before {what}: {proc.returncode}\n{proc.stderr.read()}")
        if time.monotonic() > end:
            proc.kill()
            pytest.fail(f"not {what} after {timeout} s")
        time.sleep(0.05)


def _default_sigint() -> None:
    """In the child: SIGINT as an interactive shell's job has it, whatever the test run
    inherited (a run started in the background, or under ``nohup``, ignores it)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(argv: list[str]) -> subprocess.Popen:
    """``python -m tactile.cli ARGV`` in its own process group (as a shell job is)."""
    return subprocess.Popen(
        [sys.executable, "-m", "tactile.cli", *argv], cwd=ROOT, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, start_new_session=True,
        preexec_fn=_default_sigint,
    )  # fmt: skip


def _finish(proc: subprocess.Popen) -> tuple[int, list[str], str]:
    """Exit status, stderr lines and stdout of ``proc``."""
    try:
        out, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        raise
    return proc.returncode, err.splitlines(), out


def _group_gone(pgid: int, timeout: float = 10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def _interrupt_mid_run(proc: subprocess.Popen, sig: int, group: bool) -> None:
    """Wait until main() runs (it catches SIGTERM), a little more, then send ``sig``."""
    _wait_for(lambda: _catches_sigterm(proc.pid), proc, "started")
    time.sleep(0.5)
    (os.killpg if group else os.kill)(proc.pid, sig)


@pytest.fixture(scope="module")
def long_signals(tmp_path_factory) -> tuple[pathlib.Path, pathlib.Path]:  # type: ignore[no-untyped-def]
    """A 2 s sweep's signals CSV repeated 25 times one after the other (50 s), its scene."""
    folder = tmp_path_factory.mktemp("signals")
    scene = _long_scene(folder, 2.0)
    short = folder / "short.csv"
    assert main(["sweep", str(scene), "--out", str(short), "--no-noise"]) == 0
    lines = short.read_text().splitlines()
    header, rows = lines[0], [line.split(",") for line in lines[1:]]
    t = np.array([float(r[0]) for r in rows])
    span = t[-1] - t[0] + (t[1] - t[0])
    out = [header]
    for k in range(25):
        out += [",".join([repr(float(r[0]) + k * float(span)), *r[1:]]) for r in rows]
    path = folder / "long.csv"
    path.write_text("\n".join(out) + "\n")
    return path, scene


@linux_only
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_sweep_interrupted_keeps_the_old_output(tmp_path, sig):
    scene = _long_scene(tmp_path, 60.0)
    out = tmp_path / "signals.csv"
    out.write_bytes(b"t,whisker\nthe old complete file\n")
    old = out.read_bytes()
    proc = _start(["sweep", str(scene), "--out", str(out), "--rrd", str(tmp_path / "s.rrd")])
    _interrupt_mid_run(proc, sig, group=sig == signal.SIGINT)
    status, err, stdout = _finish(proc)
    assert (status, err, stdout) == (STATUS[sig], ["tactile: interrupted"], "")
    assert out.read_bytes() == old
    assert _temporaries(tmp_path) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long.toml", "signals.csv"]


@linux_only
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_estimate_interrupted_is_one_line(long_signals, sig):
    csv, scene = long_signals
    proc = _start(["estimate", str(csv), "--scene", str(scene), "--method", "inverse"])
    _interrupt_mid_run(proc, sig, group=sig == signal.SIGINT)
    status, err, stdout = _finish(proc)
    assert (status, err, stdout) == (STATUS[sig], ["tactile: interrupted"], "")


@linux_only
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_reproduce_interrupted_stops_its_workers_without_tracebacks(tmp_path, sig):
    """Ctrl-C reaches the whole process group (workers too); SIGTERM (``kill PID``) the
    parent only. Either way: one line, the old files intact, no worker left running."""
    out = tmp_path / "reproduction"
    out.mkdir()
    old = out / "REPRODUCTION.md"
    old.write_text("the old complete report\n")
    proc = _start(["reproduce", "--jobs", "2", "--out", str(out)])
    _wait_for(lambda: len(_children(proc.pid)) >= 2, proc, "running two workers")
    time.sleep(0.3)
    (os.killpg if sig == signal.SIGINT else os.kill)(proc.pid, sig)
    status, err, stdout = _finish(proc)
    assert (status, err, stdout) == (STATUS[sig], ["tactile: interrupted"], "")
    assert _group_gone(proc.pid), "a worker outlived the interrupted run"
    assert old.read_text() == "the old complete report\n"
    assert [p.name for p in out.iterdir()] == ["REPRODUCTION.md"]


# -- in this process: the signal arrives while the temporary file is being written --------


@pytest.fixture
def python_sigint():  # type: ignore[no-untyped-def]
    """SIGINT raises KeyboardInterrupt, as in a command (a test runner's worker process
    may ignore it)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_the_write_removes_the_temporary(
    tmp_path, capsys, monkeypatch, python_sigint, sig
):
    import tactile.fileio as fileio

    out = tmp_path / "signals.csv"
    out.write_text("old\n")
    seen = []

    def write_table(f, table, header=True):  # type: ignore[no-untyped-def]
        f.write("half of the new file")
        f.flush()
        seen.append(_temporaries(tmp_path))
        os.kill(os.getpid(), sig)
        time.sleep(10)  # the handler raises before this ends
        raise AssertionError("the signal did not unwind the write")

    monkeypatch.setattr(fileio, "write_table", write_table)
    before = signal.getsignal(signal.SIGTERM)
    start = time.monotonic()
    assert main(["sweep", str(SCENE), "--out", str(out), "--frames", "3"]) == STATUS[sig]
    assert time.monotonic() - start < 8
    assert capsys.readouterr().err == "tactile: interrupted\n"
    assert len(seen) == 1 and len(seen[0]) == 1 and f".{out.name}.{os.getpid()}." in seen[0][0]
    assert out.read_text() == "old\n" and _temporaries(tmp_path) == []
    assert signal.getsignal(signal.SIGTERM) is before  # main() restores the handler


class _SignalsWhileDeleted:
    """Sends ``sig`` to this process from its ``__del__``, where the exception of the
    signal's handler cannot propagate."""

    def __init__(self, sig: int) -> None:
        self.sig = sig

    def __del__(self) -> None:
        os.kill(os.getpid(), self.sig)
        for _ in range(10_000):  # the handler runs here, inside __del__
            pass


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_handled_inside_a_finaliser_still_interrupts(
    tmp_path, capsys, monkeypatch, python_sigint, sig
):
    import tactile.scene as scene

    original = scene.load_scene

    def load(path):  # type: ignore[no-untyped-def]
        _SignalsWhileDeleted(sig)  # deleted at once
        time.sleep(2)  # the signal sent again interrupts this
        return original(path)

    monkeypatch.setattr(scene, "load_scene", load)
    start = time.monotonic()
    assert main(["sweep", str(SCENE), "--out", str(tmp_path / "o.csv")]) == STATUS[sig]
    assert time.monotonic() - start < 1.5
    assert capsys.readouterr().err == "tactile: interrupted\n"  # no "Exception ignored"
    assert not (tmp_path / "o.csv").exists()


def test_outside_main_the_signal_handlers_and_the_unraisable_hook_are_restored(capsys):
    before = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    hook = sys.unraisablehook
    assert main(["contact", "--mode", "rotation"]) == 2
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    assert sys.unraisablehook is hook
    assert cli._raise_for_signal not in before


# -- SIGKILL: the temporary file stays, the next write to the destination removes it ------


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_the_next_write_removes_stale_temporaries_of_its_destination_only(tmp_path):
    dead, alive = _dead_pid(), os.getpid()
    names = {
        "stale": temporary_name("out.csv", dead, "0123abcd"),
        "live": temporary_name("out.csv", alive, "0123abcd"),
        "other destination": temporary_name("other.csv", dead, "0123abcd"),
        "destination with a suffix": temporary_name("out.csv.1", dead, "0123abcd"),
        "not hexadecimal": f".out.csv.{dead}.ZZZZZZZZ.tmp",
        "no token": f".out.csv.{dead}.tmp",
        "not hidden": f"out.csv.{dead}.0123abcd.tmp",
    }
    for name in names.values():
        (tmp_path / name).write_text("x")
    write_text(tmp_path / "out.csv", "new")
    left = {p.name for p in tmp_path.iterdir()}
    assert names["stale"] not in left
    assert left == {"out.csv", *names.values()} - {names["stale"]}
    assert (tmp_path / "out.csv").read_text() == "new"


def test_a_directory_named_like_a_stale_temporary_is_left_alone(tmp_path):
    folder = tmp_path / temporary_name("out.csv", _dead_pid(), "0123abcd")
    folder.mkdir()
    write_text(tmp_path / "out.csv", "new")
    assert folder.is_dir()


def test_a_writer_killed_by_sigkill_leaves_a_temporary_the_next_write_removes(tmp_path):
    out = tmp_path / "out.csv"
    out.write_text("old\n")
    code = (
        "import sys, time\n"
        "from tactile.fileio import atomic_path\n"
        "with atomic_path(sys.argv[1]) as tmp:\n"
        "    tmp.write_text('half of the new file')\n"
        "    print('writing', flush=True)\n"
        "    time.sleep(60)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code, str(out)], stdout=subprocess.PIPE,
                            text=True)  # fmt: skip
    assert proc.stdout is not None and proc.stdout.readline() == "writing\n"
    proc.kill()
    proc.wait()
    stale = _temporaries(tmp_path)
    assert stale == [temporary_name("out.csv", proc.pid, stale[0].split(".")[-2])]
    assert out.read_text() == "old\n"
    write_text(out, "new\n")
    assert _temporaries(tmp_path) == [] and out.read_text() == "new\n"


def test_the_fileio_docstring_documents_the_temporary_names_and_their_removal():
    import tactile.fileio as fileio

    doc = " ".join((fileio.__doc__ or "").split())
    assert ".NAME.PID.XXXXXXXX.tmp" in doc
    assert "SIGKILL" in doc and "os.kill(pid, 0)" in doc
