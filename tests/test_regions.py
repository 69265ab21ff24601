"""Tests of :mod:`tsfuzzy.regions`: feasibility grids and frontiers over a parameter plane.

The family is the paper's section 3.1.1 model, :func:`tsfuzzy.paper.examples.stabilization_example`,
with ``alpha = 0.04`` and ``|hdot_i| <= 1``. The grid is compared with direct design calls,
the bisection with its bracket and tolerance and with the grid, the frontiers of the four
methods with their theoretical nesting, a process pool with the serial map, and bad
arguments with the errors they should raise.
"""

from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import regions
from tsfuzzy.paper import examples

FAMILY = examples.stabilization_example
A_SMALL = np.array([0.0, 5.0, 10.0])
B_SMALL = np.array([1.0, 1.3, 1.65])


@pytest.fixture(scope="module")
def small_grid():
    return regions.feasibility_grid(FAMILY, A_SMALL, B_SMALL)


@pytest.fixture(scope="module")
def small_frontier():
    return regions.frontier(FAMILY, A_SMALL, tol=1e-3)


def direct(method, a, b):
    model = FAMILY(a, b)
    if method == "quadratic":
        return tsf.design_quadratic(model)
    if method == "nullsum":
        return tsf.design_flf_nullsum(model, alpha=0.04, phi=1.0)
    return tsf.design_global(model, alpha=0.04, phi=1.0, derivative_gain=(method == "global"))


# -- the grid ---------------------------------------------------------------------------------

def test_grid_shapes(small_grid):
    assert small_grid.methods == tsf.methods.REGION_METHODS
    for m in tsf.methods.REGION_METHODS:
        assert small_grid.feasible[m].shape == (3, 3)
        assert small_grid.feasible[m].dtype == bool
        assert small_grid.margin[m].shape == (3, 3)
    assert small_grid.n_designs == 4 * 9


@pytest.mark.parametrize("method", tsf.methods.REGION_METHODS)
def test_grid_agrees_with_direct_designs(small_grid, method):
    for i, a in enumerate(A_SMALL):
        for j, b in enumerate(B_SMALL):
            d = direct(method, a, b)
            assert small_grid.feasible[method][i, j] == d.feasible
            assert small_grid.margin[method][i, j] == pytest.approx(d.margin, abs=1e-7)


def test_grid_certificates(small_grid):
    for m in tsf.methods.REGION_METHODS:
        f = small_grid.feasible[m]
        np.testing.assert_array_equal(small_grid.certified[m], f)
        assert np.all(small_grid.max_decrease[m][f] < 0)
        assert np.all(np.isnan(small_grid.max_decrease[m][~f]))
        assert np.all(small_grid.margin[m][f] < 0)


def test_grid_nesting_and_helpers(small_grid):
    for weak, strong in zip(tsf.methods.REGION_METHODS, tsf.methods.REGION_METHODS[1:]):
        assert small_grid.nested(weak, strong)
    assert small_grid.count("global") >= small_grid.count("quadratic")
    # (a, b) = (10, 1.65): only the derivative gain reaches it (see chapter 4)
    assert small_grid.only("global", "global-noL")[2, 2]
    with pytest.raises(ValueError, match="not in this result"):
        small_grid.count("lmi")


def test_grid_without_certificate():
    g = regions.feasibility_grid(FAMILY, [0.0], [1.0], ["quadratic"], certify=False)
    assert g.certified is None and g.max_decrease is None
    assert g.feasible["quadratic"].shape == (1, 1)


def test_grid_accepts_a_single_method_name():
    g = regions.feasibility_grid(FAMILY, [0.0], [1.0, 2.0], "global", certify=False)
    assert g.methods == ("global",)
    np.testing.assert_array_equal(g.feasible["global"], [[True, False]])


# -- executors --------------------------------------------------------------------------------

def test_process_pool_gives_the_serial_grid():
    a, b = [0.0, 8.0], [1.0, 1.6]
    serial = regions.feasibility_grid(FAMILY, a, b, n_samples=20)
    with ProcessPoolExecutor(2) as pool:
        parallel = regions.feasibility_grid(FAMILY, a, b, n_samples=20, executor=pool)
    for m in tsf.methods.REGION_METHODS:
        np.testing.assert_array_equal(parallel.feasible[m], serial.feasible[m])
        np.testing.assert_array_equal(parallel.certified[m], serial.certified[m])
        np.testing.assert_allclose(parallel.margin[m], serial.margin[m], atol=1e-8)


def test_thread_pool_gives_the_serial_frontier():
    serial = regions.frontier(FAMILY, [0.0, 10.0], ["nullsum", "global"], tol=1e-2)
    with ThreadPoolExecutor(2) as pool:
        threaded = regions.frontier(FAMILY, [0.0, 10.0], ["nullsum", "global"], tol=1e-2,
                                    executor=pool)
    for m in ("nullsum", "global"):
        np.testing.assert_array_equal(threaded.b_max[m], serial.b_max[m])


# -- the frontier -----------------------------------------------------------------------------

def test_bisection_respects_bracket_and_tolerance(small_frontier):
    lo, hi = small_frontier.bracket
    assert (lo, hi) == (1.0, 2.0)
    for m in small_frontier.methods:
        assert np.all(small_frontier.status[m] == "bracketed")
        b_lo, b_hi = small_frontier.b_lo[m], small_frontier.b_hi[m]
        assert np.all((lo <= b_lo) & (b_lo < b_hi) & (b_hi <= hi))
        assert np.all(b_hi - b_lo <= 1e-3)
        np.testing.assert_array_equal(small_frontier.b_max[m], b_lo)
        assert small_frontier.decrease_ok[m].all()


def test_bisection_endpoints_are_what_they_claim(small_frontier):
    for m in ("quadratic", "global"):
        for i, a in enumerate(A_SMALL):
            assert direct(m, a, small_frontier.b_lo[m][i]).feasible
            assert not direct(m, a, small_frontier.b_hi[m][i]).feasible


def test_frontier_is_monotone_in_method_strength(small_frontier):
    tol = small_frontier.tol
    for weak, strong in zip(tsf.methods.REGION_METHODS, tsf.methods.REGION_METHODS[1:]):
        assert np.all(small_frontier.b_max[weak] <= small_frontier.b_max[strong] + tol)


def test_frontier_agrees_with_grid(small_grid, small_frontier):
    B = np.broadcast_to(B_SMALL, (A_SMALL.size, B_SMALL.size))
    for m in tsf.methods.REGION_METHODS:
        bmax = small_frontier.b_max[m][:, None]
        clear = np.abs(B - bmax) > small_frontier.tol
        np.testing.assert_array_equal(small_grid.feasible[m][clear], (B <= bmax)[clear])


def test_bracket_statuses():
    f = regions.frontier(FAMILY, [0.0], ["quadratic"], bracket=(0.0, 0.5), certify=False)
    assert f.status["quadratic"][0] == "above"
    assert f.b_max["quadratic"][0] == 0.5 and np.isnan(f.b_hi["quadratic"][0])
    assert f.decrease_ok is None
    f = regions.frontier(FAMILY, [0.0], ["quadratic"], bracket=(1.5, 2.0))
    assert f.status["quadratic"][0] == "below"
    assert np.isnan(f.b_max["quadratic"][0]) and not f.decrease_ok["quadratic"][0]


# -- bad input --------------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, exc, match", [
    ({"family": 42}, TypeError, "family must be a callable"),
    ({"family": lambda a, b: np.eye(2)}, TypeError, "must return a tsfuzzy.TSModel"),
    ({"a": []}, ValueError, "a must be a non-empty 1-D"),
    ({"a": [[0.0, 1.0]]}, ValueError, "a must be a non-empty 1-D"),
    ({"b": [1.0, np.nan]}, ValueError, "b has NaN"),
    ({"b": "1.0"}, TypeError, "b must be an array"),
    ({"methods": ["lmi"]}, ValueError, "unknown method 'lmi' in methods"),
    ({"methods": []}, ValueError, "methods must name at least one"),
    ({"methods": ["global", "global"]}, ValueError, "methods has duplicates"),
    ({"methods": [3]}, TypeError, "methods must hold strings"),
    ({"alpha": 0.0}, ValueError, "alpha must be a finite number > 0"),
    ({"phi": -1.0}, ValueError, "phi must be >= 0"),
    ({"phi": np.ones((2, 2))}, ValueError, "phi must be a scalar or a 1-D"),
    ({"certify": "yes"}, TypeError, "certify must be True or False"),
    ({"n_samples": -1}, ValueError, "n_samples must be a non-negative integer"),
    ({"executor": 4}, TypeError, "executor must be a concurrent.futures.Executor"),
])
def test_grid_bad_input(kwargs, exc, match):
    args = {"family": FAMILY, "a": [0.0], "b": [1.0], "methods": ["quadratic"]}
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        regions.feasibility_grid(args.pop("family"), args.pop("a"), args.pop("b"), **args)


@pytest.mark.parametrize("kwargs, exc, match", [
    ({"bracket": (2.0, 1.0)}, ValueError, "bracket must be two numbers"),
    ({"bracket": (1.0, 1.0)}, ValueError, "bracket must be two numbers"),
    ({"bracket": (1.0, 2.0, 3.0)}, ValueError, "bracket must be two numbers"),
    ({"bracket": (1.0, np.inf)}, ValueError, "bracket has NaN"),
    ({"tol": 0.0}, ValueError, "tol must be a finite number > 0"),
    ({"tol": "small"}, TypeError, "tol must be a real scalar"),
    ({"methods": "quad"}, ValueError, "unknown method 'quad'"),
    ({"executor": object()}, TypeError, "executor must be"),
])
def test_frontier_bad_input(kwargs, exc, match):
    args = {"methods": ["quadratic"]}
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        regions.frontier(FAMILY, [0.0], **args)


def test_design_method_rejects_unknown_names():
    with pytest.raises(ValueError, match="unknown method"):
        tsf.designs.design_method("lyapunov", FAMILY(0.0, 1.0))


# -- the plotting helpers ---------------------------------------------------------------------

def test_plot_helpers_return_their_axes(small_grid, small_frontier):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    assert tsf.plots.plot_feasibility_grid(ax, small_grid) is ax
    assert len(ax.collections) == 4
    assert tsf.plots.plot_frontier(ax, small_frontier, methods=["global"]) is ax
    assert len(ax.lines) == 1
    with pytest.raises(ValueError, match="not in the grid"):
        tsf.plots.plot_feasibility_grid(ax, small_grid, methods=["lmi"])
    plt.close(fig)


def test_public_docstrings_document_every_argument():
    import inspect

    for fn in (regions.feasibility_grid, regions.frontier, tsf.designs.design_method,
               tsf.plots.plot_feasibility_grid, tsf.plots.plot_frontier):
        doc = inspect.getdoc(fn)
        for name in inspect.signature(fn).parameters:
            assert (f"{name} :" in doc or f", {name}" in doc
                    or f"**{name}" in doc), (fn.__name__, name)


def test_grid_with_another_solver_matches_pointwise_designs():
    g = tsf.regions.feasibility_grid(FAMILY, [0.0, 10.0], [1.0, 1.95], "quadratic",
                                     solver="SCS", certify=False)
    assert g.solver == "SCS"
    assert g.feasible["quadratic"].shape == (2, 2) and g.status["quadratic"].shape == (2, 2)
    for i, a in enumerate([0.0, 10.0]):
        for j, b in enumerate([1.0, 1.95]):
            d = tsf.design_quadratic(FAMILY(a, b), solver="SCS")
            assert g.feasible["quadratic"][i, j] == d.feasible
            assert g.status["quadratic"][i, j] == d.status
    with ThreadPoolExecutor(2) as ex:
        g2 = tsf.regions.feasibility_grid(FAMILY, [0.0, 10.0], [1.0, 1.95], "quadratic",
                                          solver="SCS", certify=False, executor=ex)
    np.testing.assert_array_equal(g.feasible["quadratic"], g2.feasible["quadratic"])
    with pytest.raises(TypeError, match="executor"):
        tsf.regions.feasibility_grid(FAMILY, [0.0], [1.0], "quadratic", solver="SCS",
                                     executor=1)
    with pytest.raises(ValueError, match="solver"):
        tsf.regions.feasibility_grid(FAMILY, [0.0], [1.0], "quadratic", solver="NOPE")
