"""Tests of tsfuzzy.paper.readings and of the reading options of tsfuzzy.local."""

from __future__ import annotations

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples, readings

EX = examples.doa_example()
MODEL, XBAR, ZETA = EX.model, EX.xbar, EX.zeta
# the matrices printed in the paper (section 3.2.1), P_2 with its lower off-diagonal entry
K_P = np.array([[[13.755, -11.2376]], [[14.9228, -14.5855]]])
L_P = np.array([[[-0.1496, 0.1481]], [[0.1496, -0.1481]]])
P_P = np.array([[[0.3621, -0.1559], [-0.1559, 0.1227]],
                [[0.2596, -0.1136], [-0.1136, 0.1296]]])
BOX25 = np.array([2.5, XBAR[1]])


def test_q_forms_change_only_the_q_blocks_as_documented():
    V = {"T": [np.eye(2)] * 2, "R": np.eye(2), "S": [K_P[0], K_P[1]], "U": [L_P[0], L_P[1]],
         "H": np.eye(2)}
    A, B = list(MODEL.A), list(MODEL.B)
    phi, mu = np.full(2, 28.5), np.full(2, 0.83)
    verts = tsf.derivative_vertices(-phi, phi)
    fam = {form: tsf.lmis.local_blocks(V, A, B, 0.006, phi, mu, XBAR, ZETA, verts, np.block,
                                        q_form=form) for form in tsf.lmis.Q_FORMS}
    base, nomu, pdc = (dict(fam[f]["Q"]) for f in ("statement", "no-mu", "pdc"))
    label = "Q[0,0,v0,q0,l0]"
    # the corner
    assert base[label][-1, -1] == pytest.approx(-(0.83 * 28.5) ** 2)
    assert nomu[label][-1, -1] == pytest.approx(-28.5 ** 2)
    assert pdc[label][-1, -1] == pytest.approx(-28.5 ** 2)
    # the row: no-mu keeps the U terms, pdc drops them
    np.testing.assert_allclose(nomu[label][-1, :-1], base[label][-1, :-1])
    row = ZETA[0][0] @ (A[0] + B[0] @ K_P[0])
    np.testing.assert_allclose(pdc[label][-1, :-1], row)
    assert not np.allclose(base[label][-1, :-1], row)
    # the other families do not change
    for f in ("omega1", "X", "lyapQF"):
        for (la, a), (lb, b) in zip(fam["statement"][f], fam["pdc"][f]):
            assert la == lb and np.array_equal(a, b)


def test_x_corner_options():
    V = {"T": [np.eye(2)] * 2, "R": np.eye(2), "S": [K_P[0], K_P[1]], "U": [L_P[0], L_P[1]],
         "H": np.eye(2)}
    phi, mu = np.full(2, 28.5), np.full(2, 0.83)
    verts = tsf.derivative_vertices(-phi, phi)
    for corner, value in (("(1-mu)^2", (1 - 0.83) ** 2), ("1-mu^2", 1 - 0.83 ** 2)):
        fam = tsf.lmis.local_blocks(V, list(MODEL.A), list(MODEL.B), 0.006, phi, mu, XBAR,
                                     ZETA, verts, np.block, x_corner=corner)
        assert all(blk[-1, -1] == pytest.approx(-value) for _, blk in fam["X"])


def test_design_local_certifies_the_variant_it_solves():
    d = tsf.design_local(MODEL, alpha=0.006, phi=28.5, mu=0.83, xbar=BOX25, zeta=ZETA, q_form="pdc",
                         x_corner="1-mu^2")
    assert d.feasible
    fam = tsf.certificates.evaluate_local_blocks(MODEL, d.variables, 0.006, 28.5, 0.83, BOX25, ZETA,
                                          q_form="pdc", x_corner="1-mu^2")
    assert max(np.linalg.eigvalsh(b).max() for _, b in fam["Q"]) <= d.tol
    # the variant's design need not satisfy the statement's Q blocks
    stated = tsf.certificates.evaluate_local_blocks(MODEL, d.variables, 0.006, 28.5, 0.83, BOX25,
                                             ZETA)
    assert max(np.linalg.eigvalsh(b).max() for _, b in stated["Q"]) > d.tol


def test_default_reading_is_the_statement():
    a = tsf.certificates.gain_form_margins(MODEL, K_P, L_P, P_P, 28.5, 0.83, XBAR, ZETA)
    b = tsf.certificates.gain_form_margins(MODEL, K_P, L_P, P_P, 28.5, 0.83, XBAR, ZETA,
                                    q_form="statement", x_corner="(1-mu)^2")
    assert a == b


def test_diagnose_the_printed_matrices():
    rds = [readings.Reading("as stated", XBAR),
           readings.Reading("all three", BOX25, q_form="pdc", x_corner="1-mu^2")]
    stated, best = readings.diagnose(MODEL, K_P, L_P, P_P, rds, 0.006, 28.5, 0.83, ZETA)
    assert stated.violated == {"omega1": 3, "Q": 12, "X": 8}
    assert best.violated["Q"] == 0 and best.violated["X"] == 0
    assert best.violated["omega1"] <= 1  # the active box block, at rounding level
    assert max(best.printed_margins["omega1"].values()) < 1e-4
    assert best.difference["P"] < 0.01 < stated.difference["P"]
    assert best.design.feasible and best.reading.name == "all three"


def test_decrease_margin_detects_a_destabilising_gain():
    assert readings.decrease_margin(MODEL, K_P, L_P, P_P, phi=28.5) < 0
    assert readings.decrease_margin(MODEL, -K_P, L_P, P_P, phi=28.5) > 0


def test_common_ellipse_is_inside_every_inverse():
    H, logdet = readings.common_ellipse(P_P)
    for Pi in P_P:
        assert np.linalg.eigvalsh(np.linalg.inv(Pi) - H).min() >= -1e-6
    assert logdet == pytest.approx(np.linalg.slogdet(H)[1])
    # a single P gives its own inverse
    H1, _ = readings.common_ellipse(P_P[:1])
    np.testing.assert_allclose(H1, np.linalg.inv(P_P[0]), rtol=1e-5)


def test_rounding_margins_are_below_the_unperturbed_values():
    P_sym = 0.5 * (P_P + P_P.transpose(0, 2, 1))
    plain = tsf.certificates.gain_form_margins(MODEL, K_P, L_P, P_sym, 28.5, 0.83, XBAR, ZETA,
                                        by_block=True)
    low = readings.rounding_margins(MODEL, K_P, L_P, P_sym, 28.5, 0.83, XBAR, ZETA, n=30)
    for fam in plain:
        assert set(low[fam]) == set(plain[fam])
        # the minimum over draws is at most the value at a draw near the printed numbers
        assert all(low[fam][k] <= plain[fam][k] + 1e-3 for k in plain[fam])
    assert low["omega1"]["omega1[0,1]"] < 0 < plain["omega1"]["omega1[0,1]"]


def test_bad_input():
    with pytest.raises(ValueError, match="q_form must be one of"):
        tsf.design_local(MODEL, alpha=0.006, phi=28.5, mu=0.83, xbar=XBAR, zeta=ZETA, q_form="other")
    with pytest.raises(ValueError, match="x_corner must be one of"):
        tsf.certificates.gain_form_margins(MODEL, K_P, L_P, P_P, 28.5, 0.83, XBAR, ZETA,
                                    x_corner="1-mu")
    with pytest.raises(ValueError, match="q_form must be one of"):
        readings.Reading("x", XBAR, q_form="none")
    with pytest.raises(ValueError, match="P must be symmetric"):
        readings.decrease_margin(MODEL, K_P, L_P,
                                 np.array([[[1.0, 0.1], [0.0, 1.0]]] * 2), phi=28.5)
    with pytest.raises(ValueError, match="K must have shape"):
        readings.diagnose(MODEL, K_P[0], L_P, P_P, [], 0.006, 28.5, 0.83, ZETA)
    with pytest.raises(TypeError, match="readings must be"):
        readings.diagnose(MODEL, K_P, L_P, P_P, ["as stated"], 0.006, 28.5, 0.83, ZETA)
    with pytest.raises(ValueError, match="positive definite"):
        readings.common_ellipse(-P_P)
    with pytest.raises(ValueError, match="n must be a positive integer"):
        readings.rounding_margins(MODEL, K_P, L_P, P_P, 28.5, 0.83, XBAR, ZETA, n=0)


def test_a_variant_design_says_so_in_its_method():
    d = tsf.design_local(MODEL, alpha=0.006, phi=28.5, mu=0.83, xbar=BOX25, zeta=ZETA, q_form="no-mu")
    assert d.method == "local [q_form=no-mu, x_corner=(1-mu)^2]"
    assert tsf.design_local(MODEL, alpha=0.006, phi=28.5, mu=0.83, xbar=XBAR, zeta=ZETA).method == "local"
