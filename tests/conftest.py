"""Shared pytest configuration and fixtures for the tsfuzzy unit tests.

* ``tsfuzzy`` is imported as installed (``make venv``: an editable install); nothing puts
  the repository on ``sys.path`` (``tests/test_wheel.py`` runs the built wheel).
* ``design_l`` and ``design_nol``: Theorem 3's designs at the paper's parameters for the
  example of section 3.2.1, with and without the derivative gain (solved once a session).
* ``broken_solver``: every solver call raises (Clarabel on the fast and direct paths,
  ``problem.solve`` on the cvxpy path), as a solver crash would.
* ``own_decrease_check``: an independent sampled check of the Lyapunov decrease of a
  global design, written from the theorem, not from the package's certificate.
"""

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples

PAPER_WITH_L = {"alpha": 0.006, "phi": 28.5, "mu": 0.83}
PAPER_WITHOUT_L = {"alpha": 0.016, "phi": 12.0, "mu": None, "derivative_gain": False}


@pytest.fixture
def broken_solver(monkeypatch):
    from tsfuzzy import _solve
    from tsfuzzy._solve import cvxpy_path, direct, fast_path

    def crash(*args, **kwargs):
        raise RuntimeError("the solver crashed")

    _solve.clear_cache()
    for module in (fast_path, direct):
        monkeypatch.setattr(module, "run_clarabel", crash)
    monkeypatch.setattr(cvxpy_path.CvxpyProblem, "solve", crash)
    yield
    _solve.clear_cache()


@pytest.fixture(scope="session")
def design_l():
    ex = examples.doa_example()
    return tsf.design_local(ex.model, xbar=ex.xbar, zeta=ex.zeta, **PAPER_WITH_L)


@pytest.fixture(scope="session")
def design_nol():
    ex = examples.doa_example()
    return tsf.design_local(ex.model, xbar=ex.xbar, zeta=ex.zeta, **PAPER_WITHOUT_L)


def _own_decrease_check(d: tsf.Design, n_samples: int = 60, seed: int = 0,
                        phi: float = 1.0):
    """max eig of A_cl'P(h) + P(h)A_cl + P(hdot) and min eig of P(h) over samples.

    h: the simplex vertices plus Dirichlet samples; hdot: the design's vertices (or the
    symmetric-bound vertices ``|hdot_k| <= phi`` for the quadratic design, whose
    P(hdot) = 0 anyway).
    """
    model = d.model
    r = model.r
    rng = np.random.default_rng(seed)
    hs = np.vstack([np.eye(r), rng.dirichlet(np.ones(r), size=n_samples)])
    hdots = d.vertices if d.vertices is not None else tsf.derivative_vertices(-phi, phi, r=r)
    worst, min_p = -np.inf, np.inf
    for h in hs:
        P_h = sum(h[i] * d.P[i] for i in range(r))
        K_h = sum(h[i] * d.K[i] for i in range(r))
        A_h = sum(h[i] * model.A[i] for i in range(r))
        B_h = sum(h[i] * model.B[i] for i in range(r))
        min_p = min(min_p, np.linalg.eigvalsh(P_h).min())
        for hd in hdots:
            L_hd = sum(hd[k] * d.L[k] for k in range(r))
            P_hd = sum(hd[k] * d.P[k] for k in range(r))
            A_cl = A_h + B_h @ (K_h + L_hd)
            Q = A_cl.T @ P_h + P_h @ A_cl + P_hd
            worst = max(worst, np.linalg.eigvalsh(0.5 * (Q + Q.T)).max())
    return worst, min_p


@pytest.fixture(scope="session")
def own_decrease_check():
    return _own_decrease_check
