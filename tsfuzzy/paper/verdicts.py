"""Verdict words for the book's claims: one place that turns evidence into a word.

Every claim the book checks (the rows of the reproduction report, the errata, the
chapters' conclusions) ends in one of five words. Chapters compute the evidence, call
:func:`verdict`, glue the word it returns, and assert the word their prose states, so a
change in the computation fails the notebook instead of leaving the prose wrong. The
words are the five constants below; nothing else in the book spells them.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DIFFERENCE", "NOT_CHECKED", "NOT_REPRODUCED", "REFUTED", "REPRODUCED",
           "VERDICTS", "verdict"]

#: The claim holds as the paper states it.
REPRODUCED = "reproduced"
#: The claim holds with a difference that the book states.
DIFFERENCE = "reproduced with a difference"
#: The book tried and could not reproduce the claim (its numbers or objects do not
#: match), without measuring it to be false.
NOT_REPRODUCED = "not reproduced"
#: The book measured a contradiction: the claim, as stated, is false.
REFUTED = "refuted"
#: The book does not check the claim (nothing to compare with, or not implemented).
NOT_CHECKED = "not checked"
#: The five verdict words, in this order.
VERDICTS = (REPRODUCED, DIFFERENCE, NOT_REPRODUCED, REFUTED, NOT_CHECKED)


def verdict(holds: bool, *, difference: bool = False, refuted: bool = False) -> str:
    """The verdict word for a claim, from the evidence for it.

    Parameters
    ----------
    holds : bool
        Whether the evidence supports the claim (numpy booleans are accepted).
    difference : bool, optional
        Whether it holds only with a difference the book states (another baseline, a
        number that differs from the paper's, a restated theorem). Ignored when the
        claim does not hold.
    refuted : bool, optional
        Whether, when the claim does not hold, the evidence is a measured contradiction
        (:data:`REFUTED`) rather than a failure to match (:data:`NOT_REPRODUCED`).
        Ignored when the claim holds.

    Returns
    -------
    str
        :data:`REPRODUCED`, :data:`DIFFERENCE`, :data:`NOT_REPRODUCED` or
        :data:`REFUTED`.

    Examples
    --------
    >>> verdict(True)
    'reproduced'
    >>> verdict(True, difference=True)
    'reproduced with a difference'
    >>> verdict(2.27 > 2.5)
    'not reproduced'
    >>> verdict(False, refuted=True)
    'refuted'
    """
    for name, value in (("holds", holds), ("difference", difference),
                        ("refuted", refuted)):
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"{name} must be a bool, got {type(value).__name__}")
    if not holds:
        return REFUTED if refuted else NOT_REPRODUCED
    return DIFFERENCE if difference else REPRODUCED
