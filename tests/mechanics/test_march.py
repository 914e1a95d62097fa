"""The batched march's own contract (its agreement with the simulator is in
tests/estimation/test_exact_model.py)."""

from __future__ import annotations

import numpy as np
import pytest

from tactile.errors import TactileInputError
from tactile.mechanics.march import FLAGS, march

ANGLES = np.linspace(0.0, 0.5, 41)
WHISK = np.stack([0 * ANGLES, 0 * ANGLES, ANGLES], axis=1)


def test_free_frames_are_zero_and_contact_frames_are_loaded():
    res = march(WHISK, [[0.6, 0.2], [0.6, -0.2], [0.6, 2.0]], 0.05, 0.2)
    assert list(res.flag) == [0, 0, 0] and list(res.flagged_at) == [len(ANGLES)] * 3
    left, right, far = res.phase
    assert not far.any() and not np.any(res.m[2])  # never reached: free throughout
    touched = np.flatnonzero(left)
    assert touched.size and np.all(left[touched[0] :] == 1)  # slides on from the touch
    assert np.all(res.m[0, : touched[0]] == 0) and np.all(res.m[0, touched] < 0)
    assert not right.any()  # the whisker turns away from the post on its right


def test_a_post_met_at_the_first_frame_is_flagged_from_it():
    res = march(WHISK, [[0.5, 0.0]], 0.05, 0.0)
    assert FLAGS[int(res.flag[0])].startswith("the undeformed whisker meets the disk")
    assert res.flagged_at[0] == 0 and np.isnan(res.m[0]).all()


@pytest.mark.parametrize(("args", "words"), [
    ((np.zeros((3, 2)), [[0.5, 0.1]], 0.05, 0.0), "base: must be finite with shape"),
    ((WHISK, [0.5, 0.1], 0.05, 0.0), "centre: must be finite with shape (k, 2)"),
    ((WHISK, [[0.5, 0.1]], 0.0, 0.0), "radius: must be finite and > 0"),
    ((WHISK, [[0.5, 0.1]], 0.05, -0.1), "mu: must be finite and >= 0"),
])  # fmt: skip
def test_bad_input_names_the_field(args, words):
    with pytest.raises(TactileInputError, match=words.replace("(", r"\(").replace(")", r"\)")):
        march(*args)
