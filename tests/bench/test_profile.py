"""``tactile bench profile``: every kind of time is accounted for once, the residual
evaluations are found, and a workload runs in its own interpreter. Times are never
asserted."""

from __future__ import annotations

import math
import os

import pytest

from tactile.bench import profile
from tactile.mechanics.kernels import compiled


@pytest.mark.parametrize(("key", "kind"), [
    (("<frozen importlib._bootstrap>", 1, "_find_and_load"), "imports"),
    ((os.path.join("x", "tactile", "mechanics", "quasistatic.py"), 1, "<module>"), "imports"),
    (("~", 0, "<built-in method numpy.array>"), "allocation"),
    (("~", 0, "<method 'copy' of 'numpy.ndarray' objects>"), "allocation"),
    (("~", 0, "<method 'reduce' of 'numpy.ufunc' objects>"), "numpy"),
    ((os.path.join("x", "numpy", "linalg", "_linalg.py"), 1, "solve"), "numpy"),
    ((os.path.join("x", "numpy", "_core", "shape_base.py"), 1, "stack"), "allocation"),
    ((os.path.join("x", "scipy", "optimize", "x.py"), 1, "f"), "numpy"),
    ((os.path.join("x", "tactile", "mechanics", "kernels.py"), 1, "conical_steps"), "compiled"),
    ((os.path.join("x", "tactile", "mechanics", "kernels.py"), 1, "compiled"), "tactile"),
    ((os.path.join("x", "tactile", "simulate.py"), 1, "_multi"), "tactile"),
    (("~", 0, "<built-in method math.cos>"), "other"),
    ((os.path.join("x", "dataclasses.py"), 1, "replace"), "other"),
])  # fmt: skip
def test_each_function_is_one_kind(key, kind):
    assert profile._kind(key) == kind


def test_a_workloads_shares_add_up_and_its_residuals_are_counted():
    row = profile.profile_workload("table", profile.QUICK)
    assert set(row["shares"]) == set(profile.KINDS)
    assert math.isclose(sum(row["shares"].values()), 1.0, rel_tol=1e-9)
    assert row["evaluations"] > 0 and 0.0 < row["residual"] <= 1.0
    if compiled("conical_steps") is not None:
        assert row["shares"]["compiled"] > 0.0
    assert row["cold_s"] > 0.0 and row["warm_s"] > 0.0 and row["units"].endswith("x state")


def test_the_benchmark_runs_each_workload_in_its_own_interpreter(monkeypatch):
    monkeypatch.setattr(profile, "WORKLOADS", {"whisk": profile.WORKLOADS["whisk"]})
    doc = profile.profile_benchmark(profile.QUICK, quick=True)
    (row,) = doc["rows"]
    assert row["key"] == "whisk" and row["evaluations"] > 0
    assert 0.0 < row["cold_imports"] < 1.0  # a fresh interpreter imports the solvers
    text = profile.format_report(doc)
    assert "Where the time goes" in text and "\nwhisk " in text
