"""tsfuzzy: the LMI conditions of Mozelli and Campos' new PDC law for TS fuzzy models.

Modules, in the layers the data flows through (each imports only from its own layer or
those above it in this list; ``tests/test_layers.py`` checks it)
--------------------------------------------------------------------------------------
model and plant
  models            Takagi-Sugeno models (eq-ts-model) and blending
  polytope          the exact polytope of membership derivatives (eq-exact-poly)
  gradients         checks of the membership gradients and of their hull ``zeta``
  enclosures        proven ranges of a function on a box: interval arithmetic, branch and
                    bound (needs the extra ``tsfuzzy[plants]``; not imported here)
  plants            the plant itself (xdot = f(x, u))
  sector            exact TS models of a plant by sector nonlinearity (Tanaka and Wang, ch. 2)
  equations         the plant written once in SymPy: its functions, exact gradients, the
                    identity with the model proven, a sector model with proven bounds
                    (needs ``tsfuzzy[plants]``; not imported here)
conditions and specs
  lmis              every LMI block family: Theorems 1-3 and the baselines
  methods           the registry of conditions: variables, blocks, recovery, labels
  specs             design specifications: decay rate, input, output and gain bounds
solve and certify (private: ``_solve``, ``_certify``, ``_coefficients``, ``_bilinear``,
  ``_outcomes``, its verdict words)
designs
  results           the result objects of designs and certificates
  designs           the global designs (Theorem 2, eq-theo-suff, and two baselines)
  local             the local design of Theorem 3 (eq-omega1, eq-qii, eq-qij, eq-xiuq, eq-lyapqf)
  certificates      numpy re-evaluation of the blocks; any LMI system certified both ways
closed loop and analysis
  simulation        closed-loop simulation with the exact algebraic loop of L(hdot)
  plant_simulation  any design's closed loop on the plant itself
  doa               the domain-of-attraction estimate Omega*(1) (geometry)
  checks            sampled checks along the closed loop: the decrease, the audit
  ensemble          many initial states at once: the transient and the true domain of attraction
  regions           feasibility grids and frontiers over a parameter plane
  search            systematic searches of the design parameters (alpha, phi, mu)
  attraction        the region of attraction a design proves on the plant, per hypothesis
plots
  plots             plotting helpers (each takes and returns an ``ax``)

The paper's companion, :mod:`tsfuzzy.paper` (its examples and random populations, the
readings of a printed design, the study of chapter 9, the verdict words of the book's
report), is a subpackage that nothing in the library imports; ``import tsfuzzy`` does
not load it.

Every design goes through one private solve layer (``tsfuzzy._solve``): options checked
once (``SolveOptions``), one cache of compiled problems, three recorded paths to the
solver (Clarabel by default, any installed cvxpy solver with ``solver=``), and one pair of
numpy certificates in ``tsfuzzy._certify``, which imports no solver: ``"feasible"`` when the blocks re-evaluated at the returned numbers pass the
acceptance rule, ``"infeasible"`` when the solver's dual multipliers pass a Farkas check,
``"undecided"`` otherwise (``Design.verdict``). ``certify_lmis`` decides any system of
LMIs written as cvxpy expressions (a user's own) by the same bounded form and checks.
"""

from . import (
    attraction,
    certificates,
    checks,
    designs,
    doa,
    ensemble,
    gradients,
    lmis,
    local,
    methods,
    models,
    plant_simulation,
    plants,
    plots,
    polytope,
    regions,
    results,
    search,
    sector,
    simulation,
    specs,
)
from .certificates import certify_lmis, evaluate_blocks
from .checks import check_decrease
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
from .plant_simulation import simulate_plant
from .plants import Plant
from .polytope import derivative_vertices, symmetric_vertex_count
from .results import DecreaseCheck, Design, LMIVerdict, LocalDesign
from .sector import SectorModel, sector_model

__version__ = "0.5.0"

__all__ = [
    "DecreaseCheck",
    "Design",
    "LMIVerdict",
    "LocalDesign",
    "Plant",
    "SectorModel",
    "TSModel",
    "attraction",
    "certificates",
    "certify_lmis",
    "check_decrease",
    "checks",
    "clear_problem_cache",
    "derivative_vertices",
    "design_flf_nullsum",
    "design_global",
    "design_local",
    "design_quadratic",
    "designs",
    "doa",
    "ensemble",
    "evaluate_blocks",
    "gradients",
    "lmis",
    "local",
    "methods",
    "models",
    "plant_simulation",
    "plants",
    "plots",
    "polytope",
    "problem_cache_info",
    "regions",
    "results",
    "search",
    "sector",
    "sector_model",
    "set_problem_cache_limits",
    "simulate_plant",
    "simulation",
    "specs",
    "symmetric_vertex_count",
]
