"""Verdict words for the book's claims: one place that turns evidence into a word.

Every claim the book checks (the rows of the reproduction report, the errata, the
chapters' conclusions) ends in one of four words. Chapters compute the evidence, call
:func:`verdict`, glue the word it returns, and assert the word their prose states, so a
change in the computation fails the notebook instead of leaving the prose wrong. The
words are the four constants below; nothing else in the book spells them.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DIFFERENCE", "NOT_CHECKED", "NOT_REPRODUCED", "REPRODUCED", "VERDICTS",
           "verdict"]

#: The claim holds as the paper states it.
REPRODUCED = "reproduced"
#: The claim holds with a difference that the book states.
DIFFERENCE = "reproduced with a difference"
#: The evidence contradicts the claim.
NOT_REPRODUCED = "not reproduced"
#: The book does not check the claim.
NOT_CHECKED = "not checked"
#: The four verdict words, in this order.
VERDICTS = (REPRODUCED, DIFFERENCE, NOT_REPRODUCED, NOT_CHECKED)


def verdict(holds: bool, *, difference: bool = False) -> str:
    """The verdict word for a claim, from the evidence for it.

    Parameters
    ----------
    holds : bool
        Whether the evidence supports the claim (numpy booleans are accepted).
    difference : bool, optional
        Whether it holds only with a difference the book states (another baseline, a
        number that differs from the paper's, a restated theorem). Ignored when the
        claim does not hold.

    Returns
    -------
    str
        :data:`REPRODUCED`, :data:`DIFFERENCE` or :data:`NOT_REPRODUCED`.

    Examples
    --------
    >>> verdict(True)
    'reproduced'
    >>> verdict(True, difference=True)
    'reproduced with a difference'
    >>> verdict(2.27 > 2.5)
    'not reproduced'
    """
    for name, value in (("holds", holds), ("difference", difference)):
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"{name} must be a bool, got {type(value).__name__}")
    if not holds:
        return NOT_REPRODUCED
    return DIFFERENCE if difference else REPRODUCED
