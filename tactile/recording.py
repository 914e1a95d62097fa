"""Rerun recordings of scene sweeps (``.rrd``), and opening them in the rerun viewer.

This is the only module of tactile that imports ``rerun`` (the ``rerun-sdk`` package), and
it does so inside its functions, so importing tactile never loads it. It computes nothing:
it lays out what :func:`tactile.simulate.sweep_scene` returned with ``detail=True``.

Timeline
--------
``time``: simulation time, s (a rerun *duration* timeline, stored in whole nanoseconds).

Entity paths
------------
Everything is in the world frame and SI units (m, N, N·m). ``{w}`` is the whisker's index
in ``scene.whiskers`` (the ``whisker`` column of the signals CSV); its name is the strip's
label.

``info`` (static)
    A markdown document: the scene's name and description, the whiskers, the units, and
    the force scale of the arrows.
``world`` (static)
    ``Transform3D`` with scale ``(1, -1, 1)``: the world frame drawn y up (below).
``world/body`` (every frame)
    ``Transform3D``: the pose of the base body (:func:`tactile.scene.motion.body_pose`),
    a translation ``(x, y, 0)`` and a rotation by the heading about ``z``; its child
    ``world/body/axes`` (static) draws the body's ``x`` (red) and ``y`` (green) axes as
    ``Arrows2D`` a tenth of the longest whisker long.
``world/whiskers/{w}/base`` (every frame)
    ``Transform3D``: the whisker's base frame (the ``base_x, base_y, base_angle`` of the
    signals: ``x`` along the clamped whisker), with ``world/whiskers/{w}/base/axes`` the
    same axes.
``world/obstacles/fixed`` (static)
    ``Ellipses2D``: every fixed obstacle (centre, radius); labels are obstacle indices.
``world/obstacles/moving`` (every frame)
    ``Ellipses2D``: the kinematic obstacles at each frame; labels are obstacle indices.
``world/whiskers/{w}/shape`` (every frame)
    ``LineStrips2D``: one strip of ``K`` points from the base to the tip (the rows of
    ``signals.shapes``; the straight whisker in free frames).
``world/whiskers/{w}/contacts`` (every frame)
    ``Points2D``: the whisker's contact points in that frame (none when free).
``world/whiskers/{w}/forces`` (every frame)
    ``Arrows2D`` from each contact point: the force the obstacle exerts on the whisker
    there, drawn as ``force_scale * (fx, fy)`` (m). The default scale draws the largest
    contact force of the recording as a quarter of the longest whisker's length.
``world/estimates/{e}/centres``, ``.../circles``, ``.../covariance`` (at sampled times)
    With ``beliefs`` (``tactile demo``, ``tactile estimate --rrd``): estimator ``{e}``'s
    tracks over time: ``Points2D`` centres, ``Ellipses2D`` circles of the estimated
    radius (labelled ``R`` in mm) and ``LineStrips2D`` 2-sigma ellipses of the centre
    covariance (:func:`write_beliefs` has the same layout under each sweep's root).
``signals/{w}/fx``, ``signals/{w}/fy``, ``signals/{w}/m`` (every frame)
    ``Scalars``: the base signals exactly as given (clean, or the sensor's reading):
    force on the base in the base frame (N) and moment about the base point (N·m).
``contact/{w}`` (at each change)
    ``StateChange``: ``free``, ``obstacle j`` (the first obstacle touched) or
    ``unsolved``, logged where the whisker's state changes: its contact episodes.
``events``
    ``TextLog`` at each event's time: ``"<kind>: whisker w, obstacle j: message"``; level
    ``ERROR`` for solver failures, ``WARN`` for situations not modelled (multi-contact,
    tip-touch, base-touch, snap), ``INFO`` otherwise. An event without a time (NaN) is
    logged at the last frame, its text starting with ``(time unknown)``.

rerun stores positions and arrows as float32 (scalars stay float64).

Blueprint
---------
Every recording carries its layout (:func:`sweep_blueprint`, made active when the file
is opened): on the left the scene, a ``Spatial2DView`` of ``world``, above the events
log and the info document; on the right each whisker's ``fx``, ``fy`` and ``m``
(``TimeSeriesView``) above its contact episodes (``StateTimelineView``), one tab per
whisker when there are several.

The right way up: rerun's 2D view draws ``y`` downward (the image convention) and has no
setting to turn it (rerun-io/rerun#1387, open in 0.41); a 3D view looking down would
need 3D points, half as large again on disk. So the entity ``world`` carries the mirror
``scale = (1, -1, 1)`` and the view's origin is the root ``/``: everything under
``world`` keeps its world coordinates in the file and is drawn with ``+y`` up and
counter-clockwise angles counter-clockwise. Read back, apply the mirror to get the
view's (downward) screen ``y``.

Everything per frame is sent with rerun's columnar API (``send_columns``), one call per
entity for the whole sweep, or per chunk of a streamed one (:class:`SignalsSpool`); the
file is written to a temporary path, the stream is flushed and disconnected, and only
then is the file moved into place (:mod:`tactile.fileio`).
"""

from __future__ import annotations

import contextlib
import math
import os
import pathlib
import re
import subprocess
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tactile.errors import TactileInputError

__all__ = [
    "TIMELINE",
    "ViewerError",
    "check_recording_path",
    "check_recording_file",
    "default_force_scale",
    "launch_viewer",
    "view",
    "serve_web",
    "web_command",
    "write_recording",
    "write_beliefs",
    "write_estimates",
    "sweep_blueprint",
    "SignalsSpool",
    "Column",
    "View",
    "load_recording",
    "load_views",
]

#: Name of the timeline (simulation time, s).
TIMELINE = "time"
#: Colours (RGBA) of the drawing.
_OBSTACLE_COLOUR = (150, 150, 150, 255)
_CONTACT_COLOUR = (230, 50, 50, 255)
_FORCE_COLOUR = (255, 160, 0, 255)
_SIGNALS = (("fx", "N"), ("fy", "N"), ("m", "N m"))
_WARN_KINDS = frozenset({"multi-contact", "tip-touch", "base-touch", "snap"})
#: Largest contact force drawn as this fraction of the longest whisker (default scale).
_ARROW_FRACTION = 0.25
#: Length of the drawn axes of the body and base frames, as a fraction of the longest
#: whisker.
_AXES_FRACTION = 0.1
_AXES_COLOURS = ((220, 40, 40, 255), (40, 170, 40, 255))
#: The scale of the entity ``world``: its ``y`` drawn upward (module docstring).
Y_UP = (1.0, -1.0, 1.0)


def check_recording_path(path: str | os.PathLike[str], *, name: str = "--rrd") -> pathlib.Path:
    """Check that a recording can be written to ``path``, before any work is done.

    Parameters
    ----------
    path : str or path-like
        Destination: a ``.rrd`` file in an existing, writable directory (an existing file
        there is replaced when the recording is complete).
    name : str
        Field named in the message.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    TactileInputError
        If the suffix is not ``.rrd``, the path is a directory, its directory does not
        exist or is not writable, or rerun is switched off by the environment
        (``RERUN=off``).
    """
    final = _rrd_path(path, name)
    if final.is_dir():
        raise TactileInputError(f"{name}: is a directory, got {os.fspath(path)!r}")
    parent = final.parent
    if not parent.is_dir():
        raise TactileInputError(f"{name}: no such directory {os.fspath(parent)!r}")
    if not os.access(parent, os.W_OK):
        raise TactileInputError(f"{name}: directory not writable, got {os.fspath(parent)!r}")
    if _rerun_switched_off():
        raise TactileInputError(
            f"{name}: rerun is switched off by the environment, got RERUN={os.environ['RERUN']!r}"
        )
    return final


def _rerun_switched_off() -> bool:
    """Whether the ``RERUN`` environment variable disables rerun (its rule: ``0``,
    ``false`` or ``off``, any case), read without importing rerun."""
    return os.environ.get("RERUN", "").lower() in ("0", "false", "off")


def _rrd_path(path: str | os.PathLike[str], name: str) -> pathlib.Path:
    final = pathlib.Path(path)
    if final.suffix != ".rrd":
        raise TactileInputError(f"{name}: a recording must end in .rrd, got {os.fspath(path)!r}")
    return final


def check_recording_file(path: str | os.PathLike[str], *, name: str = "FILE") -> pathlib.Path:
    """Return ``path`` if it is a readable ``.rrd`` recording with at least one store.

    A :class:`TactileInputError` naming ``name`` says why not: the suffix is not ``.rrd``,
    the file is missing, or rerun cannot decode it (a file cut short, or not a recording).
    """
    import warnings

    from rerun.chunk import RrdReader

    final = _rrd_path(path, name)
    if not final.is_file():
        raise TactileInputError(f"{name}: no such file {os.fspath(path)!r}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a file without footer is read by a full scan
            stores = RrdReader(final).recordings()
    except (OSError, RuntimeError, ValueError) as err:
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise TactileInputError(f"{name}: not a readable recording: {first}") from None
    if not stores:
        raise TactileInputError(f"{name}: no recording in {os.fspath(path)!r}")
    return final


class ViewerError(RuntimeError):
    """No rerun viewer could open a recording: no display, or the viewer failed. The
    message names the file and the ways to view it elsewhere."""


#: Starts the viewer binary of the ``rerun-sdk`` wheel with its exit status (``python -m
#: rerun_cli`` exits 0 whatever the viewer did).
_VIEWER = "import sys; from rerun_cli.__main__ import main; sys.exit(main())"
#: Environment variables through which a native window can open (X11, Wayland).
_DISPLAY_VARIABLES = ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")


def _has_display() -> bool:
    """Whether a native window can open: on macOS and Windows always; elsewhere (Linux,
    BSD) only with one of :data:`_DISPLAY_VARIABLES` set, as the viewer requires."""
    if sys.platform == "darwin" or sys.platform.startswith(("win", "cygwin")):
        return True
    return any(os.environ.get(name) for name in _DISPLAY_VARIABLES)


def _no_viewer(path: pathlib.Path, reason: str) -> ViewerError:
    file = os.fspath(path)
    return ViewerError(
        f"no viewer could open {file}: {reason}; serve it to a browser with "
        f"'tactile view --web {file}' (or 'rerun --web-viewer {file}'), or open it with "
        f"'rerun {file}' on a machine with a display"
    )


def _viewer_failure(stderr: str, status: int) -> str:
    """The viewer's own reason (its last ``Error:`` line without colours and without the
    source location of a winit error), else its exit status."""
    lines = [re.sub(r"\x1b\[[0-9;]*m", "", line).strip() for line in stderr.splitlines()]
    errors = [line for line in lines if line.startswith("Error:")]
    if errors:
        reason = errors[-1].removeprefix("Error:").strip()
        return "the viewer failed: " + re.sub(r"os error at \S+:\d+: ", "", reason)
    return f"the viewer failed with exit status {status}"


def launch_viewer(path: pathlib.Path) -> int:
    """Run the rerun viewer on a recording and wait for it to close.

    The viewer is the binary shipped in the ``rerun-sdk`` wheel (``rerun_cli``). Without a
    display it is not started; its stderr (a banner and logs) is shown only as the reason
    of a failure.

    Returns
    -------
    int
        0: the viewer ran and was closed.

    Raises
    ------
    ViewerError
        If there is no display (:data:`_DISPLAY_VARIABLES` all unset on Linux), or the
        viewer exits with a non-zero status (the message has its reason).
    """
    if not _has_display():
        names = " and ".join(_DISPLAY_VARIABLES[:2])
        raise _no_viewer(path, f"no display ({names} are not set)")
    done = subprocess.run(
        [sys.executable, "-c", _VIEWER, os.fspath(path)],
        stderr=subprocess.PIPE, text=True, errors="replace", check=False,
    )  # fmt: skip
    if done.returncode != 0:
        raise _no_viewer(path, _viewer_failure(done.stderr, done.returncode))
    return 0


#: Host the web viewer and its data server listen on: this machine only.
WEB_HOST = "127.0.0.1"
#: Seconds the web viewer has to start listening.
_WEB_START = 30.0


def _free_port() -> int:
    """A TCP port free on :data:`WEB_HOST` at the call (the OS's choice)."""
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((WEB_HOST, 0))
        port: int = s.getsockname()[1]
        return port


def web_command(path: pathlib.Path, grpc_port: int, web_port: int) -> tuple[list[str], str]:
    """The command that serves ``path`` to rerun's web viewer on :data:`WEB_HOST`, and
    the viewer's URL.

    The bundled ``rerun`` binary listens on every interface by default (``--bind
    0.0.0.0``); here both its servers, the web viewer's (HTTP, ``web_port``) and the
    recording's (gRPC, ``grpc_port``), bind :data:`WEB_HOST`, so only this machine can
    connect (from elsewhere: an SSH tunnel of both ports).
    """
    from urllib.parse import quote

    argv = [sys.executable, "-c", _VIEWER, "--web-viewer", "--bind", WEB_HOST, "--port",
            str(grpc_port), "--web-viewer-port", str(web_port), os.fspath(path)]  # fmt: skip
    data = quote(f"rerun+http://{WEB_HOST}:{grpc_port}/proxy", safe="")
    return argv, f"http://{WEB_HOST}:{web_port}/?url={data}"


def _listening(port: int) -> bool:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.5)
        return s.connect_ex((WEB_HOST, port)) == 0


def serve_web(path: str | os.PathLike[str], *, ready: Any = print) -> int:
    """``tactile view --web``: serve a recording to rerun's web viewer on this machine
    only (:func:`web_command`), announce its URL, and wait until the server ends.

    Parameters
    ----------
    path : str or path-like
        A ``.rrd`` file (see :func:`check_recording_file`).
    ready : callable
        Called with the URL once the web viewer accepts connections.

    Returns
    -------
    int
        The server's exit status (it runs until it is stopped: Ctrl-C, which ends it too).

    Raises
    ------
    TactileInputError
        If ``path`` is not a readable recording.
    ViewerError
        If the server exits before it listens, or does not listen within 30 s.
    """
    import collections
    import threading
    import time

    final = check_recording_file(path)
    argv, url = web_command(final, _free_port(), _free_port())
    web_port = int(argv[argv.index("--web-viewer-port") + 1])
    # Its own process group: the wrapper starts the viewer binary as a child, and
    # stopping the wrapper alone would leave that serving (and spinning) on its own.
    server = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True, errors="replace",
                              start_new_session=True)  # fmt: skip
    tail: collections.deque[str] = collections.deque(maxlen=50)
    # Drained as it comes: a full pipe would block the server's logging.
    drain = threading.Thread(target=lambda: tail.extend(server.stderr or ()), daemon=True)
    drain.start()
    try:
        deadline = time.monotonic() + _WEB_START
        while not _listening(web_port):
            if server.poll() is not None:
                drain.join(1.0)
                raise _no_viewer(final, _viewer_failure("".join(tail), server.returncode))
            if time.monotonic() > deadline:
                raise _no_viewer(final, f"the web viewer did not listen within {_WEB_START:g} s")
            time.sleep(0.1)
        ready(url)
        return server.wait()
    finally:
        _stop_group(server)


def _stop_group(server: subprocess.Popen[str]) -> None:
    """End ``server`` and every process of its group: SIGTERM, and SIGKILL to what is
    left of the group after 5 s. The wrapper can end before the viewer binary it
    started, so the group itself is waited for, not the wrapper alone."""
    import signal
    import time

    try:
        os.killpg(server.pid, signal.SIGTERM)
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            server.poll()  # reaps the wrapper, whose zombie would keep the group alive
            os.killpg(server.pid, 0)  # ProcessLookupError once the group is empty
            time.sleep(0.02)
        os.killpg(server.pid, signal.SIGKILL)
    except ProcessLookupError:  # the whole group has ended
        pass
    server.wait()


def view(path: str | os.PathLike[str]) -> int:
    """``tactile view``: check a recording, then open it in the rerun viewer.

    Parameters
    ----------
    path : str or path-like
        A ``.rrd`` file (see :func:`check_recording_file`).

    Returns
    -------
    int
        0 once the viewer is closed.

    Raises
    ------
    TactileInputError
        If ``path`` is not a readable recording.
    ViewerError
        If no viewer could open (:func:`launch_viewer`).
    """
    return launch_viewer(check_recording_file(path))


def default_force_scale(
    scene: Any, contact_fx: NDArray[np.float64], contact_fy: NDArray[np.float64]
) -> float:
    """Arrow length per newton that draws the largest force as 1/4 of the longest whisker.

    Parameters
    ----------
    scene : tactile.scene.Scene
    contact_fx, contact_fy : ndarray, shape (c,)
        Contact forces, N.

    Returns
    -------
    float
        m/N: ``0.25 * max L_w / max |F|`` (``0.25 * max L_w`` per newton without forces).
    """
    return _force_scale(scene, float(np.max(np.hypot(contact_fx, contact_fy), initial=0.0)))


def _force_scale(scene: Any, largest: float) -> float:
    """:func:`default_force_scale` for a largest contact force of ``largest`` N."""
    longest = max(w.length for w in scene.whiskers)
    scale: float = _ARROW_FRACTION * longest / (largest if largest > 0.0 else 1.0)
    return scale


def _layout(scene: Any, signals: Any) -> tuple[int, int, NDArray[np.float64]]:
    """``(n_frames, n_whiskers, frame times)`` of detailed signals, or a typed error."""
    nw = len(scene.whiskers)
    rows = len(signals.t)
    if rows == 0 or rows % nw:
        raise TactileInputError(
            f"signals: {rows} rows is not a whole number of frames of {nw} whiskers"
        )
    shapes, contacts = getattr(signals, "shapes", None), getattr(signals, "contacts", None)
    if shapes is None or contacts is None:
        raise TactileInputError(
            "signals: a recording needs the shapes and contacts of "
            "sweep_scene(scene, detail=True), got detail=False signals"
        )
    if shapes.ndim != 3 or shapes.shape[0] != rows or shapes.shape[2] != 2 or shapes.shape[1] < 2:
        raise TactileInputError(
            f"signals.shapes: must have shape ({rows}, K >= 2, 2), got {shapes.shape}"
        )
    row = np.asarray(contacts.row)
    if row.size and not (0 <= row.min() and row.max() < rows):
        raise TactileInputError(f"signals.contacts.row: must index the {rows} rows")
    t = np.asarray(signals.t, dtype=float)
    return rows // nw, nw, t[::nw]


def _time_column(times: NDArray[np.float64]) -> Any:
    import rerun as rr

    nanoseconds = np.round(np.asarray(times, dtype=float) * 1e9).astype(np.int64)
    return rr.TimeColumn(TIMELINE, duration=nanoseconds.astype("timedelta64[ns]"))


def _send_scene(stream: Any, scene: Any, force_scale: float, legend: str = "") -> None:
    """The info document (``legend`` at its end), the fixed obstacles and the moving ones'
    style (static)."""
    import rerun as rr

    names = ", ".join(f"{w}: {m.name}" for w, m in enumerate(scene.whiskers))
    info = (
        f"# {scene.name or 'tactile sweep'}\n\n{scene.description}\n\n"
        f"* whiskers: {names}\n* timeline `{TIMELINE}`: simulation time, s\n"
        "* world frame, SI: m, N, N m; signals: force on the base in the base frame, "
        "moment about the base point (counter-clockwise positive)\n"
        f"* force arrows: {force_scale:.6g} m per N (the force each obstacle exerts on the "
        "whisker, drawn from the contact point)\n"
        "* frames: the body's and each whisker's base axes, x red, y green\n"
    ) + legend
    stream.log("info", rr.TextDocument(info, media_type="text/markdown"), static=True)
    fixed = [k for k, o in enumerate(scene.obstacles) if not o.kinematic]
    moving = [k for k, o in enumerate(scene.obstacles) if o.kinematic]
    if fixed:
        circles = np.array([(*scene.obstacles[k].centre, scene.obstacles[k].radius)
                            for k in fixed], dtype=float)  # fmt: skip
        _send_obstacles(stream, "world/obstacles/fixed", circles, [str(k) for k in fixed])
    if moving:
        stream.log(
            "world/obstacles/moving",
            rr.Ellipses2D.from_fields(colors=_OBSTACLE_COLOUR, show_labels=False),
            static=True,
        )


def _send_moving(stream: Any, scene: Any, frame_times: NDArray[np.float64]) -> None:
    """The kinematic obstacles at each of ``frame_times``."""
    import rerun as rr

    from tactile.scene import motion

    moving = [k for k, o in enumerate(scene.obstacles) if o.kinematic]
    if moving:
        n, k = len(frame_times), len(moving)
        centres = motion.obstacle_centres([scene.obstacles[j] for j in moving], frame_times)
        radii = np.tile([scene.obstacles[j].radius for j in moving], n)
        columns = rr.Ellipses2D.columns(
            centers=centres.reshape(n * k, 2),
            half_sizes=np.stack([radii, radii], axis=1),
            labels=[str(j) for j in moving] * n,
        ).partition(np.full(n, k))
        stream.send_columns(
            "world/obstacles/moving", indexes=[_time_column(frame_times)], columns=columns
        )


def _send_whisker_style(stream: Any, scene: Any, w: int) -> None:
    """The static style of whisker ``w``'s entities: its label, the colours."""
    import rerun as rr

    base = f"world/whiskers/{w}"
    stream.log(
        f"{base}/shape",
        rr.LineStrips2D.from_fields(labels=scene.whiskers[w].name, show_labels=False),
        static=True,
    )
    stream.log(f"{base}/contacts", rr.Points2D.from_fields(colors=_CONTACT_COLOUR), static=True)
    stream.log(f"{base}/forces", rr.Arrows2D.from_fields(colors=_FORCE_COLOUR), static=True)
    _send_signal_styles(stream, w)


def _send_world(stream: Any, root: str, axes: float, frames: tuple[str, ...]) -> None:
    """The mirror that draws ``root`` y up, and the static axes of each of its ``frames``
    (entity paths below ``root``), ``axes`` m long."""
    import rerun as rr

    stream.log(root, rr.Transform3D(scale=Y_UP), static=True)
    for frame in frames:
        stream.log(f"{root}/{frame}/axes", rr.Arrows2D(
            origins=np.zeros((2, 2)), vectors=axes * np.eye(2), colors=_AXES_COLOURS,
        ), static=True)  # fmt: skip


def _send_poses(stream: Any, path: str, times: NDArray[np.float64],
                poses: NDArray[np.float64]) -> None:  # fmt: skip
    """Poses ``(x, y, angle)`` of shape (n, 3) (m, m, rad) at ``times`` as the
    ``Transform3D`` of ``path``: a translation and a rotation about ``z``."""
    import rerun as rr

    half = 0.5 * poses[:, 2]
    zero = np.zeros_like(half)
    columns = rr.Transform3D.columns(
        translation=np.stack([poses[:, 0], poses[:, 1], zero], axis=1),
        quaternion=np.stack([zero, zero, np.sin(half), np.cos(half)], axis=1),
    )
    stream.send_columns(path, indexes=[_time_column(times)], columns=columns)


#: The contact state code of a free frame and of an unsolved one (else the obstacle).
_FREE, _UNSOLVED = -1, -2


def _send_contact_states(stream: Any, w: int, times: NDArray[np.float64],
                         codes: NDArray[np.int64], previous: int | None) -> int:  # fmt: skip
    """Whisker ``w``'s contact state at each change of ``codes`` (per frame at
    ``times``: :data:`_FREE`, :data:`_UNSOLVED` or the obstacle) after ``previous`` (the
    state at the end of the chunk before, or ``None``); returns the last state."""
    import rerun as rr

    before = codes[0] + 1 if previous is None else previous  # the first frame a change
    changed = np.flatnonzero(np.diff(codes, prepend=before) != 0)
    if changed.size:
        names = {_FREE: "free", _UNSOLVED: "unsolved"}
        states = [names.get(int(c), f"obstacle {int(c)}") for c in codes[changed]]
        stream.send_columns(f"contact/{w}", indexes=[_time_column(times[changed])],
                            columns=rr.StateChange.columns(state=states))  # fmt: skip
    return int(codes[-1])


def _contact_codes(signals: Any, w: int, nw: int) -> NDArray[np.int64]:
    """Per frame of whisker ``w``: its contact state code (:data:`_FREE`, ...)."""
    contact = np.asarray(signals.contact)[w::nw]
    status = np.asarray(signals.status)[w::nw]
    codes = np.where(status != 0, _UNSOLVED, np.asarray(signals.obstacle)[w::nw])
    return np.where((contact == 0) & (status == 0), _FREE, codes).astype(np.int64)


def _send_signal_columns(stream: Any, w: int, times: NDArray[np.float64],
                         loads: NDArray[np.float64]) -> None:  # fmt: skip
    """The base signals ``(fx, fy, m)`` of whisker ``w``, shape (n, 3), at ``times``."""
    import rerun as rr

    index = [_time_column(times)]
    for k, (channel, _) in enumerate(_SIGNALS):
        stream.send_columns(f"signals/{w}/{channel}", indexes=index,
                            columns=rr.Scalars.columns(scalars=loads[:, k]))  # fmt: skip


def _send_signal_styles(stream: Any, w: int) -> None:
    """The series names of whisker ``w``'s base signals (static)."""
    import rerun as rr

    for channel, unit in _SIGNALS:
        line = rr.SeriesLines(names=f"{channel} ({unit}), whisker {w}")
        stream.log(f"signals/{w}/{channel}", line, static=True)


def sweep_blueprint(whiskers: Any, *, contact: bool = True, world: str = "world") -> Any:
    """The layout of a recording (module docstring, "Blueprint").

    Parameters
    ----------
    whiskers : sequence of str
        The whiskers' names, in index order.
    contact : bool
        Whether the recording has the contact states ``contact/{w}`` (a sweep's has; a
        recording of estimates from a signals CSV has not).
    world : str
        The entity drawn as the scene.

    Returns
    -------
    rerun.blueprint.Blueprint
    """
    import rerun.blueprint as rrb

    tabs = []
    for w, name in enumerate(whiskers):
        views: list[Any] = [rrb.TimeSeriesView(origin=f"/signals/{w}/{channel}",
                                               name=f"{channel} ({unit}), {name}")
                            for channel, unit in _SIGNALS]  # fmt: skip
        if contact:
            views.append(rrb.StateTimelineView(origin=f"/contact/{w}", name=f"contact, {name}"))
        tabs.append(rrb.Vertical(*views, row_shares=[3] * len(_SIGNALS) + [1] * contact,
                                 name=str(name)))  # fmt: skip
    signals = tabs[0] if len(tabs) == 1 else rrb.Tabs(*tabs, name="signals")
    scene = rrb.Spatial2DView(origin="/", contents=f"/{world}/**",
                              name="scene (world frame, y up)")  # fmt: skip
    logs = rrb.Horizontal(rrb.TextLogView(origin="/events", name="events"),
                          rrb.TextDocumentView(origin="/info", name="info"))  # fmt: skip
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(scene, logs, row_shares=[3, 1]), signals,
                                        column_shares=[3, 2]))  # fmt: skip


def _send_whisker(
    stream: Any,
    scene: Any,
    signals: Any,
    w: int,
    frame_times: NDArray[np.float64],
    force_scale: float,
) -> None:
    """Shape, contacts, force arrows and base signals of whisker ``w`` at ``frame_times``
    (the frames of ``signals``)."""
    import rerun as rr

    nw, n = len(scene.whiskers), len(frame_times)
    index = [_time_column(frame_times)]
    base = f"world/whiskers/{w}"
    stream.send_columns(
        f"{base}/shape",
        indexes=index,
        columns=rr.LineStrips2D.columns(strips=signals.shapes[w::nw]),
    )
    c = signals.contacts
    mine = np.flatnonzero(np.asarray(c.row) % nw == w)
    mine = mine[np.argsort(np.asarray(c.row)[mine], kind="stable")]
    if mine.size:
        lengths = np.bincount(np.asarray(c.row)[mine] // nw, minlength=n)
        points = np.stack([np.asarray(c.x)[mine], np.asarray(c.y)[mine]], axis=1)
        forces = np.stack([np.asarray(c.fx)[mine], np.asarray(c.fy)[mine]], axis=1)
        stream.send_columns(
            f"{base}/contacts",
            indexes=index,
            columns=rr.Points2D.columns(positions=points).partition(lengths),
        )
        arrows = rr.Arrows2D.columns(origins=points, vectors=force_scale * forces)
        stream.send_columns(f"{base}/forces", indexes=index, columns=arrows.partition(lengths))
    loads = np.stack([np.asarray(getattr(signals, c), dtype=float)[w::nw] for c, _ in _SIGNALS],
                     axis=1)  # fmt: skip
    _send_signal_columns(stream, w, frame_times, loads)
    pose = np.stack([np.asarray(getattr(signals, c), dtype=float)[w::nw]
                     for c in ("base_x", "base_y", "base_angle")], axis=1)  # fmt: skip
    _send_poses(stream, f"{base}/base", frame_times, pose)


def _send_events(stream: Any, events: Any, frame_times: NDArray[np.float64]) -> None:
    import rerun as rr

    if not events:
        return
    times, texts, levels = [], [], []
    for e in events:
        text = f"{e.kind}: whisker {e.whisker}, obstacle {e.obstacle}: {e.message}"
        if math.isfinite(e.t):
            times.append(e.t)
        else:
            times.append(frame_times[-1])
            text = f"(time unknown) {text}"
        texts.append(text)
        level = (
            "ERROR" if e.kind == "solver-failure" else "WARN" if e.kind in _WARN_KINDS else "INFO"
        )
        levels.append(level)
    stream.send_columns(
        "events",
        indexes=[_time_column(np.array(times))],
        columns=rr.TextLog.columns(text=texts, level=levels),
    )


class SignalsSpool:
    """The chunks of a detailed sweep, kept in a temporary folder until its recording is
    written (:func:`write_recording`), so that a streamed sweep holds one chunk in
    memory, not every row. A context manager: the folder is removed on the way out.

    Attributes
    ----------
    rows : int
        Rows added (frames x whiskers).
    largest_force : float
        The largest contact force added, N (for the default arrow scale).
    events : list of tactile.simulate.Event
        Every chunk's events, in the order added.
    """

    def __init__(self, scene: Any) -> None:
        import tempfile

        self._scene = scene
        self._folder = tempfile.TemporaryDirectory(prefix="tactile-spool-")
        self._files: list[str] = []
        self.rows = 0
        self.largest_force = 0.0
        self.events: list[Any] = []

    def __enter__(self) -> SignalsSpool:
        return self

    def __exit__(self, *exc: object) -> None:
        self._folder.cleanup()

    def add(self, signals: Any) -> None:
        """Keep a chunk (``detail=True`` signals, rows by frame then whisker)."""
        _layout(self._scene, signals)
        c = signals.contacts
        path = os.path.join(self._folder.name, f"{len(self._files)}.npz")
        fields = {f"table_{name}": getattr(c, name) for name in _CONTACT_FIELDS}
        np.savez(path, **signals.columns(), shapes=signals.shapes, **fields)
        self._files.append(path)
        self.rows += len(signals.t)
        force = np.hypot(np.asarray(c.fx), np.asarray(c.fy))
        self.largest_force = max(self.largest_force, float(np.max(force, initial=0.0)))
        self.events.extend(signals.events)

    def __iter__(self) -> Iterator[Any]:
        from tactile.simulate import COLUMNS, ContactTable, Signals

        for path in self._files:
            with np.load(path) as f:
                contacts = ContactTable(*(f[f"table_{name}"] for name in _CONTACT_FIELDS))
                yield Signals(**{name: f[name] for name in COLUMNS}, events=(),
                              shapes=f["shapes"], contacts=contacts)  # fmt: skip


#: The fields of a contact table, in its order.
_CONTACT_FIELDS = ("row", "obstacle", "x", "y", "fx", "fy")


def write_recording(
    path: str | os.PathLike[str],
    scene: Any,
    signals: Any,
    *,
    force_scale: float | None = None,
    beliefs: Sequence[tuple[float, str, Sequence[Any]]] = (),
    sigmas: float = 2.0,
) -> pathlib.Path:
    """Write a rerun recording (``.rrd``) of a scene sweep, atomically, with its blueprint.

    Parameters
    ----------
    path : str or path-like
        Destination, ending in ``.rrd`` (:func:`check_recording_path`).
    scene : tactile.scene.Scene
        The scene that was swept.
    signals : tactile.simulate.Signals or SignalsSpool
        From ``sweep_scene(scene, detail=True)`` (``shapes`` and ``contacts`` are
        needed), optionally with the sensor applied (:func:`tactile.simulate.measured`),
        rows by frame, then whisker; or the chunks of a streamed sweep in a
        :class:`SignalsSpool`, sent one at a time.
    force_scale : float, optional
        Arrow length per unit force, m/N; default :func:`default_force_scale`.
    beliefs : sequence of (float, str, sequence)
        Estimators' tracks over time, drawn under ``world/estimates``: ``(t, method,
        estimates)`` as in :func:`write_beliefs`.
    sigmas : float
        Size of the drawn covariance ellipses of ``beliefs``, standard deviations.

    Returns
    -------
    pathlib.Path
        The destination. Entity paths, units and the layout are in the module docstring.

    Raises
    ------
    TactileInputError
        For a bad path, signals without detail, or an invalid ``force_scale`` or
        ``sigmas``.
    """
    from tactile.errors import check_positive

    final = check_recording_path(path, name="path")
    if isinstance(signals, SignalsSpool):
        if not signals.rows:
            raise TactileInputError("signals: the spool holds no rows")
        chunks: Any = signals
        events, largest = signals.events, signals.largest_force
    else:
        _layout(scene, signals)
        chunks, events = [signals], signals.events
        c = signals.contacts
        largest = float(np.max(np.hypot(np.asarray(c.fx), np.asarray(c.fy)), initial=0.0))
    if force_scale is None:
        force_scale = _force_scale(scene, largest)
    force_scale = check_positive("force_scale", force_scale)
    sigmas = check_positive("sigmas", sigmas)
    from tactile.scene.motion import body_pose

    nw = len(scene.whiskers)
    frames = ("body", *(f"whiskers/{w}/base" for w in range(nw)))
    blueprint = sweep_blueprint([m.name for m in scene.whiskers])
    with _stream(final, path, blueprint) as stream:
        if scene.name:
            stream.send_recording_name(scene.name)
        colours = _methods(beliefs)
        _send_scene(stream, scene, force_scale, _legend(colours, sigmas) if beliefs else "")
        _send_world(stream, "world", _axes_length(scene), frames)
        for w in range(nw):
            _send_whisker_style(stream, scene, w)
        states: list[int | None] = [None] * nw
        for chunk in chunks:
            frame_times = np.asarray(chunk.t, dtype=float)[::nw]
            _send_moving(stream, scene, frame_times)
            _send_poses(stream, "world/body", frame_times, body_pose(scene.base, frame_times))
            for w in range(nw):
                _send_whisker(stream, scene, chunk, w, frame_times, force_scale)
                codes = _contact_codes(chunk, w, nw)
                states[w] = _send_contact_states(stream, w, frame_times, codes, states[w])
            stream.flush()  # to the file: rerun holds no more than a chunk
        _send_events(stream, events, frame_times)
        _send_estimates(stream, "world", beliefs, sigmas, colours)
    return final


def _axes_length(scene: Any) -> float:
    """Length of the drawn frame axes, m (:data:`_AXES_FRACTION`)."""
    return float(_AXES_FRACTION * max(w.length for w in scene.whiskers))


@contextlib.contextmanager
def _stream(final: pathlib.Path, path: str | os.PathLike[str], blueprint: Any) -> Iterator[Any]:
    """Within: a rerun stream to a temporary file beside ``final`` that carries
    ``blueprint`` (made active when opened), moved into place once flushed and closed.

    Inside, a value rerun cannot log raises instead of becoming a warning; a failed write
    of the file sink is a :class:`tactile.fileio.WriteError` naming ``path``."""
    import rerun as rr
    from rerun.error_utils import catch_and_log_exceptions

    from tactile.fileio import atomic_path

    with atomic_path(final) as tmp, _sink_errors(path):
        stream = rr.RecordingStream("tactile")
        stream.save(tmp)
        try:
            stream.send_blueprint(blueprint, make_active=True, make_default=True)
            with catch_and_log_exceptions(context="tactile recording", strict=True):
                yield stream
            stream.flush()
        finally:
            stream.disconnect()  # writes the footer and closes the file before the rename


@contextlib.contextmanager
def _sink_errors(path: str | os.PathLike[str]) -> Iterator[None]:
    """Within: a failed write of rerun's file sink (a full disk, a failing device; a
    :class:`RuntimeError` "Failed to write") is a :class:`tactile.fileio.WriteError`
    naming ``path``."""
    try:
        yield
    except RuntimeError as exc:
        if "failed to write" not in str(exc).lower():
            raise
        from tactile.fileio import WriteError

        reason = str(exc).rsplit("Failed to write: ", 1)[-1]
        raise WriteError(None, reason, os.fspath(path)) from exc


#: Colours (RGBA) of the estimators in a belief recording, in order.
_METHOD_COLOURS = (
    (31, 119, 180, 255), (214, 39, 40, 255), (44, 160, 44, 255), (148, 103, 189, 255),
    (255, 127, 14, 255), (23, 190, 207, 255), (227, 119, 194, 255), (188, 189, 34, 255),
)  # fmt: skip
def _send_method(stream: Any, root: str, samples: list[tuple[float, list[Any]]],
                 colour: tuple[int, ...], sigmas: float) -> None:  # fmt: skip
    """One estimator's samples ``(t, estimates)`` under ``root`` (module docstring,
    ``world/estimates/{e}``)."""
    import rerun as rr

    from tactile.beliefs import covariance_outline

    times = np.array([t for t, _ in samples], dtype=float)
    index = [_time_column(times)]
    centres, circles, radii, outlines = [], [], [], []
    n_centres, n_circles, n_outlines = [], [], []
    for _, estimates in samples:
        got = [(np.array([e.x, e.y], dtype=float), e) for e in estimates]
        centres += [c for c, _ in got]
        n_centres.append(len(got))
        with_radius = [(c, float(e.radius)) for c, e in got if e.radius is not None]
        circles += [c for c, _ in with_radius]
        radii += [r for _, r in with_radius]
        n_circles.append(len(with_radius))
        drawn = [covariance_outline(c, e.covariance, sigmas) for c, e in got]
        drawn = [d for d in drawn if d is not None]
        outlines += drawn
        n_outlines.append(len(drawn))
    stream.log(f"{root}/centres", rr.Points2D.from_fields(colors=colour), static=True)
    stream.send_columns(f"{root}/centres", indexes=index, columns=rr.Points2D.columns(
        positions=np.array(centres).reshape(-1, 2)).partition(n_centres))  # fmt: skip
    if circles:
        r = np.array(radii)
        stream.log(f"{root}/circles", rr.Ellipses2D.from_fields(colors=colour, show_labels=True),
                   static=True)  # fmt: skip
        stream.send_columns(f"{root}/circles", indexes=index, columns=rr.Ellipses2D.columns(
            centers=np.array(circles), half_sizes=np.stack([r, r], axis=1),
            labels=[f"R = {1e3 * v:.3g} mm" for v in radii],
        ).partition(n_circles))  # fmt: skip
    if outlines:
        stream.log(f"{root}/covariance", rr.LineStrips2D.from_fields(colors=colour), static=True)
        stream.send_columns(f"{root}/covariance", indexes=index, columns=rr.LineStrips2D.columns(
            strips=np.array(outlines)).partition(n_outlines))  # fmt: skip


def _methods(beliefs: Sequence[tuple[float, str, Sequence[Any]]]) -> dict[str, tuple[int, ...]]:
    """The estimators of ``beliefs`` in order of appearance, with their colours."""
    names = list(dict.fromkeys(m for _, m, _ in beliefs))
    return {m: _METHOD_COLOURS[i % len(_METHOD_COLOURS)] for i, m in enumerate(names)}


def _send_estimates(stream: Any, world: str,
                    beliefs: Sequence[tuple[float, str, Sequence[Any]]], sigmas: float,
                    colours: dict[str, tuple[int, ...]] | None = None) -> None:  # fmt: skip
    """Each estimator's ``beliefs`` ``(t, method, estimates)`` under
    ``{world}/estimates/{e}``, in time order."""
    import rerun as rr

    for m, colour in (colours or _methods(beliefs)).items():
        samples = sorted(((t, list(e)) for t, name, e in beliefs if name == m),
                         key=lambda sample: sample[0])  # fmt: skip
        if samples:
            root = f"{world}/estimates/{rr.escape_entity_path_part(m)}"
            _send_method(stream, root, samples, colour, sigmas)


def _legend(methods: dict[str, tuple[int, ...]], sigmas: float) -> str:
    """The info document's lines on the estimates drawn."""
    return "".join(f"* `{m}`: colour {c[:3]}\n" for m, c in methods.items()) + (
        f"* grey: the true obstacles; dots: estimated centres; circles: estimated radii; "
        f"ellipses: {sigmas:g}-sigma centre covariance\n"
    )


def write_beliefs(
    path: str | os.PathLike[str],
    sweeps: Any,
    *,
    sigmas: float = 2.0,
    title: str = "estimator beliefs",
) -> pathlib.Path:
    """Write estimators' beliefs beside the truth, per sweep, to a recording (atomically).

    Parameters
    ----------
    path : str or path-like
        Destination, ending in ``.rrd`` (:func:`check_recording_path`).
    sweeps : sequence of (str, array_like, sequence of (float, str, sequence))
        Per sweep ``(name, truth, beliefs)``: the name; the true obstacles, shape (k, 3):
        centre ``x, y`` and radius ``R`` (m, world frame); and the beliefs
        ``(t, method, estimates)``: time (s), the estimator's name, and its estimates then,
        each with ``x``, ``y`` (m), ``radius`` (m, or ``None``) and ``covariance`` (of
        ``(x, y, ...)``, m², or ``None``), e.g.
        :class:`tactile.estimation.protocol.ObstacleEstimate`.
    sigmas : float
        Size of the drawn covariance ellipses, standard deviations.
    title : str
        Heading of the ``info`` document.

    Returns
    -------
    pathlib.Path
        The destination.

    Notes
    -----
    Each sweep ``{s}`` (its name escaped as a rerun entity path part) has the layout of
    a recording's ``world`` (module docstring) under ``beliefs/{s}/world``, on the
    timeline :data:`TIMELINE` (each sweep's own time):

    ``beliefs/{s}/world`` (static)
        The mirror that draws it y up.
    ``beliefs/{s}/world/obstacles/fixed`` (static)
        ``Ellipses2D``: the true obstacles.
    ``beliefs/{s}/world/estimates/{e}/centres``, ``.../circles``, ``.../covariance``
        Estimator ``{e}``'s estimates at each sampled time (module docstring).

    ``info`` (static) is a markdown document: ``title``, the sweeps, the estimators and
    their colours. The blueprint has one scene view per sweep, in tabs, beside it.

    Raises
    ------
    TactileInputError
        For a bad path, a truth array not of shape (k, 3), or ``sigmas`` not > 0.
    """
    import rerun as rr
    import rerun.blueprint as rrb

    from tactile.errors import check_positive

    final = check_recording_path(path, name="path")
    sigmas = check_positive("sigmas", sigmas)
    panels = []
    for name, truth, beliefs in sweeps:
        t = np.asarray(truth, dtype=float)
        if t.ndim != 2 or t.shape[1] != 3:
            raise TactileInputError(
                f"truth: must have shape (k, 3) (x, y, R), got {t.shape} for {name!r}"
            )
        panels.append((str(name), t, list(beliefs)))
    colours = _methods([b for _, _, beliefs in panels for b in beliefs])
    info = f"# {title}\n\n" + _legend(colours, sigmas) + (
        f"* timeline `{TIMELINE}`: each sweep's time, s; world frame, m\n"
        f"* sweeps: {', '.join(n for n, _, _ in panels)}\n")  # fmt: skip
    roots = [f"beliefs/{rr.escape_entity_path_part(name)}" for name, _, _ in panels]
    views = [rrb.Spatial2DView(origin=f"/{root}", contents=f"/{root}/world/**", name=name)
             for root, (name, _, _) in zip(roots, panels, strict=True)]  # fmt: skip
    blueprint = rrb.Blueprint(rrb.Horizontal(
        rrb.Tabs(*views, name="sweeps (world frame, y up)"),
        rrb.TextDocumentView(origin="/info", name="info"), column_shares=[3, 1]))  # fmt: skip
    with _stream(final, path, blueprint) as stream:
        stream.log("info", rr.TextDocument(info, media_type="text/markdown"), static=True)
        for root, (_, truth, beliefs) in zip(roots, panels, strict=True):
            stream.log(f"{root}/world", rr.Transform3D(scale=Y_UP), static=True)
            _send_obstacles(stream, f"{root}/world/obstacles/fixed", truth)
            _send_estimates(stream, f"{root}/world", beliefs, sigmas, colours)
    return final


def _send_obstacles(stream: Any, path: str, circles: NDArray[np.float64],
                    labels: Sequence[str] | None = None) -> None:  # fmt: skip
    """Obstacles ``(x, y, R)`` of shape (k, 3), m, as static ``Ellipses2D`` at ``path``."""
    import rerun as rr

    stream.log(path, rr.Ellipses2D(
        centers=circles[:, :2], half_sizes=np.stack([circles[:, 2]] * 2, axis=1),
        labels=labels, colors=_OBSTACLE_COLOUR, show_labels=False,
    ), static=True)  # fmt: skip


def write_estimates(
    path: str | os.PathLike[str],
    frames: Any,
    beliefs: Sequence[tuple[float, str, Sequence[Any]]],
    *,
    scene: Any = None,
    sigmas: float = 2.0,
    title: str = "tactile estimate",
) -> pathlib.Path:
    """Write estimators' tracks over time beside the signals they came from, atomically.

    The recording of ``tactile estimate --rrd``: what a signals CSV holds, the base
    signals and the base frames, with the estimates, and the true obstacles when the
    scene is known; the entity paths of :func:`write_recording` (module docstring) that
    these fill, and its blueprint without the contact states.

    Parameters
    ----------
    path : str or path-like
        Destination, ending in ``.rrd`` (:func:`check_recording_path`).
    frames : tactile.estimation.signals.Frames
        The signals read (base poses and loads per row).
    beliefs : sequence of (float, str, sequence)
        ``(t, method, estimates)`` as in :func:`write_beliefs`.
    scene : tactile.scene.Scene, optional
        The whiskers' names and the true obstacles (``world/obstacles/fixed``, where they
        are at the first frame).
    sigmas : float
        Size of the drawn covariance ellipses, standard deviations.
    title : str
        Heading of the ``info`` document.

    Returns
    -------
    pathlib.Path
        The destination.

    Raises
    ------
    TactileInputError
        For a bad path, or ``sigmas`` not > 0.
    """
    import rerun as rr

    from tactile.errors import check_positive

    final = check_recording_path(path, name="path")
    sigmas = check_positive("sigmas", sigmas)
    whisker = np.asarray(frames.whisker)
    ids = [int(w) for w in np.unique(whisker)]
    names = [scene.whiskers[w].name if scene is not None else f"whisker {w}"
             for w in range(max(ids, default=-1) + 1)]  # fmt: skip
    colours = _methods(beliefs)
    info = f"# {title}\n\n" + _legend(colours, sigmas) + (
        f"* timeline `{TIMELINE}`: the signals' time, s; world frame, SI: m, N, N m\n"
        "* signals: force on the base in the base frame, moment about the base point\n"
    )  # fmt: skip
    # Without a scene the whisker lengths are unknown: the base frames are not drawn.
    axes = () if scene is None else tuple(f"whiskers/{w}/base" for w in ids)
    with _stream(final, path, sweep_blueprint(names, contact=False)) as stream:
        stream.log("info", rr.TextDocument(info, media_type="text/markdown"), static=True)
        _send_world(stream, "world", 0.0 if scene is None else _axes_length(scene), axes)
        if scene is not None and scene.obstacles:
            from tactile.scene.motion import obstacle_centres

            t0 = np.asarray(frames.t[:1], dtype=float)
            centres = obstacle_centres(list(scene.obstacles), t0)[0]
            radii = np.array([o.radius for o in scene.obstacles])
            _send_obstacles(stream, "world/obstacles/fixed", np.column_stack([centres, radii]),
                            [str(k) for k in range(len(radii))])  # fmt: skip
        for w in ids:
            rows = np.flatnonzero(whisker == w)
            times = np.asarray(frames.t, dtype=float)[rows]
            _send_signal_styles(stream, w)
            _send_signal_columns(stream, w, times, np.asarray(frames.loads, dtype=float)[rows])
            _send_poses(stream, f"world/whiskers/{w}/base", times,
                        np.asarray(frames.base, dtype=float)[rows])  # fmt: skip
        _send_estimates(stream, "world", beliefs, sigmas, colours)
    return final


@dataclass(frozen=True)
class Column:
    """One component of one entity, read back from a recording (:func:`load_recording`).

    Attributes
    ----------
    times : ndarray, shape (rows,)
        s on :data:`TIMELINE`, increasing; empty for static data.
    counts : ndarray of int, shape (rows,)
        Instances per row (one row for static data).
    values : ndarray, shape (sum(counts), ...)
        Every row's instances, concatenated: float32 ``(n, 2)`` for 2D positions and
        vectors, ``(n, K, 2)`` for strips of ``K`` points (an object array of ``(K_i, 2)``
        arrays when they differ), float64 ``(n,)`` for scalars, ``(n, 3)`` and ``(n, 4)``
        for translations and quaternions, ``str`` objects for text.
    """

    times: NDArray[np.float64]
    counts: NDArray[np.int64]
    values: NDArray[Any]

    @property
    def static(self) -> bool:
        """Whether the component was logged once for all times."""
        return self.times.size == 0 and self.counts.size == 1

    def rows(self) -> list[NDArray[Any]]:
        """The instances of each row, in time order."""
        return np.split(self.values, np.cumsum(self.counts)[:-1])


def _instances(array: Any) -> NDArray[Any]:
    """A flat arrow array of instances as numpy (:class:`Column`, ``values``)."""
    import pyarrow as pa  # type: ignore[import-untyped]  # rerun's dependency, no stubs

    kind = array.type
    if pa.types.is_fixed_size_list(kind):
        inner = _instances(array.flatten())
        return inner.reshape(len(array), kind.list_size, *inner.shape[1:])
    if pa.types.is_list(kind) or pa.types.is_large_list(kind):
        lengths = array.value_lengths().to_numpy(zero_copy_only=False)
        inner = _instances(array.flatten())
        if lengths.size and np.all(lengths == lengths[0]):
            return inner.reshape(len(array), int(lengths[0]), *inner.shape[1:])
        parts = np.empty(len(array), dtype=object)
        parts[:] = np.split(inner, np.cumsum(lengths)[:-1]) if lengths.size else []
        return parts
    if pa.types.is_string(kind) or pa.types.is_large_string(kind) or pa.types.is_struct(kind):
        return np.array(array.to_pylist(), dtype=object)
    out: NDArray[Any] = array.to_numpy(zero_copy_only=False)
    return out


def load_recording(path: str | os.PathLike[str]) -> dict[str, dict[str, Column]]:
    """Read a recording's data back as numpy arrays, per entity and component.

    Parameters
    ----------
    path : str or path-like
        A ``.rrd`` file (:func:`check_recording_file`); its first recording is read (not
        the blueprint, :func:`load_views`).

    Returns
    -------
    dict
        ``{entity path: {component: Column}}``: entity paths with a leading ``/``
        (``"/signals/0/m"``), components as rerun names them (``"Scalars:scalars"``,
        ``"Points2D:positions"``); the temporal chunks of a component concatenated in time
        order.

    Raises
    ------
    TactileInputError
        If ``path`` is not a readable recording.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from tactile.scene import default_scene
    >>> from tactile.simulate import sweep_scene
    >>> scene = default_scene()
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "demo.rrd"
    >>> got = load_recording(write_recording(out, scene, sweep_scene(scene, frames=20,
    ...                                                                 detail=True)))
    >>> moment = got["/signals/0/m"]["Scalars:scalars"]
    >>> moment.times.shape, moment.values.shape
    ((20,), (20,))
    """
    import pyarrow as pa
    from rerun.chunk import RrdReader

    final = check_recording_file(path, name="path")
    parts: dict[str, dict[str, list[tuple[Any, Any]]]] = {}
    static: dict[str, dict[str, Column]] = {}
    for chunk in RrdReader(final).stream():
        batch = chunk.to_record_batch()
        names = [n for n in batch.schema.names if n not in ("rerun.controls.RowId", TIMELINE)]
        if chunk.is_static:
            for n in names:
                column = batch.column(n)
                last = column.slice(len(column) - 1)  # static data: the last write holds
                static.setdefault(chunk.entity_path, {})[n] = Column(
                    np.empty(0), last.value_lengths().to_numpy(zero_copy_only=False),
                    _instances(last.flatten()))  # fmt: skip
            continue
        if TIMELINE not in batch.schema.names:
            continue
        ns = batch.column(TIMELINE).cast(pa.int64()).to_numpy(zero_copy_only=False)
        pieces_of = parts.setdefault(chunk.entity_path, {})
        for n in names:
            pieces_of.setdefault(n, []).append((ns, batch.column(n)))
    out = {entity: dict(columns) for entity, columns in static.items()}
    for entity, components in parts.items():
        for name, pieces in components.items():
            ns = np.concatenate([t for t, _ in pieces])
            order = np.argsort(ns, kind="stable")
            lists = pa.concat_arrays([v for _, v in pieces]).take(pa.array(order))
            counts = lists.value_lengths().fill_null(0).to_numpy(zero_copy_only=False)
            out.setdefault(entity, {})[name] = Column(
                ns[order] / 1e9, counts.astype(np.int64), _instances(lists.flatten()))
    return out


@dataclass(frozen=True)
class View:
    """One view of a recording's blueprint (:func:`load_views`).

    Attributes
    ----------
    kind : str
        rerun's view class: ``"2D"``, ``"TimeSeries"``, ``"StateTimeline"``,
        ``"TextLog"``, ``"TextDocument"``, ...
    origin : str
        The view's space origin (entity path).
    name : str
        Its title.
    """

    kind: str
    origin: str
    name: str


def load_views(path: str | os.PathLike[str]) -> list[View]:
    """The views of the blueprint a recording carries, sorted by kind, origin and name.

    Raises
    ------
    TactileInputError
        If ``path`` is not a readable recording, or it carries no blueprint.
    """
    from rerun.chunk import RrdReader

    final = check_recording_file(path, name="path")
    reader = RrdReader(final)
    blueprints = reader.blueprints()
    if not blueprints:
        raise TactileInputError(f"path: no blueprint in {os.fspath(path)!r}")
    views = []
    for chunk in reader.stream(store=blueprints[0]):
        batch = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" not in batch.schema.names:
            continue
        field = {n: batch.column(n).to_pylist()[-1] for n in batch.schema.names
                 if n.startswith("ViewBlueprint:")}  # fmt: skip
        name = field.get("ViewBlueprint:display_name") or [""]
        views.append(View(field["ViewBlueprint:class_identifier"][0],
                          field["ViewBlueprint:space_origin"][0], name[0]))  # fmt: skip
    return sorted(views, key=lambda v: (v.kind, v.origin, v.name))
