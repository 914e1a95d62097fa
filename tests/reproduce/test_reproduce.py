"""The paper reproduction: tables against the reference path, computed claims, the
committed REPRODUCTION.md, atomic writes and the CLI's input errors."""

import csv
import dataclasses
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from tactile import cli, fileio
from tactile.cluster import Engine
from tactile.mechanics.reference import reference_state
from tactile.reproduce import Claim, Figure, load_figures, loads, runner

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIG = {f.name: f for f in loads.FIGURES}


def _read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _reduced(name, cases):
    return dataclasses.replace(FIG[name], cases=tuple(cases))


@pytest.fixture(scope="module")
def energy_results():
    """The twelve histories behind Figs. 6-8 (fast: about 0.3 s)."""
    return [loads.compute_history(c) for c in FIG["fig06"].cases]


# -- tables match the independent reference path ------------------------------------------


def test_fig04_csv_matches_reference_state(tmp_path):
    cases = [
        loads.HistoryCase("translation", 0.5, 0.2, n_reference=2),
        loads.HistoryCase("rotation", 0.1, 0.2, n_reference=2),
    ]
    report = runner.run_reproduction(tmp_path, figures=[_reduced("fig04", cases)])
    assert report.success, report.message
    rows = _read_csv(tmp_path / "fig04_reference.csv")
    assert len(rows) == 4
    for row in rows:
        assert row["success"] == "true"
        ref = reference_state(
            row["mode"], float(row["m"]), float(row["mu"]), 3.0, float(row["control"])
        )
        assert ref.success
        for key in ("Fx", "Fy", "M", "normal_force", "friction_force", "contact_arc_length"):
            assert abs(float(row[f"{key}_fast"]) - getattr(ref, key)) < 1e-8, key
            assert abs(float(row[f"{key}_reference"]) - getattr(ref, key)) < 1e-8, key
            diff = float(row[f"{key}_fast"]) - float(row[f"{key}_reference"])
            assert float(row[f"{key}_difference"]) == pytest.approx(diff, abs=1e-15)
    # The plotted curves too: a few traced slide states, checked at their own controls.
    curves = [r for r in _read_csv(tmp_path / "fig04_curves.csv") if r["phase"] == "slide"]
    for row in curves[10::60][:3]:
        ref = reference_state(
            row["mode"], float(row["m"]), float(row["mu"]), 3.0, float(row["control"])
        )
        for key in ("Fx", "Fy", "M", "strain_energy"):
            assert abs(float(row[key]) - getattr(ref, key)) < 1e-8, key


def test_energy_tables_are_the_histories(energy_results):
    table = FIG["fig08"].tables(energy_results)["fig08_dissipation_ratio"]
    ratio = np.array(table["dissipation_ratio"])
    work = np.array(table["work"])
    assert np.all(work > 0)
    np.testing.assert_allclose(ratio, np.array(table["dissipated"]) / work, rtol=1e-15)
    frictionless = np.array(table["mu"]) == 0.0
    assert np.max(np.abs(ratio[frictionless])) < 1e-5  # W = U without friction


# -- claims come from computed values --------------------------------------------------------


def test_claims_follow_the_computed_numbers(energy_results):
    claims = FIG["fig06"].claims(energy_results)
    twice = claims[0]
    assert isinstance(twice, Claim) and twice.holds is True
    big = next(
        r for r in energy_results if (r["mode"], r["radius"], r["mu"]) == ("translation", 0.5, 0.2)
    )
    small = next(
        r for r in energy_results if (r["mode"], r["radius"], r["mu"]) == ("translation", 0.1, 0.0)
    )
    assert f"x{big['work'][-1] / small['work'][-1]:.2f}" in twice.ours
    # Halve the large obstacle's work: the row must change and fail.
    perturbed = [dict(r, work=0.5 * r["work"]) if r is big else r for r in energy_results]
    changed = FIG["fig06"].claims(perturbed)[0]
    assert changed.ours != twice.ours and changed.holds is False and changed.note


def test_every_claim_is_complete(energy_results):
    rows = []
    for name in ("fig06", "fig07", "fig08"):
        rows += FIG[name].claims(energy_results)
    assert len(rows) >= 8
    for c in rows:
        assert c.section and c.quote and c.ours
        if c.holds is not True:
            assert c.note, c


def test_dissipation_claim_matches_the_fig08_table(energy_results):
    table = FIG["fig08"].tables(energy_results)["fig08_dissipation_ratio"]
    sel = [
        i
        for i, (mode, m, mu) in enumerate(zip(table["mode"], table["m"], table["mu"], strict=True))
        if (mode, m, mu) == ("translation", 0.5, 0.2)
    ]
    last = table["dissipation_ratio"][sel[-1]]
    claim = next(c for c in FIG["fig08"].claims(energy_results) if "m=0.5" in c.quote)
    assert f"{100 * last:.1f}%" in claim.ours


# -- the committed REPRODUCTION.md ---------------------------------------------------------


@pytest.mark.extended
def test_committed_reproduction_md_is_regenerated(tmp_path):
    report = runner.run_reproduction(tmp_path, engine=Engine("local"))
    assert report.success, report.message
    for fig in ("fig04", "fig05", "fig06", "fig07", "fig08", "fig09"):
        assert (tmp_path / f"{fig}.png").stat().st_size > 10_000
    fresh = (tmp_path / "REPRODUCTION.md").read_text()
    assert fresh == (ROOT / "REPRODUCTION.md").read_text()


def test_markdown_has_the_corrections_and_every_claim(energy_results):
    claims = FIG["fig08"].claims(energy_results)
    text = runner.render_markdown([(FIG["fig08"], ["fig08.png"])], claims)
    for heading in ("Eq. 3b", "Eq. 8f", "Boundary conditions in rotation", "Energy normalisation"):
        assert f"### {heading}" in text
    for c in claims:
        assert c.ours.replace("|", "\\|") in text
    assert text == runner.render_markdown([(FIG["fig08"], ["fig08.png"])], claims)


# -- atomic writes ---------------------------------------------------------------------------


def test_failed_csv_leaves_no_file(tmp_path):
    target = tmp_path / "t.csv"
    with pytest.raises(ValueError, match="differ in length"):
        fileio.write_csv(target, {"a": [1.0, 2.0], "b": [1.0]})
    assert list(tmp_path.iterdir()) == []
    fileio.write_csv(target, {"a": [1.0, 2.0]})
    before = target.read_text()
    with pytest.raises(ValueError):
        fileio.write_csv(target, {"a": [1.0], "b": []})
    assert target.read_text() == before and sorted(tmp_path.iterdir()) == [target]


def test_crash_while_saving_a_png_keeps_the_old_file(tmp_path, monkeypatch):
    from matplotlib.figure import Figure as MplFigure

    from tactile import figures

    target = tmp_path / "p.png"
    target.write_bytes(b"old")

    def broken(self, fname, **kw):
        pathlib.Path(fname).write_bytes(b"\x89PNG partial")
        raise OSError("disk full")

    monkeypatch.setattr(MplFigure, "savefig", broken)
    with pytest.raises(OSError, match="disk full"):
        figures.line_plot(target, [{"x": [0, 1], "y": [0, 1]}], "x", "y")
    assert target.read_bytes() == b"old"
    assert sorted(tmp_path.iterdir()) == [target]


def _boom(results, figs):
    raise RuntimeError("plot exploded")


def test_a_failing_figure_is_reported_and_others_are_written(tmp_path):
    good = _reduced("fig09", [loads.HistoryCase("translation", 0.1, 0.0)])
    bad = dataclasses.replace(good, name="figXX", plot=_boom)
    report = runner.run_reproduction(tmp_path, figures=[bad, good])
    assert not report.success and report.failed == ("figXX",)
    assert "plot exploded" in report.message
    assert (tmp_path / "fig09.png").exists()
    assert not any(p.name.startswith("figXX") and p.suffix == ".png" for p in tmp_path.iterdir())
    assert not any(p.name.endswith(".tmp") for p in tmp_path.iterdir())
    assert "figXX | **not produced**" in (tmp_path / "REPRODUCTION.md").read_text()


# -- the runner -------------------------------------------------------------------------------

CALLS = []


def _counting(case):
    CALLS.append(case)
    return {"x": np.array([float(case)])}


def _table(results):
    return {"t": {"x": [r["x"][0] for r in results]}}


def _noplot(results, figs):
    return None


def _noclaims(results):
    return []


def test_shared_cases_are_computed_once(tmp_path):
    a = Figure("figA", "a", (1, 2), _counting, _table, _noplot, _noclaims)
    b = Figure("figB", "b", (2, 3), _counting, _table, _noplot, _noclaims)
    CALLS.clear()
    report = runner.run_reproduction(tmp_path, figures=[a, b])
    assert report.success
    assert sorted(CALLS) == [1, 2, 3]
    assert [r["x"] for r in _read_csv(tmp_path / "figB_t.csv")] == ["2.0", "3.0"]


def test_progress_only_on_a_terminal(tmp_path):
    import io

    fig = _reduced("fig09", [loads.HistoryCase("translation", 0.1, 0.0)])
    quiet = io.StringIO()
    runner.run_reproduction(tmp_path, figures=[fig], stream=quiet)
    assert quiet.getvalue() == ""
    loud = io.StringIO()
    runner.run_reproduction(tmp_path, figures=[fig], stream=loud, progress=True)
    assert "1/1" in loud.getvalue()


def test_missing_optional_module_is_skipped(capsys):
    figs = load_figures(("loads", "no_such_module"))
    assert [f.name for f in figs] == ["fig04", "fig05", "fig06", "fig07", "fig08", "fig09"]
    assert "skipping tactile.reproduce.no_such_module" in capsys.readouterr().err


# -- the CLI -------------------------------------------------------------------------------


@pytest.mark.parametrize("jobs", ["0", "-2", "two"])
def test_cli_bad_jobs_exits_2(tmp_path, capsys, jobs):
    assert cli.main(["reproduce", "--out", str(tmp_path / "o"), "--jobs", jobs]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--jobs" in err
    assert not (tmp_path / "o").exists()


def test_cli_unwritable_out_exits_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert cli.main(["reproduce", "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out" in err


def test_only_the_figures_module_imports_matplotlib():
    offenders = [
        p.relative_to(ROOT).as_posix()
        for p in (ROOT / "tactile").rglob("*.py")
        if any(s in p.read_text() for s in ("import matplotlib", "from matplotlib"))
        and p.name != "figures.py"
    ]
    assert offenders == []
    code = (
        "import sys, tactile.reproduce.runner, tactile.reproduce.loads; "
        "print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
