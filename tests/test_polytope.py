"""Tests of :mod:`tsfuzzy.polytope`: the exact polytope of membership derivatives.

The paper (section 2, eqs. (rectangle), (plane) and (exact_poly)) describes the
derivatives ``hdot`` as lying in ``D_p = B cap pi``: the box
``lower_i <= hdot_i <= upper_i`` intersected with the hyperplane ``sum_i hdot_i = 0``.
Theorem 2 (eq. theo_suff) is posed at the vertices of ``D_p``, collected in the matrix
``H`` of eq. (vertexH). Here :func:`tsfuzzy.derivative_vertices` is checked against an
independent vertex enumeration (scipy's Qhull half-space intersection on the
``(r - 1)``-dimensional parametrisation ``v_r = -sum_{i<r} v_i``), against the interval
endpoints for ``r = 2``, and against the closed-form vertex count for symmetric bounds.
"""

from math import comb

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy.optimize import linprog
from scipy.spatial import HalfspaceIntersection

import tsfuzzy as tsf

# -- an independent enumeration ------------------------------------------------------------

def random_bounds(r: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Bounds with lower_i < 0 < upper_i, drawn independently per rule."""
    rng = np.random.default_rng(seed)
    return -rng.uniform(0.1, 2.0, r), rng.uniform(0.1, 2.0, r)


def qhull_vertices(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Vertices of {lower <= v <= upper, sum v = 0} via scipy's HalfspaceIntersection.

    Works in w = (v_1, ..., v_{r-1}) with v_r = -sum(w); requires r >= 3 (Qhull needs
    at least two dimensions). Half-spaces are rows [a, b] meaning a.w + b <= 0.
    """
    r = lower.size
    d = r - 1
    eye, ones = np.eye(d), np.ones((1, d))
    A = np.vstack([eye, -eye, -ones, ones])
    b = np.concatenate([-upper[:d], lower[:d], [-upper[d]], [lower[d]]])
    # Chebyshev centre: max y s.t. A w + ||A_i|| y <= -b.
    norms = np.linalg.norm(A, axis=1)
    lp = linprog(c=np.r_[np.zeros(d), -1.0], A_ub=np.c_[A, norms], b_ub=-b,
                 bounds=[(None, None)] * d + [(0, None)], method="highs")
    assert lp.status == 0 and lp.x[-1] > 1e-6, "the test polytope must be full-dimensional"
    hs = HalfspaceIntersection(np.c_[A, b], lp.x[:d])
    pts = hs.intersections
    # Qhull may report a degenerate vertex more than once: merge points closer than 1e-9.
    unique: list[np.ndarray] = []
    for p in pts:
        if not any(np.max(np.abs(p - q)) < 1e-9 for q in unique):
            unique.append(p)
    w = np.array(unique)
    return np.c_[w, -w.sum(axis=1)]


def sort_rows(v: np.ndarray) -> np.ndarray:
    """Lexicographic row order, with keys rounded so that 1e-15 noise cannot reorder ties."""
    keys = np.round(v, 8)
    return v[np.lexsort(keys.T[::-1])]


def assert_vertex_properties(verts: np.ndarray, lower, upper) -> None:
    lower = np.broadcast_to(np.asarray(lower, dtype=float), (verts.shape[1],))
    upper = np.broadcast_to(np.asarray(upper, dtype=float), (verts.shape[1],))
    assert verts.ndim == 2
    assert np.all(verts >= lower - 1e-12) and np.all(verts <= upper + 1e-12)
    assert_allclose(verts.sum(axis=1), 0.0, atol=1e-12)
    # No duplicated (or numerically coincident) rows.
    diff = np.abs(verts[:, None, :] - verts[None, :, :]).max(axis=2)
    np.fill_diagonal(diff, np.inf)
    assert diff.min() > 1e-9, "two vertices coincide"
    # A vertex of the (r-1)-dim polytope has at least r-1 coordinates on a bound.
    on_bound = np.isclose(verts, lower, atol=1e-12) | np.isclose(verts, upper, atol=1e-12)
    assert np.all(on_bound.sum(axis=1) >= verts.shape[1] - 1)


# -- agreement with the independent enumeration ---------------------------------------------

@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("r", [3, 4, 5, 6, 7, 8])
def test_vertices_match_halfspace_intersection(r, seed):
    lower, upper = random_bounds(r, seed)
    got = tsf.derivative_vertices(lower, upper)
    expected = qhull_vertices(lower, upper)
    assert got.shape == expected.shape
    assert_allclose(sort_rows(got), sort_rows(expected), atol=1e-9)
    assert_vertex_properties(got, lower, upper)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_two_rule_vertices_are_interval_endpoints(seed):
    # r = 2: v = (t, -t) with t in [max(l1, -u2), min(u1, -l2)].
    lower, upper = random_bounds(2, seed)
    t_lo = max(lower[0], -upper[1])
    t_hi = min(upper[0], -lower[1])
    expected = np.array([[t_lo, -t_lo], [t_hi, -t_hi]])
    assert_allclose(tsf.derivative_vertices(lower, upper), expected, atol=1e-15)


def test_two_rule_hand_example():
    # lower = (-1, -0.5), upper = (0.5, 1): t in [max(-1, -1), min(0.5, 0.5)] = [-1, 0.5].
    assert_allclose(tsf.derivative_vertices([-1.0, -0.5], [0.5, 1.0]),
                    [[-1.0, 1.0], [0.5, -0.5]])


def test_docstring_example_three_rules():
    expected = [[-1, 0, 1], [-1, 1, 0], [0, -1, 1], [0, 1, -1], [1, -1, 0], [1, 0, -1]]
    assert_array_equal(tsf.derivative_vertices(-1.0, 1.0, r=3), expected)


# -- vertex counts for symmetric bounds -------------------------------------------------------

def closed_form_count(r: int) -> int:
    return comb(r, r // 2) if r % 2 == 0 else r * comb(r - 1, (r - 1) // 2)


@pytest.mark.parametrize("r", range(2, 11))
def test_symmetric_vertex_count_closed_form(r):
    assert tsf.symmetric_vertex_count(r) == closed_form_count(r)


@pytest.mark.parametrize("phi", [1.0, 0.37])
@pytest.mark.parametrize("r", range(2, 11))
def test_symmetric_vertices_count_and_properties(r, phi):
    verts = tsf.derivative_vertices(-phi, phi, r=r)
    assert verts.shape == (closed_form_count(r), r)
    assert len(verts) == tsf.symmetric_vertex_count(r)
    assert_vertex_properties(verts, -phi, phi)
    # Even r: half the coordinates at +phi, half at -phi; odd r: additionally one zero.
    # (the zero is computed as -sum of the others, so only up to rounding).
    n_zero = np.sum(np.abs(verts) <= 1e-12, axis=1)
    assert np.all(n_zero == (r % 2))
    assert np.all(np.sum(verts == phi, axis=1) == r // 2)
    assert np.all(np.sum(verts == -phi, axis=1) == r // 2)


def test_twelve_rules_symmetric_count():
    verts = tsf.derivative_vertices(-1.0, 1.0, r=12)
    assert verts.shape == (comb(12, 6), 12)
    assert len(verts) == tsf.symmetric_vertex_count(12)


# -- structure: bounds, zero sum, uniqueness, order -------------------------------------------

@pytest.mark.parametrize("r,seed", [(2, 10), (3, 11), (4, 12), (5, 13), (6, 14)])
def test_vertices_satisfy_bounds_and_zero_sum(r, seed):
    lower, upper = random_bounds(r, seed)
    assert_vertex_properties(tsf.derivative_vertices(lower, upper), lower, upper)


@pytest.mark.parametrize("r,seed", [(3, 20), (5, 21), (7, 22)])
def test_order_is_deterministic_and_lexicographic(r, seed):
    lower, upper = random_bounds(r, seed)
    first = tsf.derivative_vertices(lower, upper)
    second = tsf.derivative_vertices(lower.copy(), upper.copy())
    assert_array_equal(first, second)
    order = np.lexsort(first.T[::-1])
    assert_array_equal(order, np.arange(len(first)))


@pytest.mark.parametrize(
    "lower,upper",
    [
        # 0.1 + 0.2 != 0.3 in floating point: the computed v_3 = -(0.1 + 0.2) lands on
        # the bound -0.3 only up to rounding.
        pytest.param([-0.1, -0.2, -0.3], [0.1, 0.2, 0.3], id="0.1+0.2=0.3"),
        pytest.param([-1.0, -1.0, -2.0], [1.0, 1.0, 2.0], id="integer-degenerate"),
        pytest.param([-0.1, -0.2, -0.3, -0.6], [0.1, 0.2, 0.3, 0.6], id="four-rules"),
        pytest.param([-1.0, 0.0, -1.0], [1.0, 1.0, 1.0], id="zero-bound"),
    ],
)
def test_degenerate_vertices_are_not_duplicated(lower, upper):
    verts = tsf.derivative_vertices(lower, upper)
    assert_vertex_properties(verts, lower, upper)
    expected = qhull_vertices(np.array(lower), np.array(upper))
    assert verts.shape == expected.shape
    assert_allclose(sort_rows(verts), sort_rows(expected), atol=1e-9)


def test_exact_degenerate_example():
    # lower = -(0.1, 0.2, 0.3), upper = +(0.1, 0.2, 0.3): the four vertices by hand.
    expected = [[-0.1, -0.2, 0.3], [-0.1, 0.2, -0.1], [0.1, -0.2, 0.1], [0.1, 0.2, -0.3]]
    assert_allclose(tsf.derivative_vertices([-0.1, -0.2, -0.3], [0.1, 0.2, 0.3]), expected,
                    atol=1e-15)


def test_scalar_and_vector_bounds_agree():
    assert_array_equal(tsf.derivative_vertices(-0.5, 0.5, r=4),
                       tsf.derivative_vertices(np.full(4, -0.5), np.full(4, 0.5)))
    assert_array_equal(tsf.derivative_vertices(-0.5, [0.5, 0.5, 0.5]),
                       tsf.derivative_vertices([-0.5] * 3, [0.5] * 3))


def test_returned_array_is_the_callers_own():
    # Mutating one result must not change the next (the enumeration may be cached).
    first = tsf.derivative_vertices(-1.0, 1.0, r=3)
    expected = first.copy()
    first[0, 0] = 99.0
    assert_array_equal(tsf.derivative_vertices(-1.0, 1.0, r=3), expected)


# -- the corners of the box (the bound without the plane) -------------------------------------

@pytest.mark.parametrize("r,seed", [(1, 30), (2, 31), (3, 32), (5, 33), (8, 34)])
def test_box_vertices_are_the_corners(r, seed):
    lower, upper = random_bounds(r, seed)
    corners = tsf.polytope.box_vertices(lower, upper)
    assert corners.shape == (2**r, r)
    on_lower, on_upper = corners == lower, corners == upper
    assert np.all(on_lower ^ on_upper)  # every coordinate at exactly one of its bounds
    assert len(np.unique(on_upper, axis=0)) == 2**r  # every pattern once
    assert_array_equal(np.lexsort(corners.T[::-1]), np.arange(2**r))  # lexicographic


def test_box_vertices_hand_example_and_scalar_bounds():
    assert_array_equal(tsf.polytope.box_vertices(-1.0, 1.0, r=2),
                       [[-1, -1], [-1, 1], [1, -1], [1, 1]])
    assert_array_equal(tsf.polytope.box_vertices(-0.5, [1.0, 2.0]),
                       [[-0.5, -0.5], [-0.5, 2.0], [1.0, -0.5], [1.0, 2.0]])


@pytest.mark.parametrize("r,seed", [(2, 40), (3, 41), (4, 42), (6, 43)])
def test_box_contains_the_polytope(r, seed):
    # every vertex of D_p is a convex combination of the corners: the LP
    # find lambda >= 0, sum lambda = 1, corners' lambda = v has a solution
    lower, upper = random_bounds(r, seed)
    corners = tsf.polytope.box_vertices(lower, upper)
    for v in tsf.derivative_vertices(lower, upper):
        lp = linprog(np.zeros(len(corners)), A_eq=np.vstack([corners.T, np.ones(len(corners))]),
                     b_eq=np.r_[v, 1.0], bounds=[(0, None)] * len(corners), method="highs")
        assert lp.status == 0


def test_box_corners_of_symmetric_bounds_are_off_the_plane_for_odd_r():
    # for |v_i| <= 1 and odd r no corner adds up to zero; for even r, C(r, r/2) do, and
    # these are exactly the vertices of D_p
    for r in range(1, 9):
        corners = tsf.polytope.box_vertices(-1.0, 1.0, r=r)
        on_plane = corners[corners.sum(axis=1) == 0]
        if r % 2:
            assert len(on_plane) == 0
        else:
            assert_array_equal(on_plane, tsf.derivative_vertices(-1.0, 1.0, r=r))


def test_box_vertices_with_a_fixed_coordinate_drop_duplicates():
    corners = tsf.polytope.box_vertices([-1.0, 0.0, -2.0], [1.0, 0.0, 2.0])
    assert corners.shape == (4, 3)
    assert np.all(corners[:, 1] == 0.0) and not np.signbit(corners).any(axis=0)[1]


@pytest.mark.parametrize("lower,upper,kw,match", [
    (1.0, -1.0, {"r": 2}, "lower > upper"),
    ([-1.0, np.nan], [1.0, 1.0], {}, "lower"),
    (-1.0, 1.0, {}, "cannot be inferred"),
    ([-1.0, -1.0], [1.0, 1.0, 1.0], {}, "different lengths"),
])
def test_box_vertices_reject_bad_bounds(lower, upper, kw, match):
    with pytest.raises(ValueError, match=match):
        tsf.polytope.box_vertices(lower, upper, **kw)


def test_box_does_not_need_the_plane():
    # an empty D_p (sum(lower) > 0) is an error for the polytope, not for the box
    with pytest.raises(ValueError, match="empty"):
        tsf.derivative_vertices([0.5, 0.5], [1.0, 1.0])
    assert tsf.polytope.box_vertices([0.5, 0.5], [1.0, 1.0]).shape == (4, 2)
