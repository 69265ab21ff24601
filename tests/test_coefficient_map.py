"""The coefficient map from one evaluation of the block functions (tsfuzzy._bilinear):
the same coefficients as Coefficients.of_method, rounding bounds that hold, and a phi
sweep served by one map."""

from __future__ import annotations

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import _solve
from tsfuzzy._bilinear import BilinearMap, NotBilinear, Sym, bilinear_blocks
from tsfuzzy._coefficients import CoefficientMap, Coefficients
from tsfuzzy.paper import examples


def _form(method: str, model: tsf.TSModel, phi: float) -> _solve.Formulation:
    tsf.clear_problem_cache()
    tsf.designs.design_method(method, model, alpha=0.04, phi=phi)
    (prob,) = _solve.cached_problems()
    return prob.form


@pytest.mark.parametrize("method", ["global", "global-noL", "nullsum", "quadratic"])
@pytest.mark.parametrize("seed,r,n", [(4, 3, 2), (1, 2, 3)])
def test_bilinear_map_equals_the_evaluation_and_bounds_its_rounding(method, seed, r, n):
    model = examples.random_model(seed, r, n, 1)
    f = _form(method, model, 0.7)
    bmap = BilinearMap(f.method, f.data, f.parameters, f.r, f.n, f.m)
    # at other data of the same structure (a random model, its vertex products)
    other = examples.random_model(seed + 100, r, n, 1)
    data = tsf.methods.model_data(other, 0.3 if method != "quadratic" else None)
    if "weights" in f.data:
        data.update(vertices=f.data["vertices"], weights=tsf.lmis.vertex_products(
            data["B"], data["aB"], 2.5 * f.data["vertices"]))
    for key in f.data:
        data.setdefault(key, f.data[key])
    got = bmap(data)
    ref = Coefficients.of_method(f.method, data, f.r, f.n, f.m)
    assert got.labels == ref.labels and got.sizes == ref.sizes
    assert np.array_equal(got.strict, ref.strict)
    for name in ("H", "h0", "A", "b0"):
        assert np.allclose(getattr(got, name), getattr(ref, name), rtol=0, atol=1e-12)
    # both bounds hold: the two computed values are within the sum of their errors
    assert np.all(np.abs(got.H - ref.H) <= got.err + ref.err)
    assert np.all(np.abs(got.h0 - ref.h0) <= got.err0 + ref.err0)
    # and the absolute-value evaluation is the same (up to its own rounding)
    assert np.allclose(got.Habs, ref.Habs, rtol=1e-12, atol=0)
    assert got.depth >= ref.depth - 1 and np.all(got.err >= 0)
    # the map agrees with the map built one evaluation per parameter entry
    slow = CoefficientMap(f.method, f.data, f.parameters, f.r, f.n, f.m)(data)
    assert np.allclose(got.H, slow.H, rtol=0, atol=1e-12)


def test_a_parameter_used_otherwise_is_not_bilinear():
    s = Sym(np.arange(1, 3), np.stack([np.eye(2), np.eye(2)]))
    for bad in (lambda: float(s[0]), lambda: s[0] != 0.0, lambda: np.asarray(s),
                lambda: s + s, lambda: bool(s[1])):
        with pytest.raises(NotBilinear):
            bad()
    model = examples.random_model(4, 3, 2, 1)
    f = _form("global", model, 0.7)

    class Squared:  # blocks quadratic in a parameter: alpha * alpha * R
        strict = f.method.strict
        variables = staticmethod(f.method.variables)

        @staticmethod
        def blocks(V, data, bmat):
            return {"global": [("x", data["alpha"] * (data["alpha"] * V["R"]))]}
    with pytest.raises(NotBilinear):
        bilinear_blocks(Squared, f.data, f.parameters, f.r, f.n, f.m)


def test_a_phi_sweep_is_served_by_one_map():
    model = examples.random_model(4, 3, 2, 1)
    tsf.clear_problem_cache()
    designs = [tsf.design_global(model, alpha=0.04, phi=p) for p in np.geomspace(0.1, 3, 6)]
    assert all(d.verdict == "infeasible" for d in designs)
    (prob,) = _solve.cached_problems()
    assert isinstance(prob._coef_map, BilinearMap)
    # every data of the sweep (other vertex values, the same zero pattern) is served
    for p in (0.2, 2.0):
        tsf.design_global(model, alpha=0.04, phi=p)
    data = dict(prob.form.data)
    verts = tsf.derivative_vertices(-2.0 * np.ones(3), 2.0 * np.ones(3))
    data.update(vertices=verts, weights=tsf.lmis.vertex_products(data["B"], data["aB"],
                                                                 verts))
    got = prob.coefficients(data)
    ref = Coefficients.of_method(prob.form.method, data, 3, 2, 1)
    assert got is not None and np.allclose(got.H, ref.H, rtol=0, atol=1e-12)
    # another zero pattern is other blocks: not served
    data["vertices"] = np.where(verts == verts.max(), 0.0, verts)
    assert prob.coefficients(data) is None


# -- the terms representation (issue 28: the map in less than one Clarabel solve) --------

def _exact_coefficients(method, data, specs):
    """``H_exact`` and ``h0_exact`` (the rows of ``Coefficients``) in rational arithmetic:
    the blocks evaluated with ``fractions.Fraction`` entries at the unit decision vectors
    (they are affine in it), symmetrised exactly."""
    from fractions import Fraction

    from tsfuzzy._coefficients import group_variables, svec_index, variable_layout

    def exact(value):
        if isinstance(value, dict):
            return {k: exact(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [exact(v) for v in value]
        arr = np.asarray(value, dtype=float)
        out = np.empty(arr.shape, dtype=object)
        for idx in np.ndindex(arr.shape):
            out[idx] = Fraction(float(arr[idx]))
        return out if arr.ndim else out[()]

    offsets, nx = variable_layout(specs)
    xdata = exact(data)

    def blocks_at(x):
        where = iter(offsets)

        def make(spec):
            o, size = next(where)
            rows, cols = spec.shape
            M = np.full((rows, cols), Fraction(0), dtype=object)
            if spec.symmetric:
                ii, jj, _ = svec_index(rows)
                for k, (i, j) in enumerate(zip(ii, jj)):
                    M[i, j] = M[j, i] = x[o + k]
            else:
                for k in range(size):
                    M[k % rows, k // rows] = x[o + k]
            return M
        fams = method.blocks(group_variables(specs, make), xdata, np.block)
        return [G for blocks in fams.values() for _, G in blocks]

    zero = [Fraction(0)] * nx
    base = blocks_at(zero)
    cols = []
    for j in range(nx):
        unit = list(zero)
        unit[j] = Fraction(1)
        cols.append([G - G0 for G, G0 in zip(blocks_at(unit), base)])
    H, h0 = [], []
    for k, G0 in enumerate(base):
        ii, jj, _ = svec_index(G0.shape[0])
        for i, j in zip(ii, jj):
            h0.append((G0[i, j] + G0[j, i]) / 2)
            H.append([(cols[c][k][i, j] + cols[c][k][j, i]) / 2 for c in range(nx)])
    return H, h0


def _assert_bounds_exact(got, H, h0):
    from fractions import Fraction

    for r, row in enumerate(H):
        for c, value in enumerate(row):
            assert abs(Fraction(float(got.H[r, c])) - value) <= Fraction(float(got.err[r, c]))
    for r, value in enumerate(h0):
        assert abs(Fraction(float(got.h0[r])) - value) <= Fraction(float(got.err0[r]))


class _Every:
    """Blocks that use every operation of Bilinear: products with parameter matrices and
    scalars, with constant matrices on both sides and constant scalars, sums with
    constants, transposes, negations, differences and bmat with constant blocks."""

    strict = ("every",)

    @staticmethod
    def variables(r, n, m):
        return [tsf.lmis.VariableSpec("X", None, (2, 2), True),
                tsf.lmis.VariableSpec("Y", None, (1, 2), False)]

    @staticmethod
    def blocks(V, data, bmat):
        X, Y = V["X"], V["Y"]
        A0, A1 = data["A"]
        c, K, s = data["c"], data["K"], data["s"]
        G1 = A0 @ X + (A0 @ X).T - c * X + (K @ X) @ K.T + s * X
        low = Y - Y @ K
        G2 = bmat([[-X + (A1 @ X).T + (A1 @ X), low.T], [low, data["corner"]]])
        G3 = K - (X - 2.0 * X.T) * s + data["w"]["v"][1] * X - (-X)
        return {"every": [("G1", G1), ("G2", G2), ("G3", G3)]}


def _every_data(seed):
    rng = np.random.default_rng(seed)
    return {"A": [rng.normal(size=(2, 2)) for _ in range(2)], "c": rng.normal(),
            "w": {"v": list(rng.normal(size=(3,)))},
            "K": rng.normal(size=(2, 2)), "s": float(rng.normal()),
            "corner": np.array([[rng.normal()]])}


def test_every_operation_is_mapped_with_bounds_that_hold_exactly():
    data = _every_data(0)
    params = ("A", "c", "w")
    bmap = BilinearMap(_Every, data, params, 1, 2, 1)
    for seed in (1, 2):  # other parameter values, the same constants
        other = dict(data)
        fresh = _every_data(seed)
        other.update({k: fresh[k] for k in params})
        got = bmap(other)
        ref = Coefficients.of_method(_Every, other, 1, 2, 1)
        assert got.sizes == ref.sizes == [2, 3, 2]
        assert np.allclose(got.H, ref.H, rtol=0, atol=1e-12)
        assert np.allclose(got.h0, ref.h0, rtol=0, atol=1e-12)
        assert np.allclose(got.Habs, ref.Habs, rtol=1e-12, atol=0)
        # err bounds |H - H_exact|, H_exact in rational arithmetic on the given floats
        H, h0 = _exact_coefficients(_Every, other, _Every.variables(1, 2, 1))
        _assert_bounds_exact(got, H, h0)
        _assert_bounds_exact(ref, H, h0)
    # the constants are not parameters: other constants are not served
    changed = dict(data, K=data["K"] + 1.0)
    assert not bmap.matches(changed)


def test_theorem2_map_bounds_hold_in_rational_arithmetic():
    model = examples.random_model(3, 2, 2, 1)
    f = _form("global", model, 0.7)
    bmap = BilinearMap(f.method, f.data, f.parameters, f.r, f.n, f.m)
    got = bmap(f.data)
    H, h0 = _exact_coefficients(f.method, f.data, f.method.variables(f.r, f.n, f.m))
    _assert_bounds_exact(got, H, h0)
    assert bmap.summed >= 2 and bmap.depth < 100


def test_theta_reads_the_entries_in_the_map_order():
    from tsfuzzy._coefficients import data_at

    model = examples.random_model(4, 3, 2, 1)
    f = _form("global", model, 0.7)
    bmap = BilinearMap(f.method, f.data, f.parameters, f.r, f.n, f.m)

    def by_path(data):
        return np.concatenate([np.ravel(np.asarray(data_at(data, p), dtype=float))
                               for p in bmap.paths])
    assert np.array_equal(bmap.theta(f.data), by_path(f.data))
    # nested lists instead of arrays, and a dict in another key order: the same entries
    data = dict(f.data)
    data["A"] = [a.tolist() for a in f.data["A"]]
    data["weights"] = dict(reversed(list(f.data["weights"].items())))
    assert np.array_equal(bmap.theta(data), by_path(f.data))
    # entries of other shapes (the same numbers): read entry by entry, as the map's paths
    data["B"] = [np.ravel(b) for b in f.data["B"]]
    assert np.asarray(data["B"]).shape != np.asarray(f.data["B"]).shape
    assert np.array_equal(bmap.theta(data), by_path(f.data))


def test_layout_is_the_zero_coefficients():
    sizes, strict, labels = [2, 4, 1], [True, False, True], ["a", "b", "c"]
    lay = Coefficients.layout(5, sizes, strict, labels)
    ref = Coefficients([np.zeros((6, s, s)) for s in sizes], strict, labels)
    for name, value in vars(ref).items():
        mine = getattr(lay, name)
        if isinstance(value, dict):
            assert value.keys() == mine.keys()
            for k in value:
                assert all(np.array_equal(x, y) for x, y in zip(value[k], mine[k]))
        elif isinstance(value, np.ndarray):
            assert np.array_equal(value, mine), name
        else:
            assert value == mine, name


def test_the_evaluation_memo_is_per_thread():
    import threading

    model = examples.random_model(4, 3, 2, 1)
    f = _form("global", model, 0.7)
    ref = BilinearMap(f.method, f.data, f.parameters, f.r, f.n, f.m)(f.data)
    out = []

    def build():
        out.append(BilinearMap(f.method, f.data, f.parameters, f.r, f.n, f.m)(f.data))
    threads = [threading.Thread(target=build) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(out) == 4
    assert all(np.array_equal(c.H, ref.H) and np.array_equal(c.err, ref.err) for c in out)
