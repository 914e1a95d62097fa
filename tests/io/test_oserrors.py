"""The CLI against its environment: outputs that cannot be written, inputs that cannot be
read or decoded, warnings from libraries and a machine without a display. Each is one
line on stderr, never a traceback or a Python warning."""

import errno
import os
import pathlib
import shutil
import stat
import subprocess
import sys
import warnings

import pytest

import tactile.fileio as fileio
from tactile.cli import main
from tactile.fileio import WriteError, write_csv, write_text

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "single_post_whisk.toml"
CONTACT = ["contact", "--mode", "translation", "--radius", "0.1", "--mu", "0.2", "--length",
           "3", "--until", "0.1"]  # fmt: skip
as_root = os.geteuid() == 0 if hasattr(os, "geteuid") else False
root_skips = pytest.mark.skipif(as_root, reason="root is not refused by file permissions")
dev_writable = pytest.mark.skipif(
    not os.access("/dev", os.W_OK),
    reason="the CLI's output check refuses a folder that is not writable, even for a device",
)
has_dev_full = pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")


def _line(capsys) -> str:  # type: ignore[no-untyped-def]
    """The one line on stderr."""
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1, err
    return err[0]


def _temporaries(folder: pathlib.Path) -> list[str]:
    return [p.name for p in folder.iterdir() if p.name.startswith(".") and p.suffix == ".tmp"]


def _run(argv: list[str], **kwargs) -> subprocess.CompletedProcess:  # type: ignore[no-untyped-def]
    return subprocess.run([sys.executable, "-m", "tactile.cli", *argv], cwd=ROOT,
                          stderr=subprocess.PIPE, text=True, timeout=120, **kwargs)  # fmt: skip


# -- outputs -------------------------------------------------------------------------------


@has_dev_full
def test_dev_full_is_written_directly_and_fails_as_a_write_error_naming_it():
    with pytest.raises(WriteError) as caught:
        write_text("/dev/full", "x" * 100_000)
    assert caught.value.errno == errno.ENOSPC and caught.value.filename == "/dev/full"
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)  # a device is never replaced
    assert not [n for n in os.listdir("/dev") if n.startswith(".full.")]


@has_dev_full
@dev_writable
def test_cli_output_to_dev_full_is_one_line_and_status_2(capsys):
    assert main(["sweep", str(SCENE), "--out", "/dev/full", "--frames", "3"]) == 2
    assert _line(capsys) == "tactile: error: cannot write /dev/full: No space left on device"
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


@dev_writable
def test_cli_output_to_dev_null_succeeds_and_leaves_the_device(capsys):
    assert main(["sweep", str(SCENE), "--out", "/dev/null", "--frames", "3"]) == 0
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert '"out": "/dev/null"' in capsys.readouterr().out


def test_disk_full_while_writing_keeps_the_old_file_and_no_temporary(tmp_path, capsys,
                                                                     monkeypatch):  # fmt: skip
    out = tmp_path / "signals.csv"
    out.write_text("old\n")

    def write_half_then_fill(f, table, header=True):  # type: ignore[no-untyped-def]
        f.write("t,whisker\n0.0,")
        f.flush()
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(fileio, "write_table", write_half_then_fill)
    assert main(["sweep", str(SCENE), "--out", str(out), "--frames", "3"]) == 2
    assert _line(capsys) == f"tactile: error: cannot write {out}: No space left on device"
    monkeypatch.undo()
    assert out.read_text() == "old\n" and _temporaries(tmp_path) == []


def test_a_failed_rename_names_the_destination_not_the_temporary(tmp_path, monkeypatch):
    out = tmp_path / "table.csv"
    out.write_text("old\n")

    def refuse(src, dst):  # type: ignore[no-untyped-def]
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), src, None, dst)

    monkeypatch.setattr(fileio.os, "replace", refuse)
    with pytest.raises(WriteError) as caught:
        write_csv(out, {"t": [0.0, 1.0]})
    assert caught.value.filename == str(out) and caught.value.strerror == "Permission denied"
    monkeypatch.undo()
    assert out.read_text() == "old\n" and _temporaries(tmp_path) == []


def test_a_directory_as_the_destination_is_a_write_error_and_stays(tmp_path):
    folder = tmp_path / "out.csv"
    folder.mkdir()
    (folder / "inside").write_text("kept")
    with pytest.raises(WriteError) as caught:
        write_text(folder, "new")
    assert caught.value.filename == str(folder)
    assert caught.value.errno in (errno.EISDIR, errno.ENOTEMPTY, errno.EEXIST)
    assert (folder / "inside").read_text() == "kept" and _temporaries(tmp_path) == []


def test_a_missing_folder_is_a_write_error_naming_the_destination(tmp_path):
    target = tmp_path / "missing" / "out.csv"
    with pytest.raises(WriteError) as caught:
        write_text(target, "new")
    assert (caught.value.filename, caught.value.errno) == (str(target), errno.ENOENT)
    assert not (tmp_path / "missing").exists()


@root_skips
def test_a_read_only_folder_is_a_write_error_and_one_cli_line(tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir()
    (folder / "out.csv").write_text("old\n")
    folder.chmod(0o555)
    try:
        with pytest.raises(WriteError) as caught:
            write_text(folder / "out.csv", "new")
        assert caught.value.errno == errno.EACCES
        assert main(["sweep", str(SCENE), "--out", str(folder / "out.csv")]) == 2
        line = _line(capsys)
        assert line.startswith("tactile: error: ") and str(folder) in line
        assert (folder / "out.csv").read_text() == "old\n" and _temporaries(folder) == []
    finally:
        folder.chmod(0o755)


@has_dev_full
def test_stdout_on_a_full_disk_is_one_line_and_status_2():
    with open("/dev/full", "w") as full:
        done = _run(CONTACT, stdout=full)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        "tactile: error: cannot write <stdout>: No space left on device"
    ]


def test_stdout_closed_by_its_reader_ends_quietly_with_141():
    proc = subprocess.Popen([sys.executable, "-m", "tactile.cli", *CONTACT], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    assert proc.stdout is not None
    proc.stdout.close()  # before the command writes: like `tactile ... | head -0`
    _, err = proc.communicate(timeout=120)
    assert (proc.returncode, err) == (141, "")


# -- inputs --------------------------------------------------------------------------------


@pytest.fixture
def binary(tmp_path) -> pathlib.Path:  # type: ignore[no-untyped-def]
    path = tmp_path / "binary.dat"
    path.write_bytes(bytes(range(256)) * 4)
    return path


def test_unreadable_inputs_are_one_line_naming_the_path(tmp_path, binary, capsys):
    cases = {
        "missing scene": ["sweep", str(tmp_path / "no.toml"), "--out", str(tmp_path / "o.csv")],
        "folder as scene": ["sweep", str(tmp_path), "--out", str(tmp_path / "o.csv")],
        "binary scene": ["sweep", str(binary), "--out", str(tmp_path / "o.csv")],
        "missing signals": ["estimate", str(tmp_path / "no.csv")],
        "folder as signals": ["estimate", str(tmp_path)],
        "binary signals": ["estimate", str(binary)],
    }
    for name, argv in cases.items():
        assert main(argv) == 2, name
        line = _line(capsys)
        assert line.startswith("tactile: error: ") and argv[1] in line, (name, line)
    assert not (tmp_path / "o.csv").exists()


@root_skips
def test_a_file_without_read_permission_is_one_line(tmp_path, capsys):
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE.read_text())
    scene.chmod(0)
    assert main(["sweep", str(scene), "--out", str(tmp_path / "o.csv")]) == 2
    assert str(scene) in _line(capsys)


def test_os_and_decode_errors_from_anywhere_in_a_command_are_one_line(monkeypatch, tmp_path,
                                                                      capsys):  # fmt: skip
    import tactile.scene as scene

    raised = {
        "tactile: error: x.toml: Is a directory": IsADirectoryError(
            errno.EISDIR, "Is a directory", "x.toml"),
        "tactile: error: Too many open files": OSError(errno.EMFILE, "Too many open files"),
        "tactile: error: not UTF-8 text: invalid start byte at byte 3": UnicodeDecodeError(
            "utf-8", b"abc\xff", 3, 4, "invalid start byte"),
    }  # fmt: skip
    for line, exc in raised.items():

        def load(path, exc=exc):  # type: ignore[no-untyped-def]
            raise exc

        monkeypatch.setattr(scene, "load_scene", load)
        assert main(["sweep", str(SCENE), "--out", str(tmp_path / "o.csv")]) == 2
        assert _line(capsys) == line


def test_a_programming_error_is_not_hidden(monkeypatch, tmp_path):
    import tactile.scene as scene

    def load(path):  # type: ignore[no-untyped-def]
        return 1 / 0

    monkeypatch.setattr(scene, "load_scene", load)
    with pytest.raises(ZeroDivisionError):
        main(["sweep", str(SCENE), "--out", str(tmp_path / "o.csv")])


# -- warnings ------------------------------------------------------------------------------


def test_warnings_inside_a_command_are_not_shown(monkeypatch, tmp_path, capsys):
    import tactile.scene as scene

    original, calls = scene.load_scene, []

    def noisy(path):  # type: ignore[no-untyped-def]
        calls.append(path)
        warnings.warn("overflow encountered in exp", RuntimeWarning, stacklevel=1)
        warnings.warn("this API is deprecated", DeprecationWarning, stacklevel=1)
        return original(path)

    monkeypatch.setattr(scene, "load_scene", noisy)
    before = list(warnings.filters)
    with warnings.catch_warnings(record=True) as shown:
        warnings.simplefilter("always")
        argv = ["sweep", str(SCENE), "--out", str(tmp_path / "o.csv"), "--frames", "3"]
        assert main(argv) == 0
        assert shown == [] and len(calls) == 1
        noisy(str(SCENE))  # outside main() the same call warns
        assert len(shown) == 2
    assert "Warning" not in capsys.readouterr().err
    assert warnings.filters == before


def test_no_warning_reaches_stderr_even_when_python_is_told_to_show_all(tmp_path):
    code = (
        "import sys, warnings\n"
        "import tactile.scene as scene\n"
        "original = scene.load_scene\n"
        "def noisy(path):\n"
        "    warnings.warn('overflow encountered in exp', RuntimeWarning)\n"
        "    return original(path)\n"
        "scene.load_scene = noisy\n"
        "from tactile.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    argv = ["sweep", str(SCENE), "--out", str(tmp_path / "o.csv"), "--frames", "3"]
    done = subprocess.run([sys.executable, "-W", "always", "-c", code, *argv], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert (done.returncode, done.stderr) == (0, "")


# -- tactile view without a display ----------------------------------------------------------


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> pathlib.Path:  # type: ignore[no-untyped-def]
    folder = tmp_path_factory.mktemp("recording")
    rrd = folder / "sweep.rrd"
    argv = ["sweep", str(SCENE), "--out", str(folder / "s.csv"), "--rrd", str(rrd),
            "--frames", "5"]  # fmt: skip
    assert main(argv) == 0
    return rrd


@pytest.fixture
def no_display(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr(sys, "platform", "linux")


def _spawned(monkeypatch, status: int = 0, stderr: str = "") -> list[list[str]]:  # type: ignore[no-untyped-def]
    calls: list[list[str]] = []

    def run(argv, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(argv)
        return subprocess.CompletedProcess(argv, status, None, stderr)

    monkeypatch.setattr(subprocess, "run", run)
    return calls


def _viewer_line(capsys, rrd: pathlib.Path) -> str:  # type: ignore[no-untyped-def]
    line = _line(capsys)
    assert line.startswith(f"tactile: view: no viewer could open {rrd}: ")
    assert f"'rerun --web-viewer {rrd}'" in line
    assert f"'rerun {rrd}' on a machine with a display" in line
    return line


def test_view_without_a_display_is_one_line_and_status_1(recording, no_display, monkeypatch,
                                                         capsys):  # fmt: skip
    calls = _spawned(monkeypatch)
    capsys.readouterr()
    assert main(["view", str(recording)]) == 1
    assert "no display (DISPLAY and WAYLAND_DISPLAY are not set)" in _viewer_line(capsys, recording)
    assert calls == []  # no viewer was started


def test_view_turns_a_failing_viewer_into_one_line(recording, monkeypatch, capsys):
    monkeypatch.setenv("DISPLAY", ":99")
    stderr = (
        "\n    Welcome to Rerun!\n\n\x1b[2m2026-01-01T00:00:00Z\x1b[0m \x1b[32m INFO\x1b[0m "
        "re_grpc_server: Listening for gRPC connections on 0.0.0.0:9876.\n"
        "Error: winit EventLoopError: os error at /cargo/winit-0.30.13/src/platform_impl/"
        "linux/mod.rs:788: Failed to open connection to X server\n"
    )
    _spawned(monkeypatch, 1, stderr)
    capsys.readouterr()
    assert main(["view", str(recording)]) == 1
    line = _viewer_line(capsys, recording)
    assert "the viewer failed: winit EventLoopError: Failed to open connection to X server" in (
        line
    )


def test_view_waits_for_the_bundled_viewer_and_returns_0(recording, monkeypatch, capsys):
    import tactile.recording as rec

    monkeypatch.setenv("DISPLAY", ":99")
    calls = _spawned(monkeypatch)
    assert main(["view", str(recording)]) == 0
    assert calls == [[sys.executable, "-c", rec._VIEWER, str(recording)]]


@pytest.mark.skipif(shutil.which("false") is None, reason="needs the false command")
def test_the_viewer_launcher_passes_the_viewers_exit_status_on(recording, monkeypatch):
    """``python -m rerun_cli`` exits 0 whatever the viewer does; the launcher does not."""
    import tactile.recording as rec

    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setenv("RERUN_CLI_PATH", shutil.which("false"))  # rerun_cli's own override
    with pytest.raises(rec.ViewerError, match="the viewer failed with exit status 1"):
        rec.launch_viewer(recording)
