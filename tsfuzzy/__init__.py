"""tsfuzzy: the LMI conditions of Mozelli and Campos' new PDC law for TS fuzzy models.

Modules
-------
models      Takagi-Sugeno models (section 2)
polytope    the exact polytope of membership derivatives (eq. exact_poly)
lmis        the LMI blocks of Theorems 1 and 2 and of the baselines
designs     the designs, their result objects and certificates
examples    the models of the paper's numerical examples
regions     feasibility grids and frontiers over a parameter plane (section 3.1.1)
plots       plotting helpers for the chapters (each takes and returns an ``ax``)
local       the local conditions of Theorem 3 (section 3.2)
simulation  closed-loop simulation with the exact algebraic loop of L(hdot)
doa         the domain-of-attraction estimate Omega*(1) and the audit of local designs
ensemble    many initial states at once: the transient and the true domain of attraction
readings    readings of a printed local design: which variant of Theorem 3 produced it
search      systematic searches of the design parameters (alpha, phi, mu)
solvers     the same conditions posed for another cvxpy solver (a second opinion)
verdicts    the verdict words of the book's claims, from their evidence
"""

from . import (
    doa,
    ensemble,
    examples,
    lmis,
    local,
    plots,
    readings,
    regions,
    search,
    simulation,
    solvers,
    verdicts,
)
from .designs import (
    DecreaseCheck,
    Design,
    check_decrease,
    clear_problem_cache,
    design_flf_nullsum,
    design_global,
    design_quadratic,
    evaluate_blocks,
)
from .local import LocalDesign, design_local
from .models import TSModel
from .polytope import derivative_vertices, symmetric_vertex_count

__version__ = "0.1.0"

__all__ = [
    "DecreaseCheck",
    "Design",
    "LocalDesign",
    "TSModel",
    "check_decrease",
    "clear_problem_cache",
    "derivative_vertices",
    "design_flf_nullsum",
    "design_global",
    "design_local",
    "design_quadratic",
    "doa",
    "ensemble",
    "evaluate_blocks",
    "examples",
    "lmis",
    "local",
    "plots",
    "readings",
    "regions",
    "search",
    "simulation",
    "solvers",
    "symmetric_vertex_count",
    "verdicts",
]
