"""Length-dependent detachment (Figs. 10, 11, 13): computed values and claims from data."""

import copy
import math

import numpy as np
import pytest

from tactile.mechanics.continuation import Options
from tactile.mechanics.drive import Rotation, Translation
from tactile.mechanics.quasistatic import ContactProblem, sweep
from tactile.reproduce import detachment as det

FIG = {f.name: f for f in det.FIGURES}


def _paper(mode):
    return [
        det.compute_transition(det.Transition(mode, m, mu))
        for mu in det.FRICTIONS
        for m in det.RADII
    ]


@pytest.fixture(scope="module")
def paper_rotation():
    """Fold states of the paper's four rotation cases (about 0.1 s)."""
    return _paper("rotation")


@pytest.fixture(scope="module")
def paper_translation():
    """The long translation branches of the paper's four cases (about 0.3 s)."""
    return _paper("translation")


# -- computed values ---------------------------------------------------------------------


def test_rotation_transition_in_paper_range_and_bisection_agrees():
    r = det.compute_transition(det.Transition("rotation", 0.1, 0.0, bisect=True))
    assert 1.0 <= r["transition_length"] <= 2.5
    assert abs(r["bisection"] - r["transition_length"]) <= det.BISECT_TOL
    # Just below the transition the whisker pulls off, just above it slips off.
    below = sweep(ContactProblem(Rotation(0.1), r["transition_length"] - 1e-3, 0.0))
    above = sweep(ContactProblem(Rotation(0.1), r["transition_length"] + 1e-3, 0.0))
    assert below.detachment.kind == "pull-off"
    assert above.detachment.kind == "slip-off"
    assert above.detachment.control == pytest.approx(r["fold_control"], abs=1e-12)


def test_branch_derived_critical_controls_match_full_sweeps():
    r = det.compute_branch(det.Branch("rotation", 0.5, 0.2))
    near = r["direct_length"] < det.BRANCH_LENGTH
    assert np.all(r["direct_success"])
    assert np.max(np.abs(r["direct_control"][near] - r["direct_branch"][near])) < 1e-9
    slip = r["kind"] == "slip-off"
    assert slip.any() and not slip[0]
    assert np.all(np.diff(slip.astype(int)) >= 0)  # pull-off, then slip-off
    assert np.all(r["critical"][slip] == r["fold_control"])
    assert np.all(np.diff(r["critical"][~slip]) > 0)  # longer whiskers detach later


def test_large_post_slips_off_at_every_length():
    r = det.compute_transition(det.Transition("rotation", 1.0, 0.0, bisect=True))
    assert r["always_slip"] and r["transition_length"] < 1.0
    assert r["bisection"] == det.BISECT_BRACKET[0]
    res = sweep(ContactProblem(Rotation(1.0), 1.0 + 1e-3, 0.0))
    assert res.detachment.kind == "slip-off"


def test_translation_never_folds_and_matches_the_library_where_both_exist(paper_translation):
    for r in paper_translation:
        assert not r["scale_free_fold"] and r["scale_free_success"]
        assert r["checked_to"] > det.PAPER_TRANSLATION_BOUND
        assert r["scale_free_min_slope"] > 0.5  # d ln d / d ln s_c: far from a fold
    r = paper_translation[-1]  # m = 0.5, mu = 0.2
    lib = sweep(
        ContactProblem(Translation(r["radius"]), 100.0, r["mu"]),
        options=Options(step_max=det.LONG_STEP_MAX),
    )
    k = list(r["scale_free_length"]).index(100.0)
    assert lib.detachment.kind == "pull-off"
    assert r["scale_free_control"][k] == pytest.approx(lib.detachment.control, rel=1e-9)
    # Self-similar limit: d / s_c tends to a constant that depends on mu only.
    ratios = {x["mu"]: [] for x in paper_translation}
    for x in paper_translation:
        ratios[x["mu"]].append(x["scale_free_ratio_end"])
    for values in ratios.values():
        assert np.ptp(values) < 1e-5


def test_force_decomposition():
    f = det.slipoff_forces(-3.0, 4.0, 0.3, (2.0, 1.0))
    for axis in ("base", "chord"):
        assert f[f"axial_{axis}"] ** 2 + f[f"shear_{axis}"] ** 2 == pytest.approx(25.0)
    along = det.slipoff_forces(-2.0, -1.0, 0.0, (2.0, 1.0))  # pushes back along the chord
    assert along["axial_chord"] == pytest.approx(math.sqrt(5.0))
    assert along["shear_chord"] == pytest.approx(0.0, abs=1e-15)
    assert det.buckling_load(2.0) == pytest.approx(math.pi**2 / 16.0)


# -- claims come from the data ------------------------------------------------------------


def _claim(rows, fragment):
    return next(c for c in rows if fragment in c.quote)


def test_range_claim_follows_the_data(paper_rotation):
    rows = det._fig11_claims(paper_rotation)
    claim = _claim(rows, "range 1.0-2.5")
    assert claim.holds is True
    assert "1.662" in claim.ours
    changed = copy.deepcopy(paper_rotation)
    changed[0]["transition_length"] = 3.0  # m = 0.1, mu = 0
    claim2 = _claim(det._fig11_claims(changed), "range 1.0-2.5")
    assert claim2.holds is False
    assert "3.000" in claim2.ours and claim2.ours != claim.ours


def test_friction_claim_follows_the_data(paper_rotation):
    claim = _claim(det._fig11_claims(paper_rotation), "approximately 20%")
    assert claim.holds is True
    changed = copy.deepcopy(paper_rotation)
    for r in changed:
        if r["mu"] == 0.2:
            r["transition_length"] *= 1.5
    assert _claim(det._fig11_claims(changed), "approximately 20%").holds is False


def test_translation_claim_follows_the_data(paper_translation):
    claim = _claim(det._fig11_claims(paper_translation), "3e5")
    assert claim.holds is True and "no transition" in claim.ours
    folded = copy.deepcopy(paper_translation)
    folded[1]["scale_free_fold"] = True
    claim2 = _claim(det._fig11_claims(folded), "3e5")
    assert claim2.holds is False and "folds" in claim2.ours


def test_buckling_claims_follow_the_data(paper_rotation, paper_translation):
    rows = det._fig13_claims(paper_rotation + paper_translation)
    rot = _claim(rows, "rotation mode")
    assert "(chord, l = |p - b|)" in rot.ours
    # Put every slip-off force exactly at the chord's buckling load: the claim then holds.
    exact = copy.deepcopy(paper_rotation)
    for r in exact:
        r["state_axial_chord"] = float(det.buckling_load(r["state_chord_length"]))
    rot2 = _claim(det._fig13_claims(exact + paper_translation), "rotation mode")
    assert rot2.holds is True and "1.00, 1.00, 1.00, 1.00" in rot2.ours
    assert _claim(rows, "translation mode").holds is True


def test_missing_case_gives_one_not_assessable_row(paper_rotation):
    rows = det._fig13_claims(paper_rotation[:2])
    assert len(rows) == 1 and rows[0].holds is None and "no case" in rows[0].note


def test_tables_have_equal_columns(paper_rotation, paper_translation):
    results = paper_rotation + paper_translation
    for tables in (FIG["fig11"].tables(results), FIG["fig13"].tables(results)):
        for name, table in tables.items():
            assert len({len(v) for v in table.values()}) == 1, name


def test_registry_shares_the_transition_cases():
    assert FIG["fig11"].cases == FIG["fig13"].cases
    assert FIG["fig11"].compute is FIG["fig13"].compute
    paper = [c for c in FIG["fig11"].cases if c.mode == "rotation" and c.radius in det.RADII]
    assert len(paper) == 4 and all(c.bisect for c in paper)
