"""Nothing lost, nothing raw: estimates that are valid or say why not, results that do not
depend on how whiskers' rows are interleaved, the filter's fusion with friction fitted,
and hostile signals refused in one line naming the column, row and value."""

import json
import math
import re
import warnings

import numpy as np
import pytest

from tactile.cli import main
from tactile.errors import TactileInputError
from tactile.estimation.methods import METHODS, make
from tactile.estimation.protocol import (
    WHISKER_RANGE,
    ObstacleEstimate,
    Setup,
    estimate_problem,
    run,
)
from tactile.estimation.signals import (
    INPUTS,
    LIMITS,
    NOISE_MIN,
    Frames,
    Noise,
    SignalsError,
    estimate_noise,
    read_signals,
)
from tactile.fileio import write_csv
from tactile.whisker import Whisker

from .conftest import WHISKER, whisk_frames


def _estimate(**changes):
    values = {"x": 0.05, "y": 0.01, "radius": 0.002, "mu": None,
              "covariance": np.diag([1e-8, 2e-8, 3e-8]), "frames": 40, "t_first": 0.1,
              "t_last": 0.3, "model": "inverse"}  # fmt: skip
    values.update(changes)
    return ObstacleEstimate(**values)


def _noise(y, fraction):
    return Noise(tuple(float(v) for v in fraction * np.abs(y).max(axis=0)))


# ----------------------------------------------------------------------------------------
# every estimate is valid, or says why not
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "text"),
    [
        ({"radius": -0.0021}, "radius: must be > 0, got -2.1 mm"),
        ({"radius": 0.0}, "radius: must be > 0, got 0 mm"),
        ({"radius": math.nan}, "radius: not finite"),
        ({"x": math.inf}, "centre: not finite"),
        ({"y": math.nan}, "centre: not finite"),
        ({"mu": -0.1, "covariance": np.eye(4) * 1e-8}, "mu: must be finite and >= 0"),
        ({"covariance": np.eye(2)}, "covariance: must have shape (3, 3), got (2, 2)"),
        ({"covariance": np.diag([1e-8, np.inf, 1e-8])}, "covariance: not finite"),
        ({"covariance": np.array([[1.0, 0.5, 0], [0, 1, 0], [0, 0, 1]])}, "not symmetric"),
        ({"covariance": np.diag([1e-8, -1e-8, 1e-8])}, "not positive semi-definite"),
    ],
)
def test_an_estimate_whose_numbers_are_no_estimate_says_which(changes, text):
    bad = _estimate(**changes)
    assert text in estimate_problem(bad)
    out = bad.checked()
    assert not out.valid and text in out.reason and out.problem() == out.reason
    doc = out.to_json()
    # nothing that looks measured, and strict JSON (no NaN)
    assert doc["valid"] is False and text in doc["reason"]
    assert [doc[k] for k in ("x", "y", "radius", "mu", "covariance")] == [None] * 5
    assert (doc["frames"], doc["t_first"], doc["t_last"]) == (40, 0.1, 0.3)
    json.dumps(doc, allow_nan=False)


def test_a_valid_estimate_is_itself_once_checked():
    good = _estimate(covariance=np.zeros((3, 3)))  # a covariance may be singular
    assert good.problem() is None and good.checked() is good
    assert good.to_json()["valid"] is True and good.to_json()["reason"] is None
    assert _estimate(radius=None, covariance=np.eye(2)).checked().valid


class _Negative:
    """An estimator of the user's whose one estimate has a negative radius."""

    name = "negative"

    def __init__(self, setup):
        pass

    def observe(self, frame):
        pass

    def estimates(self):
        return [_estimate(radius=-0.0021)]


def test_run_checks_the_estimates_of_any_estimator():
    setup = Setup((WHISKER,), Noise((1.0, 1.0, 1.0)))
    frames = Frames(np.arange(3.0), np.zeros(3, dtype=np.int64), np.zeros((3, 3)),
                    np.zeros((3, 3)))  # fmt: skip
    (out,) = run(_Negative(setup), frames).obstacles
    assert not out.valid and out.reason.startswith("radius: must be > 0, got -2.1 mm")


class _Withholds(_Negative):
    """Reports one track it could not estimate, one estimate, and the frames' order."""

    name = "withholds"

    def __init__(self, setup):
        self.seen = []

    def observe(self, frame):
        self.seen.append((frame.t, frame.whisker))

    def estimates(self):
        gone = ObstacleEstimate.invalid("no estimate", frames=3, t_first=0.0, t_last=1.0,
                                        model="mine")  # fmt: skip
        return [gone, _estimate(frames=len(self.seen))]


def test_the_benchmark_counts_withheld_tracks_apart_and_feeds_frames_in_time_order():
    from tactile.bench.estimator import run_estimator

    made = []

    def factory(setup):
        made.append(_Withholds(setup))
        return made[-1]

    frames = Frames(np.array([0.0, 1.0, 0.0, 1.0]), np.array([1, 1, 0, 0]),
                    np.zeros((4, 3)), np.zeros((4, 3)))  # fmt: skip
    out = run_estimator(factory, Setup((WHISKER, WHISKER), Noise((1.0, 1.0, 1.0))), frames)
    assert out.ok and out.withheld == 1 and [e.frames for e in out.estimates] == [4]
    assert made[0].seen == [(0.0, 0), (0.0, 1), (1.0, 0), (1.0, 1)]


def test_the_inverse_method_reports_a_negative_circle_radius_per_track(monkeypatch):
    """The circle through the contact normals can come out with a negative radius (the
    noisy single-post whisk did: -2.1 mm); the track then says so, with the radius and
    its standard deviation, and carries no numbers."""
    from tactile.estimation import methods

    t, base, y, centre, R = whisk_frames(m=0.1, controls=np.linspace(0.004, 0.3, 30))
    real = methods.circle_from_normals

    def negative(points, normals):
        sol, cov = real(points, normals)
        return np.array([sol[0], sol[1], -0.0021]), cov

    monkeypatch.setattr(methods, "circle_from_normals", negative)
    setup = Setup((WHISKER,), _noise(y, 1e-6), mu=0.3)
    frames = Frames(t, np.zeros(len(t), dtype=np.int64), base, y)
    (out,) = run(make("inverse", setup), frames).obstacles
    assert not out.valid and out.model == "inverse" and out.frames == 30
    assert out.reason.startswith("radius: must be > 0, got -2.1 mm (standard deviation ")
    assert "contact normals of 30 frames" in out.reason
    monkeypatch.setattr(methods, "circle_from_normals", real)
    (good,) = run(make("inverse", setup), frames).obstacles
    assert good.valid and abs(good.radius - R) < 0.01 * R


def test_an_episode_whose_fit_fails_is_a_track_that_says_so(monkeypatch):
    """lookup and ukf report an episode they could not fit instead of dropping it."""
    import dataclasses

    from tactile.estimation import methods

    t, base, y, centre, R = whisk_frames(m=0.1, controls=np.linspace(0.004, 0.3, 60))
    real = methods.fit_episode

    def singular(*args, **kwargs):
        res = real(*args, **kwargs)
        return dataclasses.replace(res, success=False, covariance=res.covariance * np.inf,
                                   u_covariance=res.u_covariance * np.nan)  # fmt: skip

    monkeypatch.setattr(methods, "fit_episode", singular)
    setup = Setup((WHISKER,), _noise(y, 1e-3), mu=0.3)
    frames = Frames(t, np.zeros(len(t), dtype=np.int64), base, y)
    for name in ("lookup", "ukf"):
        (out,) = run(make(name, setup), frames).obstacles
        assert not out.valid and out.frames == 60, name  # the contact frames
        assert out.reason.startswith("episode of whisker 0 at t = 0.005-0.064 s: the "), name
        assert "covariance" in out.reason and out.to_json()["x"] is None, name


def test_an_episode_too_weak_to_invert_is_a_track_that_says_so():
    """A touch loaded above the contact threshold (5 sigma) but nowhere up to the
    inversion's (20 sigma) is reported, not dropped."""
    t, base, y, centre, R = whisk_frames(m=0.1, controls=np.linspace(0.004, 0.3, 30))
    noise = Noise(tuple(float(v) for v in np.abs(y).max(axis=0) / 10.0))
    setup = Setup((WHISKER,), noise, mu=0.3)
    frames = Frames(t, np.zeros(len(t), dtype=np.int64), base, y)
    (out,) = run(make("inverse", setup), frames).obstacles
    assert not out.valid and out.frames >= 5
    assert f"0 of its {out.frames} frames are loaded enough (whitened load norm >= 20)" in (
        out.reason
    )


def test_the_filters_friction_below_zero_is_reported_as_the_models_zero():
    """The state's mu may stray below 0, which the model reads as 0: that is the estimate
    (a negative friction coefficient would be no valid estimate)."""
    from tactile.estimation.model import LookupModel
    from tactile.estimation.onset import Anchor
    from tactile.estimation.ukf import ObstacleFilter, UKFConfig

    anchor = Anchor("rotation", 1, (0.0, 0.0, 0.1), WHISKER.length)
    u = np.array([np.log(0.5), 0.2, np.log(0.1), -0.01])
    filt = ObstacleFilter(UKFConfig(), u, np.eye(4) * 1e-4, anchor=anchor, mu=None,
                          model=LookupModel(), noise=Noise((1.0, 1.0, 1.0)))  # fmt: skip
    assert filt.world()[2] == 0.0 and math.copysign(1.0, filt.world()[2]) == 1.0


# ----------------------------------------------------------------------------------------
# the filter's fusion of a fit, with friction fitted or given
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("mu", [None, 0.3])
def test_a_fit_fuses_into_the_filter_with_friction_fitted_or_given(mu):
    """A fit of the state (here the state itself: a linear measurement) fuses as the one
    Kalman update, with ``mu`` in the state (4 coordinates) or known (3). With ``mu``
    fitted the prediction lacked its ``mu`` column: shapes (3, 3) and (4, 4) did not
    broadcast."""
    from tactile.estimation.model import LookupModel
    from tactile.estimation.onset import Anchor
    from tactile.estimation.ukf import ObstacleFilter, UKFConfig

    n = 4 if mu is None else 3
    anchor = Anchor("rotation", 1, (0.0, 0.0, 0.1), WHISKER.length)
    x0 = np.array([np.log(0.5), 0.2, np.log(0.1), 0.3])[:n]
    P0 = np.diag([0.04, 0.02, 0.3, 0.01])[:n, :n]
    P0[0, 1] = P0[1, 0] = 0.01
    R = np.diag([0.02, 0.01, 0.1, 0.005])[:n, :n]  # a few steps at most
    z = x0 + np.array([-0.2, 0.15, 0.5, -0.3])[:n] * np.sqrt(np.diag(P0))
    filt = ObstacleFilter(UKFConfig(), x0, P0, anchor=anchor, mu=mu, model=LookupModel(),
                          noise=Noise((1.0, 1.0, 1.0)))  # fmt: skip
    assert filt.fuse(anchor, z, R, frames=0)
    K = P0 @ np.linalg.inv(P0 + R)
    assert np.allclose(filt.u, x0 + K @ (z - x0), rtol=0, atol=1e-10)
    assert np.allclose(filt.covariance, P0 - K @ P0, rtol=1e-6, atol=1e-12)


# ----------------------------------------------------------------------------------------
# the interleaving of whiskers' rows changes nothing
# ----------------------------------------------------------------------------------------


def _two_whiskers_at_once(n=60, m=0.1, fraction=0.01, seed=4, same=False):
    """Whisker 0 at the origin and whisker 1 at (10, -10) mm whisked into one post over
    the same times (both touching it at once), with seeded noise; ``same``: whisker 1's
    rows are whisker 0's, noise and all. Returns (columns by whisker, truth centre,
    truth radius, setup)."""
    a = whisk_frames(L=0.05, m=m, onset=0.2, controls=np.linspace(0.004, 0.3, n))
    centre, R = a[3], a[4]
    b_base = np.array([0.01, -0.01])
    rel = centre - b_base
    rho = np.hypot(*rel)
    L_b = math.sqrt(rho**2 - R**2)
    onset_b = math.atan2(rel[1], rel[0]) - math.asin(R / rho)
    b = a if same else whisk_frames(L=L_b, m=R / L_b, onset=onset_b, base=tuple(b_base),
                                    controls=np.linspace(0.004, 0.3, n))  # fmt: skip
    y = np.concatenate([a[2], b[2]])
    noise = _noise(y, fraction)
    noisy = y + noise.array * np.random.default_rng(seed).standard_normal(y.shape)
    if same:
        noisy[len(a[0]) :] = noisy[: len(a[0])]
    cols = {"t": np.concatenate([a[0], b[0]]),
            "whisker": np.repeat([0.0, 1.0], len(a[0])),
            "base_x": np.concatenate([a[1][:, 0], b[1][:, 0]]),
            "base_y": np.concatenate([a[1][:, 1], b[1][:, 1]]),
            "base_angle": np.concatenate([a[1][:, 2], b[1][:, 2]]),
            "fx": noisy[:, 0], "fy": noisy[:, 1], "m": noisy[:, 2]}  # fmt: skip
    return cols, centre, R, Setup((WHISKER, WHISKER), noise, mu=0.3)


def _merged(cols, rng):
    """The rows in a random order that keeps each whisker's in time order."""
    w = cols["whisker"]
    queues = {k: list(np.flatnonzero(w == k)) for k in np.unique(w)}
    slots = rng.permutation(np.concatenate([np.full(len(q), k) for k, q in queues.items()]))
    order = np.array([queues[k].pop(0) for k in slots])
    return {c: np.asarray(v)[order] for c, v in cols.items()}


def _doc(method, setup, frames):
    return [o.to_json() for o in run(make(method, setup), frames).obstacles]


def _close(a, b):
    assert len(a) == len(b)
    for p, q in zip(a, b, strict=True):
        assert p.keys() == q.keys()
        for k in p:
            if isinstance(p[k], float) or isinstance(p[k], list):
                assert np.allclose(p[k], q[k], rtol=1e-12, atol=0), k
            else:
                assert p[k] == q[k], k


@pytest.mark.parametrize("method", sorted(METHODS))
def test_any_interleaving_of_the_whiskers_rows_gives_the_same_estimates(method):
    cols, _, _, setup = _two_whiskers_at_once()
    by_whisker = Frames.from_columns(cols)
    assert np.all(np.diff(by_whisker.t) >= 0)  # read in time order, whatever came in
    reference = _doc(method, setup, by_whisker)
    rng = np.random.default_rng(11)
    for _ in range(3):
        _close(_doc(method, setup, Frames.from_columns(_merged(cols, rng))), reference)
    # Frames built directly in any order are fed in time order by run().
    raw = Frames(cols["t"], cols["whisker"].astype(np.int64),
                 np.stack([cols["base_x"], cols["base_y"], cols["base_angle"]], axis=1),
                 np.stack([cols["fx"], cols["fy"], cols["m"]], axis=1))  # fmt: skip
    _close(_doc(method, setup, raw), reference)


def test_whiskers_touching_one_post_at_once_give_one_relinearised_track():
    """Two whiskers' episodes on one post at the same time form one group of the track,
    relinearised together when the last ends: one track, and the post within its
    covariance. Here whisker 1 repeats whisker 0's rows (the noise counted twice halves
    the covariance, so the bound is twice the chi-square 99.9% point for 3 degrees of
    freedom); the filter's pass alone, batch by batch, ends several times beyond it."""
    cols, centre, R, setup = _two_whiskers_at_once(n=150, m=0.05, same=True)
    (est,) = run(make("ukf", setup), Frames.from_columns(cols)).obstacles
    assert est.valid and est.frames > 150  # frames of both whiskers (150 each) updated it
    err = np.array([est.x - centre[0], est.y - centre[1], est.radius - R])
    d2 = float(err @ np.linalg.solve(est.covariance, err))
    assert d2 < 2 * 16.3


def test_frames_are_put_in_time_order_then_whisker_order():
    cols = {"t": np.array([0.0, 1.0, 0.0, 1.0]), "whisker": np.array([1, 1, 0, 0]),
            "base_x": np.arange(4.0), "base_y": np.zeros(4), "base_angle": np.zeros(4),
            "fx": np.zeros(4), "fy": np.zeros(4), "m": np.zeros(4)}  # fmt: skip
    fr = Frames.from_columns(cols)
    assert fr.t.tolist() == [0.0, 0.0, 1.0, 1.0] and fr.whisker.tolist() == [0, 1, 0, 1]
    assert fr.base[:, 0].tolist() == [2.0, 0.0, 3.0, 1.0]
    assert fr.in_time_order() is fr


# ----------------------------------------------------------------------------------------
# hostile signals
# ----------------------------------------------------------------------------------------


def _table(n=6):
    t = 1e-3 * np.arange(n)
    return {"t": t, "whisker": np.zeros(n), "base_x": np.zeros(n), "base_y": np.zeros(n),
            "base_angle": 0.1 * t, "fx": np.ones(n), "fy": -np.ones(n),
            "m": np.full(n, 2e-3)}  # fmt: skip


def test_a_byte_order_mark_is_read_as_utf8(tmp_path):
    write_csv(tmp_path / "plain.csv", _table())
    text = (tmp_path / "plain.csv").read_text(encoding="utf-8")
    (tmp_path / "bom.csv").write_text("\ufeff" + text, encoding="utf-8")
    a, b = read_signals(tmp_path / "plain.csv"), read_signals(tmp_path / "bom.csv")
    assert np.array_equal(a.t, b.t) and np.array_equal(a.loads, b.loads)


@pytest.mark.parametrize("column", ["fx", "t", "status"])
def test_a_column_read_that_is_named_twice_is_refused(tmp_path, column):
    cols = _table()
    header = [*INPUTS, "status", column]
    rows = [[*(cols[c][k] for c in INPUTS), 0, 0.5] for k in range(6)]
    (tmp_path / "s.csv").write_text("\n".join(",".join(map(str, r)) for r in [header, *rows]))
    with pytest.raises(SignalsError, match=f"^{column}: column named 2 times") as err:
        read_signals(tmp_path / "s.csv")
    assert "\n" not in str(err.value)
    header[-1] = "contact"  # a column not read may be anything
    (tmp_path / "s.csv").write_text("\n".join(",".join(map(str, r)) for r in [header, *rows]))
    assert len(read_signals(tmp_path / "s.csv")) == 6


@pytest.mark.parametrize(("column", "value"),
                         [("fy", 1e308), ("fx", -2e6), ("m", 1.5e6), ("base_x", 1e300),
                          ("t", 1e10), ("base_angle", -1e7)])  # fmt: skip
def test_values_beyond_any_whisker_are_refused_naming_column_row_value_and_limit(
    tmp_path, column, value
):
    cols = _table()
    cols[column] = np.array(cols[column], dtype=float)
    cols[column][-1 if column == "t" else 3] = value
    write_csv(tmp_path / "s.csv", cols)
    row = 6 if column == "t" else 4
    text = f"{column}: magnitude must be at most {LIMITS[column]:g} "
    with pytest.raises(
        SignalsError, match=f"^{re.escape(text)}.*, got {re.escape(repr(value))} at row {row}$"
    ):
        read_signals(tmp_path / "s.csv")
    cols[column][-1 if column == "t" else 3] = math.copysign(LIMITS[column], value)
    write_csv(tmp_path / "s.csv", cols)
    assert len(read_signals(tmp_path / "s.csv")) == 6  # the limit itself is accepted


def test_rows_left_out_as_unsolved_keep_the_row_numbers_of_the_file(tmp_path):
    cols = _table()
    cols["status"] = np.array([0, 1, 0, 0, 0, 0])
    cols["fy"] = np.array(cols["fy"])
    cols["fy"][4] = 1e308
    write_csv(tmp_path / "s.csv", cols)
    with pytest.raises(SignalsError, match="at row 5$"):
        read_signals(tmp_path / "s.csv")
    with pytest.raises(SignalsError, match="at row 5$"):
        Frames.from_columns(cols)
    cols["fy"][4] = -1.0
    write_csv(tmp_path / "s.csv", cols)
    assert len(read_signals(tmp_path / "s.csv")) == len(Frames.from_columns(cols)) == 5


@pytest.mark.parametrize("value", ["nan", "5", "inf", "-1", "0.5"])
def test_a_status_other_than_solved_or_unsolved_is_named(tmp_path, value):
    """Only 0 (solved) and 1 (unsolved) are statuses: anything else is refused, never read
    as an unsolved row and silently left out."""
    write_csv(tmp_path / "s.csv", {**_table(), "status": np.zeros(6)})
    text = (tmp_path / "s.csv").read_text().splitlines()
    text[3] = text[3][: text[3].rindex(",") + 1] + value
    (tmp_path / "s.csv").write_text("\n".join(text) + "\n")
    with pytest.raises(SignalsError, match=re.escape(
            f"status: must be 0 (solved) or 1 (unsolved), got {value!r} at row 3")):
        read_signals(tmp_path / "s.csv")


@pytest.mark.parametrize("path", [None, 123, True, 1.5, ["s.csv"]])
def test_a_path_that_is_no_path_is_a_type_error_naming_it(path):
    with pytest.raises(TypeError, match="^path: must be a str or path-like, got "):
        read_signals(path)


@pytest.mark.parametrize(
    ("edit", "error", "text"),
    [
        (lambda c: c.__setitem__("fx", ["a"] * 6), SignalsError, "fx: must be numbers"),
        (lambda c: c.__setitem__("fx", np.ones((6, 2))), SignalsError,
         "fx: must be one-dimensional, got shape (6, 2)"),
        (lambda c: c.__setitem__("status", np.zeros(5)), SignalsError,
         "columns differ in length"),
        (lambda c: c.__setitem__("m", np.ones(7)), SignalsError, "columns differ in length"),
    ],
)  # fmt: skip
def test_columns_that_are_no_signals_are_refused_naming_them(edit, error, text):
    cols = _table()
    edit(cols)
    with pytest.raises(error) as err:
        Frames.from_columns(cols)
    assert str(err.value).startswith(text)


def test_columns_that_are_no_mapping_are_a_type_error():
    with pytest.raises(TypeError, match="^columns: must be a mapping"):
        Frames.from_columns([("t", [0.0])])


def test_noise_has_a_least_value_and_the_estimate_keeps_to_it():
    with pytest.raises(TactileInputError, match=f"noise fx: must be >= {NOISE_MIN:g}"):
        Noise((1e-300, 1.0, 1.0))
    tiny = Frames(np.arange(5.0), np.zeros(5, dtype=np.int64), np.zeros((5, 3)),
                  np.full((5, 3), 1e-300))  # fmt: skip
    assert estimate_noise(tiny).sigma == (NOISE_MIN,) * 3


@pytest.mark.parametrize(("field", "value"), [("length", 1e-5), ("length", 1e3),
                                              ("EI", 1e-25), ("EI", 1e7)])  # fmt: skip
def test_a_whisker_beyond_any_whisker_is_refused_naming_it(field, value):
    kw = {"length": WHISKER.length, "EI": WHISKER.EI, field: value}
    lo, hi = WHISKER_RANGE[field]
    text = f"whiskers[1].{field}: must be in [{lo:g}, {hi:g}]"
    with pytest.raises(TactileInputError, match=f"^{re.escape(text)}"):
        Setup((WHISKER, Whisker(kw["length"], kw["EI"])), Noise((1.0, 1.0, 1.0)))


def test_a_setup_of_other_things_is_a_type_error():
    with pytest.raises(TypeError, match=r"^whiskers\[0\]: must be a tactile.whisker.Whisker"):
        Setup(((0.08, 2.3e-4),), Noise((1.0, 1.0, 1.0)))
    with pytest.raises(TypeError, match="^noise: must be a tactile.estimation.signals.Noise"):
        Setup((WHISKER,), (1.0, 1.0, 1.0))


@pytest.mark.parametrize("method", ["lookup", "ukf"])
def test_a_known_friction_beyond_the_tables_is_refused(method):
    with pytest.raises(
        TactileInputError, match=f"^mu: the {method} method's tables cover 0 <= mu <= 1, got 5.0"
    ):
        make(method, Setup((WHISKER,), Noise((1.0, 1.0, 1.0)), mu=5.0))


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["--noise-force", "1e-300", "--noise-moment", "1e-6"], "--noise-force: must be >= "),
        (["--noise-force", "1e-4", "--noise-moment", "0"], "--noise-moment: must be > 0"),
    ],
)
def test_the_command_refuses_noise_below_the_least_in_one_line(tmp_path, capsys, args, text):
    write_csv(tmp_path / "s.csv", _table())
    capsys.readouterr()
    code = main(["estimate", str(tmp_path / "s.csv"), "--length", "0.08", "--ei", "2.3e-4",
                 *args])  # fmt: skip
    err = capsys.readouterr()
    assert code == 2 and err.out == ""
    (line,) = err.err.strip().splitlines()
    assert line.startswith("tactile: error: ") and text in line


# ----------------------------------------------------------------------------------------
# no Python warning reaches the user
# ----------------------------------------------------------------------------------------


def _hostile_frames():
    """A clean whisk with a spike at the load limit, a frame at the least noise, and the
    next frames with loads of a few least noises: accepted, and hostile."""
    t, base, y, centre, R = whisk_frames(m=0.1, controls=np.linspace(0.004, 0.3, 50))
    y = y.copy()
    y[20] = [LIMITS["fx"], -LIMITS["fy"], LIMITS["m"]]
    free = np.full((10, 3), 3 * NOISE_MIN)
    t = np.concatenate([t, t[-1] + 1e-3 * np.arange(1, 11)])
    base = np.concatenate([base, np.repeat(base[-1:], 10, axis=0)])
    return Frames(t, np.zeros(len(t), dtype=np.int64), base, np.concatenate([y, free]))


@pytest.mark.parametrize("method", sorted(METHODS))
@pytest.mark.parametrize("sigma", [NOISE_MIN, 1e-3])
def test_hostile_but_accepted_input_raises_no_warning(method, sigma):
    frames = _hostile_frames()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        setup = Setup((WHISKER,), Noise((sigma, sigma, sigma)), mu=None)
        out = run(make(method, setup), frames).obstacles
        also = Setup((Whisker(WHISKER_RANGE["length"][0], WHISKER_RANGE["EI"][1]),),
                     estimate_noise(frames))  # fmt: skip
        run(make(method, also), frames)
    for o in out:
        assert (o.valid and o.problem() is None) or (not o.valid and o.reason)
