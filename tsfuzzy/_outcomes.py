"""The solve-and-certify layer's own vocabulary: the verdict words, the acceptance margin,
and the outcome of the Farkas check.

The private solve layer (``tsfuzzy._solve``, ``tsfuzzy._certify``) decides every design
in these words; the public result objects (:mod:`tsfuzzy.results`) re-export them, so that
nothing below the designs imports a design's module.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = [
    "DESIGN_VERDICTS",
    "FEASIBLE",
    "INFEASIBLE",
    "MARGIN_TOL",
    "NO_MARGIN",
    "RATIONAL",
    "ROUNDING",
    "RULED_OUT",
    "UNDECIDED",
    "FarkasCertificate",
]

#: A global design is feasible iff every strict block's largest eigenvalue (the block
#: normalised) is proven ``< -MARGIN_TOL max(1, ||x||_inf)``; a bounded Farkas
#: certificate decides *no_margin* iff it proves ``eps <= MARGIN_TOL`` on the same
#: blocks: the two are complementary.
#: Both compare the blocks normalised by powers of two (``tsfuzzy._solve.normalise``):
#: the margin is relative, the same on every model and under any power-of-two scaling
#: (Theorem 3's log det form, posed as given, compares its blocks as they are).
MARGIN_TOL = 1e-9
#: Verdict of a design whose numbers pass the numpy re-evaluation of every block.
FEASIBLE = "feasible"
#: Verdict of a design whose solver's multipliers pass the Farkas check: no decision
#: variables satisfy the blocks.
INFEASIBLE = "infeasible"
#: Verdict of a design whose multipliers pass the bounded Farkas check: no decision
#: variables give the strict blocks a margin above ``eps <= MARGIN_TOL``
#: (``FarkasCertificate.eps``), which *feasible* needs; it does not say that no point
#: satisfies the blocks at all.
NO_MARGIN = "no_margin"
#: Verdict of a design that neither certificate decides.
UNDECIDED = "undecided"
#: How a certificate is proven (``FarkasCertificate.proof``): floating point with proven
#: rounding bounds (``tsfuzzy._certify``), ...
ROUNDING = "rounding bounds"
#: ... or exact rational arithmetic on the given floats (``tsfuzzy._rational``).
RATIONAL = "exact rationals"
#: The four verdicts of a design, in this order.
DESIGN_VERDICTS = (FEASIBLE, INFEASIBLE, NO_MARGIN, UNDECIDED)
#: The verdicts that rule a design out, each by a proof: no solution at all
#: (*infeasible*), or none with the margin *feasible* needs (*no_margin*).
RULED_OUT = (INFEASIBLE, NO_MARGIN)

@dataclass(frozen=True)
class FarkasCertificate:
    """Outcome of the Farkas check of an infeasibility (``tsfuzzy._certify.farkas``).

    Two kinds of proof are built from the solver's dual multipliers ``Z_k`` of the
    block constraints (chapter 1 derives both; ``tsfuzzy._certify`` states every bound):
    an *exact* certificate, multipliers within a proven distance of an exact solution
    of ``sum_k <Z_k, F_kj> = 0`` and proven positive definite beyond it, so that no
    decision variables satisfy the blocks; and a *bounded* one, proven positive
    semidefinite multipliers whose residuals bound, by weak duality on the box
    ``|x_j| <= 1``, the margin any point can reach.

    Attributes
    ----------
    certified : bool
        True if the check proves its kind's statement: no solution at all
        (``"exact"``, the verdict *infeasible*) or none with a margin above ``eps``
        (``"bounded"``, the verdict *no_margin*).
    message : str
        Why the check did not prove it (``""`` if it did).
    blocks : int
        Number of blocks whose multipliers the certificate uses (the others are zero).
    min_eig : float
        Smallest eigenvalue of the projected multipliers, normalised to total trace 1
        (``nan`` if none were formed, and for ``proof == "exact rationals"``, whose
        semidefiniteness is proven by exact elimination instead).
    residual : float
        ``||sum_k <Z_k, F_kj>||`` over the coordinates ``j`` after the projection.
    delta : float
        Bound on the distance from the projected multipliers to an exact certificate;
        ``min_eig`` must exceed it (plus rounding). ``nan`` for exact rationals (the
        multipliers are the certificate).
    dependencies : int
        Directions of the decision coordinates that change no block: those named by
        exact algebra, and for exact rationals also those the exact rank finds.
    constant : float
        Lower bound of ``sum_k <Z_k, F_k0>`` (must be ``>= 0``; ``nan`` when the
        blocks have no constant term, as the global designs; for exact rationals a
        float below the exact value).
    reduced : bool
        Whether the certificate holds for the blocks restricted to the range of the
        solver's multipliers (``V_k' F_k V_k``, see ``tsfuzzy._certify``), which is the
        case when those multipliers are singular.
    multipliers : tuple of (label, (s, s) ndarray)
        The certificate's multipliers ``Z_k``, one per block in the order of
        :func:`tsfuzzy.evaluate_blocks` (zero for blocks outside the support),
        normalised to total trace 1; empty unless ``certified``.
    kind : {"exact", "bounded", ""}
        ``"exact"``: the blocks have no solution at all (``min_eig``, ``delta``,
        ``sigma_min`` are its numbers when ``proof`` is ``"rounding bounds"``); ``"bounded"``: no ``x`` makes every strict block
        ``<= -eps ||x||_inf I`` (weak duality on the box, homogeneous
        blocks), with ``eps`` at most the acceptance margin, so it is the exact
        opposite of a feasible verdict (the design's verdict is then *no_margin*);
        ``""`` when nothing is certified.
    proof : {"rounding bounds", "exact rationals", ""}
        What the certificate rests on: floats with proven bounds of their rounding
        (both kinds), or exact rational arithmetic on the given floats (kind
        ``"exact"``), for systems whose coefficients are exact
        (``Coefficients.exact``) where the floating-point certificate cannot decide
        (a coefficient map that is singular or nearly so).
    eps : float
        The bounded certificate's proven bound (``nan`` if none was formed; also
        reported, as an upper bound of the margin any point of the box can reach, when
        it is not small enough to decide).
    sigma_min : float
        The proven lower bound of the smallest singular value of the coefficient map
        used by the exact certificate (``nan`` if not reached).

    Examples
    --------
    >>> import tsfuzzy as tsf
    >>> from tsfuzzy.paper import examples
    >>> d = tsf.design_quadratic(examples.stabilization_example(10.0, 2.0))
    >>> d.verdict, d.infeasibility.certified
    ('infeasible', True)
    >>> bool(d.infeasibility.min_eig > d.infeasibility.delta)
    True
    """

    certified: bool
    message: str = ""
    blocks: int = 0
    min_eig: float = float("nan")
    residual: float = float("nan")
    delta: float = float("nan")
    dependencies: int = 0
    constant: float = float("nan")
    reduced: bool = False
    multipliers: tuple = field(default=(), repr=False)
    kind: str = ""
    proof: str = ""
    eps: float = float("nan")
    sigma_min: float = float("nan")

    @property
    def ok(self) -> bool:
        """The result vocabulary's pass/fail: ``certified``."""
        return self.certified

    @property
    def n_blocks(self) -> int:
        """The result vocabulary's name of ``blocks`` (a count)."""
        return self.blocks

    @property
    def n_dependencies(self) -> int:
        """The result vocabulary's name of ``dependencies`` (a count)."""
        return self.dependencies
