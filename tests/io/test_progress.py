"""Progress goes to a terminal's stderr only."""

import io

from tactile.progress import Progress, note


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_draws_on_a_terminal_and_is_silent_otherwise():
    tty, pipe = _Terminal(), io.StringIO()
    for stream in (tty, pipe):
        bar = Progress("sweep", 4, stream=stream, interval=0.0)
        bar.advance(1, "a")
        bar.update(4, "b")
        bar.close()
        note("sweep", "done", stream=stream)
    assert "tactile sweep: 4/4 b" in tty.getvalue() and "tactile sweep: done" in tty.getvalue()
    assert pipe.getvalue() == ""


def test_sweep_scene_reports_every_frame_of_every_whisker():
    from tactile.scene import default_scene
    from tactile.simulate import sweep_scene

    tty = _Terminal()
    bar = Progress("sweep", 0, stream=tty, interval=0.0)
    sweep_scene(default_scene(), frames=20, progress=bar)
    assert bar.total == 20 * len(default_scene().whiskers)
    assert tty.getvalue().endswith("\n")


def test_progress_beats_on_a_pipe_when_the_work_is_long():
    pipe = io.StringIO()
    bar = Progress("sweep", 4, stream=pipe, heartbeat=0.0)
    bar.advance(1, "whisker 0")
    bar.advance(1, "whisker 0")
    bar.close()
    lines = pipe.getvalue().splitlines()
    assert lines[0].startswith("tactile sweep: 1/4 whisker 0 (") and len(lines) == 2
