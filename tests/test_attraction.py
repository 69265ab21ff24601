"""Tests of tsfuzzy.attraction: the region of attraction each design proves on the plant.

* The quadratic PDC's proven level set lies in the region (checked independently on a
  sample of its boundary) and is the largest one (1.01 x its level reaches outside).
* The quadratic PDC posed for its region (``design_quadratic_region``, the method
  ``"quadratic-region"``) proves an ellipse at least as large (log det) as the plain
  design's largest level set inside the region.
* Each hypothesis's status is what the evidence says: the book's plants are built from
  their equations, so their premise bounds, ``zeta`` and the identity with the plant are
  proven and so are their regions; a sector model built from callables rests on
  sampled or grid-checked bounds and proves none; the certified verdict and the closed
  forms are proofs; Theorem 2 on a plant whose memberships depend on a driven state
  gives no guarantee; with every hypothesis proven the region is proven.
* Evidence, not proof: trajectories of the true plant from 0.99 x the boundary of the
  proven level set stay in the region and converge.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy import attraction
from tsfuzzy.paper import examples

PLANTS = {"pendulum": examples.inverted_pendulum, "double well": examples.double_well}


@pytest.fixture(scope="module", params=list(PLANTS))
def case(request):
    ex = PLANTS[request.param]()
    sm = ex.sector
    plain = tsf.design_quadratic(sm.model)
    region = tsf.designs.design_quadratic_region(sm.model)
    return {"name": request.param, "ex": ex, "sector": sm, "plain": plain,
            "region": region,
            "roa": {"plain": attraction.region_of_attraction(plain, sm),
                    "region": attraction.region_of_attraction(region, sm)}}


@pytest.fixture(scope="module")
def theorem3():
    sm = examples.inverted_pendulum().sector
    # chapter 10's parameters for the pendulum's sector model
    d = tsf.design_local(sm.model, alpha=0.005, phi=1000.0, mu=0.8, **sm.local_inputs)
    return sm, d, attraction.region_of_attraction(d, sm)


def _boundary(E: np.ndarray, k: int = 4001) -> np.ndarray:
    """Points of the boundary of {x'E^{-1}x <= 1} (n = 2)."""
    a = np.linspace(0.0, 2 * np.pi, k)
    return (np.linalg.cholesky(E) @ np.vstack([np.cos(a), np.sin(a)])).T


# -- the quadratic PDC's level set -------------------------------------------------------

@pytest.mark.parametrize("which", ["plain", "region"])
def test_the_proven_level_set_lies_in_the_region_and_is_the_largest(case, which):
    roa, xbar = case["roa"][which], case["sector"].xbar
    assert roa.ellipse is not None and roa.level > 0
    reach = np.abs(_boundary(roa.ellipse)).max(axis=0)
    assert np.all(reach <= xbar * (1 + 1e-12))  # the float sample's own rounding
    assert np.isclose(reach / xbar, 1.0, rtol=1e-6).any()  # it touches a face
    larger = np.abs(_boundary(1.01 * roa.ellipse)).max(axis=0)
    assert np.any(larger > xbar)
    assert roa.contains(0.99 * _boundary(roa.ellipse, 64)).all()
    assert not roa.contains(1.01 * _boundary(roa.ellipse, 64)).all()


def test_the_region_design_is_at_least_as_large(case):
    plain, region = case["roa"]["plain"], case["roa"]["region"]
    d = case["region"]
    assert d.verdict == "feasible" and d.method == "quadratic-region"
    assert np.all(np.diag(d.X) < d.xbar ** 2)
    assert region.log_det >= plain.log_det
    assert region.share >= plain.share
    assert np.isclose(region.log_det, d.log_det_X, atol=1e-5)  # its level is about 1
    assert region.label == tsf.methods.label("quadratic-region")


def test_the_closed_form_share_agrees_with_a_sample(case):
    sm = case["sector"]
    for roa in case["roa"].values():
        lo, hi = sm.region
        g = [np.linspace(a, b, 401) for a, b in zip(lo, hi)]
        X = np.stack(np.meshgrid(*g), axis=-1).reshape(-1, 2)
        assert abs(roa.contains(X).mean() - roa.share) < 0.01
        assert roa.share_how.startswith("closed form") and roa.resolution == 0
        # the ball and the box of the closed forms lie inside the ellipse
        assert roa.contains(roa.ball_radius * (1 - 1e-9) * np.eye(2)).all()
        corners = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]]) * sm.xbar
        assert roa.contains(roa.box_scale * (1 - 1e-9) * corners).all()
        assert not roa.contains(roa.box_scale * 1.001 * corners).all()


def test_the_hypotheses_say_what_the_evidence_is(case):
    sm = case["sector"]
    for roa in case["roa"].values():
        status = {h.name: h.status for h in roa.hypotheses}
        assert status == {"certified": "proven", "exact model": "proven",
                          "inside region": "proven"}
        # the bounds and the identity come from the plant's equations: proofs
        assert roa.status == "proven" and roa.ok and roa.rests_on == ()
        by = roa.hypothesis("exact model").by
        assert all(how in by for how in sm.provenance) and sm.identity in by
    assert all(how.startswith("proven: interval arithmetic") for how in sm.provenance)
    assert sm.identity.startswith("proven: ")


def _callable_double_well():
    A = [[[0, 1], [1, -1]], [[0, 0], [-1, 0]], [[0, 0], [0, -1]]]
    B = [[[0], [1]], [[0], [0]], [[0], [0]]]
    return tsf.sector.sector_model(
        A, B, [lambda x: x[0] ** 2, lambda x: x[1] ** 2],
        [lambda x: np.array([2 * x[0], 0.0 * x[0]]),
         lambda x: np.array([0.0 * x[1], 2 * x[1]])],
        [[-1.5, -1.5], [1.5, 1.5]], bounds=[(0.0, 2.25), None])


def test_a_sector_model_of_callables_proves_no_region():
    """Bounds given and checked on a grid, or found by sampling, and an identity the
    model cannot check: estimates, so the region is not proven."""
    sm = _callable_double_well()
    assert sm.provenance[0].startswith("given, checked on")
    assert sm.provenance[1].startswith("estimate")
    assert sm.identity == tsf.sector.IDENTITY_UNCHECKED
    roa = attraction.region_of_attraction(tsf.design_quadratic(sm.model), sm)
    assert roa.hypothesis("exact model").status == "estimated"
    assert roa.status == "not proven" and roa.rests_on == ("exact model",)
    assert "exact model" in roa.message and sm.identity in roa.hypothesis("exact model").by
    # an unproven identity alone keeps the region unproven
    eq_sm = examples.double_well().sector
    unproven = dataclasses.replace(eq_sm, identity="not proven: stated by the test")
    roa = attraction.region_of_attraction(tsf.design_quadratic(eq_sm.model), unproven)
    assert roa.status == "not proven" and roa.rests_on == ("exact model",)


def test_the_pendulum_share_of_the_plain_design_is_that_of_its_point(case):
    """The plain quadratic design's level set is that of whichever feasible point the
    solver returns (the issue's "about 18 %" was the point found before the blocks were
    normalised; about 10 % now): the design that maximises the region does better."""
    if case["name"] != "pendulum":
        pytest.skip("the issue's number is the pendulum's")
    assert 0.05 < case["roa"]["plain"].share < 0.5


def test_a_region_is_proven_when_every_hypothesis_is(case):
    sm = case["sector"]
    proven = dataclasses.replace(sm, provenance=tuple("proven: stated by the test"
                                                      for _ in sm.provenance))
    roa = attraction.region_of_attraction(case["plain"], proven)
    assert roa.status == "proven" and roa.ok and roa.message == "" and roa.rests_on == ()


# -- evidence on the plant ---------------------------------------------------------------

def _simulate(ex, design, x0, t_final=10.0):
    return tsf.simulate_plant(ex.plant, design, x0, (0.0, t_final),
                              t_eval=np.linspace(0.0, t_final, 201), stop_outside=False,
                              method="LSODA", rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("which", ["plain", "region"])
def test_plant_trajectories_from_the_boundary_stay_and_converge(case, which):
    ex, roa = case["ex"], case["roa"][which]
    d = case[which]
    Einv = np.linalg.inv(roa.ellipse)
    for x0 in 0.99 * _boundary(roa.ellipse, 7)[:-1]:
        res = _simulate(ex, d, x0)
        assert res.region_exit == np.inf
        V = np.einsum("ki,ij,kj->k", res.x, Einv, res.x)
        assert V.max() <= V[0] * (1 + 1e-6) <= 1  # the level set is invariant
        assert np.all(np.diff(V) <= 1e-6 * V[0])  # V decreases along the plant
        if which == "plain":
            assert np.abs(res.x[-1]).max() < 1e-2  # converged
        else:
            assert V[-1] < 0.9 * V[0]  # the largest ellipse is bought with slow modes


# -- Theorem 3 and Theorem 2 -------------------------------------------------------------

def test_theorem3_omega1_and_its_hypotheses(theorem3):
    sm, d, roa = theorem3
    assert d.verdict == "feasible"
    status = {h.name: h.status for h in roa.hypotheses}
    assert status["certified"] == "proven"
    assert status["zeta"] == "proven" and status["exact model"] == "proven"
    assert status["well posed"] == "proven"  # two rules... one input, sum mu > r - 1
    for name, family in (("inside box", "omega1"), ("hdot bound", "Q"),
                         ("loop factors", "X")):
        m = d.family_margins[family]
        assert status[name] == ("proven" if m <= 0 else "within tolerance"), (name, m)
    # the non-strict families are posed with the margin NONSTRICT_MARGIN, so they hold
    # as the theorem states them (<= 0), and nothing rests on a tolerance
    assert all(m <= 0 for m in d.family_margins.values()), d.family_margins
    assert roa.status == "proven" and roa.rests_on == ()
    assert sm.zeta_provenance in roa.hypothesis("zeta").by
    assert roa.level == 1.0 and roa.ellipse is None
    assert roa.share_how.startswith("sampled") and roa.ball_how.startswith("sampled")
    # against doa.level_set's polygon area of the same set
    level = tsf.doa.level_set(sm.model, d.P, sm.xbar, resolution=201)
    assert abs(roa.share - level.area_polygon / np.prod(2 * sm.xbar)) < 0.01
    assert 0.70 < roa.share < 0.80  # "about 76 %" in the issue
    assert roa.contains(np.zeros(2)) and roa.contains(0.99 * roa.ball_radius * np.eye(2)).all()


def test_theorem2_gives_no_guarantee_where_the_input_drives_a_premise():
    sm = examples.double_well().sector
    d = tsf.design_global(sm.model, alpha=0.05, phi=1.0)
    assert d.verdict == "feasible"
    roa = attraction.region_of_attraction(d, sm)
    assert roa.status == "no guarantee" and not roa.ok
    h = roa.hypothesis("hdot bound")
    assert h.status == "not established" and "x2" in h.by and "input" in h.by
    assert roa.message.startswith("no guarantee on the plant")
    assert np.isnan(roa.share) and np.isnan(roa.ball_radius)
    assert roa.hypothesis("inside region").status == "proven" and roa.level > 0


def _undriven_sector():
    # x1dot = x2, x2dot = -sin(x1) - x2 + u: the premise z = sin(x1)/x1 depends on x1 only,
    # whose derivative does not involve the input
    def z(x):
        return np.sinc(np.asarray(x)[0] / np.pi)

    def dz(x):
        t = float(np.asarray(x)[0])
        d = -t / 3 if abs(t) < 1e-6 else (t * np.cos(t) - np.sin(t)) / t ** 2
        return np.array([d, 0.0])

    A = [[[0.0, 1.0], [0.0, -1.0]], [[0.0, 0.0], [-1.0, 0.0]]]
    B = [[0.0], [1.0]]
    return tsf.sector_model(A, B, [z], [dz], [1.0, 1.0])


def test_theorem2_where_the_bound_holds_a_priori():
    sm = _undriven_sector()
    d = tsf.design_global(sm.model, alpha=0.05, phi=5.0)
    assert d.verdict == "feasible"
    roa = attraction.region_of_attraction(d, sm, resolution=101)
    h = roa.hypothesis("hdot bound")
    assert h.status == "estimated", h.by  # zeta (and the independence of x2) sampled
    assert roa.status == "not proven" and "hdot bound" in roa.rests_on
    assert 0 < roa.share < 1 and roa.share_how.startswith("sampled")
    assert roa.resolution == 101
    tight = tsf.design_global(sm.model, alpha=0.05, phi=0.1)
    if tight.verdict == "feasible":
        assert attraction.region_of_attraction(tight, sm).hypothesis(
            "hdot bound").status == "not established"


def test_theorem2_is_proven_where_the_bound_holds_a_priori_on_equations():
    """The same plant written as equations: zeta is proven, and so is the a priori
    bound on hdot (the premise depends on x1 only, whose derivative x2 is undriven)."""
    import sympy as sp

    from tsfuzzy import equations as teq

    x1, x2, u, z = sp.symbols("x1 x2 u z")
    eqs = teq.plant_equations([x1, x2], [u], {z: sp.sinc(x1)}, A=[[0, 1], [-z, -1]],
                              B=[[0], [1]], field=[x2, -sp.sin(x1) - x2 + u])
    sm = eqs.sector_model([1.0, 1.0])
    d = tsf.design_global(sm.model, alpha=0.05, phi=5.0)
    assert d.verdict == "feasible"
    roa = attraction.region_of_attraction(d, sm, resolution=101)
    h = roa.hypothesis("hdot bound")
    assert h.status == "proven", h.by
    assert roa.status == "proven" and roa.rests_on == ()
    # the a priori bound: max |dh/dx1| max |x2| on the box, below the design's phi = 5
    G = np.abs(np.concatenate(sm.zeta)).max(axis=0)
    assert G[1] == 0 and G[0] * 1.0 <= 5.0


# -- bad input ---------------------------------------------------------------------------

def test_bad_input_is_refused(case):
    sm, d = case["sector"], case["plain"]
    with pytest.raises(TypeError, match="design"):
        attraction.region_of_attraction("quadratic", sm)
    with pytest.raises(TypeError, match="sector"):
        attraction.region_of_attraction(d, sm.model)
    other = tsf.design_quadratic(examples.stabilization_example(0.0, 1.0))
    with pytest.raises(ValueError, match="sector.model"):
        attraction.region_of_attraction(other, sm)
    with pytest.raises(ValueError, match="resolution"):
        attraction.region_of_attraction(d, sm, resolution=100)
    with pytest.raises(ValueError, match="status"):
        attraction.Hypothesis("x", "y", "probably", "z")


def test_a_region_without_the_origin_proves_nothing():
    well = examples.double_well()
    A = [[[0.0, 1.0], [1.0, -1.0]], [[0.0, 0.0], [-1.0, 0.0]], [[0.0, 0.0], [0.0, -1.0]]]
    sm = tsf.sector_model(A, [[0.0], [1.0]], list(well.sector.premises),
                          list(well.sector.premise_gradients), [[0.2, -1.0], [1.5, 1.0]])
    d = tsf.design_quadratic(sm.model)
    roa = attraction.region_of_attraction(d, sm)
    assert roa.status == "no guarantee"
    assert roa.hypothesis("inside region").status == "not holding"
    with pytest.raises(ValueError, match="origin"):
        tsf.designs.design_quadratic_region(sm.model)


def test_design_quadratic_region_checks_its_arguments():
    model = examples.double_well().sector.model
    with pytest.raises(ValueError, match="xbar"):
        tsf.designs.design_quadratic_region(model, xbar=[2.0, 1.0])
    with pytest.raises(ValueError, match="input_bound"):
        tsf.designs.design_quadratic_region(model, input_bound=-1.0)
    with pytest.raises(ValueError, match="xbar is required"):
        tsf.designs.design_quadratic_region(examples.stabilization_example(0.0, 1.0))
    with pytest.raises(TypeError):
        tsf.designs.design_quadratic_region("model")
    small = tsf.designs.design_quadratic_region(model, xbar=[1.0, 0.5])
    assert small.verdict == "feasible"
    assert np.all(np.diag(small.X) < np.array([1.0, 0.25]))


def test_an_input_bound_holds_on_the_ellipse():
    model = examples.double_well().sector.model
    d = tsf.designs.design_quadratic_region(model, input_bound=2.0)
    assert d.verdict == "feasible" and set(d.family_margins) == {"quadratic", "faces",
                                                                  "input"}
    pts = _boundary(d.X, 721)
    u = np.einsum("jmn,kn->kjm", d.K, pts)  # every rule's K_j x on the ellipse
    assert np.abs(u).max() <= 2.0 * (1 + 1e-6)


def test_the_method_is_declared_once_in_the_registry():
    spec = tsf.methods.get("quadratic-region")
    assert spec.objective == "logdet" and spec.inputs == ("xbar",)
    assert spec.strict == tsf.methods.QUADRATIC_REGION_FAMILIES
    assert spec.bound == "none" and not spec.derivative_gain and not spec.local
    assert "quadratic-region" in tsf.methods.BOOK_METHODS
    assert [s.name for s in spec.variables(2, 2, 1)] == ["H", "M", "M"]
