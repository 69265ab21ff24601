"""Tests of :mod:`tsfuzzy.paper.verdicts`: every branch of the verdict helper is reachable."""

import numpy as np
import pytest

from tsfuzzy.paper import verdicts


@pytest.mark.parametrize(
    "holds,difference,word",
    [
        (True, False, "reproduced"),
        (True, True, "reproduced with a difference"),
        (False, False, "not reproduced"),
        (False, True, "not reproduced"),
        (np.bool_(True), False, "reproduced"),
        (np.float64(1.0) < 0, False, "not reproduced"),
    ],
)
def test_words(holds, difference, word):
    assert verdicts.verdict(holds, difference=difference) == word
    assert word in verdicts.VERDICTS


@pytest.mark.parametrize("bad", [1, 0.0, "yes", None, np.array([True])])
def test_non_bool_is_rejected(bad):
    with pytest.raises(TypeError, match="holds"):
        verdicts.verdict(bad)
    with pytest.raises(TypeError, match="difference"):
        verdicts.verdict(True, difference=bad)


@pytest.mark.parametrize("holds,refuted,word", [
    (False, True, "refuted"),
    (True, True, "reproduced"),  # a claim that holds is never refuted
    (False, False, "not reproduced"),
])
def test_refuted_is_a_measured_contradiction(holds, refuted, word):
    assert verdicts.verdict(holds, refuted=refuted) == word
    assert word in verdicts.VERDICTS


def test_five_words():
    assert verdicts.VERDICTS == ("reproduced", "reproduced with a difference",
                                 "not reproduced", "refuted", "not checked")
    with pytest.raises(TypeError, match="refuted"):
        verdicts.verdict(False, refuted="yes")
