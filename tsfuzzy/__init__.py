"""tsfuzzy: the LMI conditions of Mozelli and Campos' new PDC law for TS fuzzy models.

Modules, in the order the data flows
-------------------------------------
models        Takagi-Sugeno models (eq-ts-model) and blending
sector        exact TS models of a plant by sector nonlinearity (Tanaka and Wang, ch. 2)
polytope      the exact polytope of membership derivatives (eq-exact-poly)
lmis          every LMI block family: Theorems 1-3 and the baselines
methods       the registry of conditions: variables, blocks, recovery, labels
designs       the global designs (Theorem 2, eq-theo-suff, and two baselines), ``solver=``
specs         design specifications: decay rate, input, output and gain bounds (ch. 11)
local         the local design of Theorem 3 (eq-omega1, eq-qii, eq-qij, eq-xiuq, eq-lyapqf)
results       the result objects of designs and certificates
certificates  numpy re-evaluation of the blocks, the sampled decrease, the audit
simulation    closed-loop simulation with the exact algebraic loop of L(hdot)
plants        the plant itself (xdot = f(x, u)) and any design's closed loop on it
doa           the domain-of-attraction estimate Omega*(1) (geometry)
ensemble      many initial states at once: the transient and the true domain of attraction
readings      readings of a printed local design: which variant of Theorem 3 produced it
regions       feasibility grids and frontiers over a parameter plane (chapter 4)
search        systematic searches of the design parameters (alpha, phi, mu)
study         the random-model study: how often the derivative term helps (chapter 9)
plots         plotting helpers for the chapters (each takes and returns an ``ax``)
examples      the models of the paper's numerical examples
verdicts      the verdict words of the book's claims, from their evidence

Every design goes through one private solve layer (``tsfuzzy._solve``): options checked
once (``SolveOptions``), one cache of compiled problems, three recorded paths to the
solver (Clarabel by default, any installed cvxpy solver with ``solver=``), and one pair of
numpy certificates in ``tsfuzzy._certify``, which imports no solver: ``"feasible"`` when the blocks re-evaluated at the returned numbers pass the
acceptance rule, ``"infeasible"`` when the solver's dual multipliers pass a Farkas check,
``"undecided"`` otherwise (``Design.verdict``). ``certify_lmis`` decides any system of
LMIs written as cvxpy expressions (a user's own) by the same bounded form and checks.
"""

from . import (
    certificates,
    doa,
    ensemble,
    examples,
    lmis,
    local,
    methods,
    plants,
    plots,
    readings,
    regions,
    results,
    search,
    sector,
    simulation,
    specs,
    study,
    verdicts,
)
from .certificates import certify_lmis, check_decrease, evaluate_blocks
from .designs import (
    clear_problem_cache,
    design_flf_nullsum,
    design_global,
    design_quadratic,
    problem_cache_info,
    set_problem_cache_limits,
)
from .local import design_local
from .models import TSModel
from .plants import Plant, simulate_plant
from .polytope import derivative_vertices, symmetric_vertex_count
from .results import DecreaseCheck, Design, LMIVerdict, LocalDesign
from .sector import SectorModel, sector_model

__version__ = "0.2.0"

__all__ = [
    "DecreaseCheck",
    "Design",
    "LMIVerdict",
    "LocalDesign",
    "Plant",
    "SectorModel",
    "TSModel",
    "certificates",
    "certify_lmis",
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
    "methods",
    "plants",
    "plots",
    "problem_cache_info",
    "readings",
    "regions",
    "results",
    "search",
    "sector",
    "sector_model",
    "set_problem_cache_limits",
    "simulate_plant",
    "simulation",
    "specs",
    "study",
    "symmetric_vertex_count",
    "verdicts",
]
