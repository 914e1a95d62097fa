"""The lookup table: agreement with the batched solver, the disk cache and its key."""

import numpy as np
import pytest

from tactile.estimation import lookup
from tactile.estimation.lookup import TableSpec, build_table, cache_dir, cache_key, load_table
from tactile.mechanics.batch import solve_batch

SMALL = TableSpec("rotation", radius_max=0.4, radius_nodes=9, mu_max=0.5, mu_nodes=6,
                  control_max=0.6, control_nodes=31)  # fmt: skip


def _reference(mode, m, mu, c):
    """Base-frame loads of the batched solver at each (m, mu, control)."""
    ref = solve_batch(mode, m, mu, 1e4, c[:, None])
    th = c if mode == "rotation" else np.zeros_like(c)
    fx = np.cos(th) * ref.Fx[:, 0] + np.sin(th) * ref.Fy[:, 0]
    fy = -np.sin(th) * ref.Fx[:, 0] + np.cos(th) * ref.Fy[:, 0]
    return np.stack([fx, fy, ref.M[:, 0]], axis=1), ref.status[:, 0] == 0


def test_round_trip_polished_lookup_is_the_solver_and_interpolation_is_close(tmp_path):
    table = load_table(SMALL, directory=tmp_path)
    rng = np.random.default_rng(7)
    m, mu, c = rng.uniform(0, 0.4, 40), rng.uniform(0, 0.5, 40), rng.uniform(0.01, 0.55, 40)
    ref, ok = _reference("rotation", m, mu, c)
    assert ok.all()
    scale = np.abs(ref).max(axis=1, keepdims=True)
    exact = table.evaluate(m, mu, c, polish=True)
    got = np.stack([exact.fx, exact.fy, exact.M], axis=1)
    assert np.max(np.abs(got - ref) / scale) < 1e-10
    rough = table.evaluate(m, mu, c, polish=False)
    err = np.max(np.abs(np.stack([rough.fx, rough.fy, rough.M], 1) - ref) / scale)
    assert 1e-9 < err < 1e-2  # a coarse grid: third order, visibly not exact


def test_outside_the_grid_and_past_slip_off_is_nan(tmp_path):
    table = load_table(SMALL, directory=tmp_path)
    out = table.evaluate([0.5, 0.1, 0.1], [0.1, 0.7, 0.1], [0.1, 0.1, 0.7])
    assert np.isnan(out.M).all()
    big = build_table(TableSpec("rotation", radius_nodes=4, mu_nodes=4, control_max=3.0,
                                control_nodes=61))  # fmt: skip
    # m = 0, mu = 0 slips off near 1.74 rad (BENCHMARKS: fold of the point obstacle)
    assert np.isnan(big.values[0, 0, -1]).all() and np.isfinite(big.values[0, 0, 10]).all()


def test_cache_is_reused_keyed_and_rebuilt_when_damaged(tmp_path, monkeypatch):
    first = load_table(SMALL, directory=tmp_path)
    files = list(tmp_path.glob("rotation-*.npy"))
    assert len(files) == 1 and cache_key(SMALL) in files[0].name
    lookup._MEMO.clear()

    def no_build(spec):
        raise AssertionError("the cached table should have been read")

    monkeypatch.setattr(lookup, "build_table", no_build)
    again = load_table(SMALL, directory=tmp_path)
    assert np.array_equal(again.values, first.values, equal_nan=True)
    other = TableSpec("rotation", radius_max=0.4, radius_nodes=9, mu_max=0.5, mu_nodes=6,
                      control_max=0.6, control_nodes=32)  # fmt: skip
    assert cache_key(other) != cache_key(SMALL)
    monkeypatch.undo()
    lookup._MEMO.clear()
    files[0].write_bytes(b"truncated")
    rebuilt = load_table(SMALL, directory=tmp_path)
    assert np.array_equal(rebuilt.values, first.values, equal_nan=True)


def test_a_cached_table_with_the_snap_fields_is_read_not_rebuilt(tmp_path, monkeypatch):
    """A curved whisker's concave-side table carries 11 fields (:class:`Table`): the
    cache reads it back (it was rebuilt on every first use), and still refuses a file of
    another width."""
    spec = TableSpec.shaped("rotation", 15.0, 1.0)
    values = np.zeros((*spec.shape[:-1], 11))
    path = tmp_path / "concave.npy"
    np.save(path, values)
    table = lookup._read(path, spec)
    assert table is not None and table.values.shape[-1] == 11
    np.save(path, np.zeros((*spec.shape[:-1], 7)))
    assert lookup._read(path, spec) is None


def test_solver_source_enters_the_key(monkeypatch):
    before = cache_key(SMALL)
    monkeypatch.setattr(lookup, "solver_hash", lambda: "changed")
    assert cache_key(SMALL) != before


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("TACTILE_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_dir() == tmp_path / "tactile" / "lookup"
    monkeypatch.setenv("TACTILE_CACHE_DIR", str(tmp_path / "own"))
    assert cache_dir() == tmp_path / "own"


def test_bad_spec_names_the_field():
    with pytest.raises(ValueError, match="radius_nodes: must be an integer in"):
        TableSpec("rotation", radius_nodes=2)
    with pytest.raises(ValueError, match="mode: must be 'rotation' or 'translation'"):
        TableSpec("spin")


def test_a_known_friction_reads_a_slice_and_the_derivatives_are_the_interpolants(tmp_path):
    """All queries at one ``mu`` go through the table interpolated along ``mu`` once: the
    same numbers, to rounding; the derivatives are those of the interpolating polynomial,
    and the values read with them are the values (to rounding: other matrix products)."""
    table = load_table(SMALL, directory=tmp_path)
    rng = np.random.default_rng(3)
    x = np.stack([rng.uniform(0.01, 0.38, 30), np.full(30, 0.23), rng.uniform(0.01, 0.55, 30)], 1)
    spread = x.copy()
    spread[0, 1] = np.nextafter(0.23, 1.0)  # one query off: the full 64-node stencils
    assert np.allclose(table.interpolate_points(x)[1:], table.interpolate_points(spread)[1:],
                       rtol=1e-13, atol=1e-15)  # fmt: skip
    for pts in (x, spread):
        values, grad = table.gradient_points(pts)
        assert np.allclose(values, table.interpolate_points(pts), rtol=1e-14, atol=1e-15)
        h = 1e-6
        for a in range(3):
            e = np.zeros(3)
            e[a] = h
            fd = (table.interpolate_points(pts + e) - table.interpolate_points(pts - e)) / (2 * h)
            # (to the slope jumps between the coarse grid's cells)
            assert np.allclose(grad[:, a], fd, rtol=1e-4, atol=1e-6 * np.abs(fd).max(axis=0))


def test_a_scaled_grid_has_that_many_times_the_intervals_and_1_is_the_standard():
    from tactile.estimation.lookup import scaled_spec

    for mode in ("rotation", "translation"):
        assert scaled_spec(mode, 1.0) == TableSpec(mode)  # the same cache key
        std, half = TableSpec(mode), scaled_spec(mode, 0.5)
        assert (half.radius_max, half.mu_max, half.control_max) == (
            std.radius_max, std.mu_max, std.control_max)  # fmt: skip
        assert (half.radius_nodes, half.control_nodes) == (26, 101)
        assert scaled_spec(mode, 2.0).shape[:3] == (101, 51, 401)
    with pytest.raises(ValueError, match="resolution: must be > 0"):
        scaled_spec("rotation", 0.0)
    # too coarse for an axis: it keeps the 4 nodes of a stencil
    assert scaled_spec("rotation", 0.05).shape[:3] == (4, 4, 11)
    assert scaled_spec("rotation", 0.25, 15.0).shape[:4] == (4, 4, 13, 6)


@pytest.mark.parametrize("gradient", [False, True])
def test_a_query_next_to_a_nan_node_takes_its_first_move_that_holds(gradient):
    """The stencil moves of :meth:`Table._interpolate`, against trying every move of
    ``_SHIFTS`` in order for each query alone: the first whose value is not NaN (none:
    its own stencil's). A synthetic four-dimensional table, smooth, NaN past a fold
    that comes sooner at larger ``m`` and ``L/L_w``."""
    from tactile.estimation.lookup import _SHIFTS, Table

    spec = TableSpec("rotation", radius_nodes=9, mu_nodes=5, control_nodes=21,
                     distance_nodes=8, taper=3.0)  # fmt: skip
    m, mu, c, d = np.meshgrid(*spec.axes, indexing="ij")
    values = np.stack([np.sin(m + c) * (1 + mu), np.cos(c * d), m * c + d, np.exp(-c)], -1)
    values[c > 1.6 - m - d] = np.nan
    table = Table(spec, values)
    rng = np.random.default_rng(11)
    x = rng.uniform(0, 1, (300, 4)) * [a[-1] for a in spec.axes]
    got = table._interpolate(x, gradient=gradient)
    hi, n, inv_step = table._layout()
    u = x * inv_step
    i = np.minimum(np.maximum(u.astype(np.int64) - 1, 0), n - 4)
    t = u - i
    moved = 0
    for q in range(len(x)):
        for move in [np.zeros(4, dtype=np.int64), *_SHIFTS[4]]:
            if np.any(i[q] - move < 0):
                continue
            want = table._stencils(i[q : q + 1] - move, t[q : q + 1] + move, gradient)
            if not np.isnan(want[0][0, 0]):
                moved += bool(move.any())
                break
        else:
            want = table._stencils(i[q : q + 1], t[q : q + 1], gradient)
        for g, w in zip(got, want, strict=True):
            if g is not None:
                scale = np.nanmax(np.abs(w), initial=0.0)
                np.testing.assert_allclose(g[q], w[0], rtol=0, atol=1e-13 * scale)
                assert np.array_equal(np.isnan(g[q]), np.isnan(w[0]))
    nan = np.isnan(got[0][:, 0]).sum()
    assert moved >= 20 and nan >= 20, (moved, nan)  # both kinds of query were tried


@pytest.mark.parametrize("curvature", [0.5, 5.0, -2.0])
def test_a_shaped_table_build_s_progress_ends_at_its_total(curvature):
    """Each trace advances the build's progress by its controls: 0.5 (every first touch
    slides toward the base), 5 (some do) and -2 (none do) trace 2, 3 and 1 times."""
    import dataclasses
    import io

    from tactile.progress import Progress

    spec = dataclasses.replace(TableSpec.shaped("rotation", curvature=curvature),
                               radius_nodes=4, mu_nodes=4, control_nodes=5, control_max=0.3,
                               distance_nodes=4)  # fmt: skip
    progress = Progress("table", 0, stream=io.StringIO(), enabled=False)
    build_table(spec, progress)
    assert (progress.done, progress.total) == ({0.5: 10, 5.0: 15, -2.0: 5}[curvature],) * 2
