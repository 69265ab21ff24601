"""The log det form of Theorem 3 assembled with numpy for Clarabel (its direct path).

cvxpy compiles Theorem 3's problem expression by expression, with the model data as
constants: at four rules (1100 blocks) that took 47-88 s against 1-3 s of Clarabel, at
every design. Here the same problem is handed to Clarabel without cvxpy:

* the blocks' coefficients at the data. Those of eq-qii / eq-qij and eq-xiuq (all but a
  few dozen of the blocks: ``p r (r + 1) / 2 sum_v s_v`` and ``r sum_v s_v``) are
  assembled vectorised over the blocks (``bordered_rows``); the others (eq-theo-suff,
  eq-omega1, eq-lyapqf) by evaluating the block functions of :mod:`tsfuzzy.lmis` on
  affine variables (``Coefficients.of_method``'s evaluation). The first assembly of
  each structure is checked against the block functions evaluated with numpy at a
  random point (``LogDet.check``), as the fast path is checked against cvxpy's own data;
* the corner scaling of ``Formulation.scale_corners`` (a congruence: the same
  condition), applied to the rows of those blocks;
* ``max log det H`` as cvxpy writes it: ``[[H, Z], [Z', diag(Z)]] >= 0`` with ``Z``
  lower triangular and ``t_k <= log Z_kk`` (one exponential cone each), maximise
  ``sum_k t_k``.

Nothing of the structure depends on the data but the sizes, so one ``LogDet`` serves
every design of a structure (it is what the cache of compiled problems holds); each
solve assembles its data (about 0.1 s at four rules) and calls Clarabel once, with the
caller's settings as cvxpy would pass them. The answer is certified like any other: the
blocks re-evaluated with numpy, unscaled, from the decision variables read back.
``tests/test_local.py`` compares the assembly with the block functions and the designs
with those of the cvxpy path.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import sparse

from .._coefficients import (
    Coefficients,
    affine_bmat,
    affine_variables,
    group_variables,
    np_bmat,
    svec_index,
    variable_layout,
)
from ..lmis import Q_FORMS, X_CORNERS, VariableSpec
from .cache import buffer_bytes
from .clarabel import run_clarabel
from .fast_path import clarabel_settings, cvxpy_status
from .formulation import Formulation

#: Relative agreement asked of the assembly and the block functions at a random point.
CHECK_RTOL = 1e-9


def row_pattern(sizes: list[int]) -> dict[str, np.ndarray]:
    """Per ``svec`` row of blocks of ``sizes`` stacked: its block (``block``), its entry
    ``(ii, jj)`` in the block, the block's size ``s`` and the row's ``svec`` weight ``w``
    (1 on the diagonal, sqrt 2 off it)."""
    sizes = np.asarray(sizes, dtype=int)
    d = sizes * (sizes + 1) // 2
    block = np.repeat(np.arange(len(sizes)), d)
    pos = np.arange(int(d.sum())) - np.repeat(np.cumsum(d) - d, d)
    s_row = sizes[block]
    ii, jj, w = (np.zeros(len(block), dtype=int), np.zeros(len(block), dtype=int),
                 np.zeros(len(block)))
    for size in np.unique(sizes):
        at = s_row == size
        pi, pj, pw = svec_index(int(size))
        ii[at], jj[at], w[at] = pi[pos[at]], pj[pos[at]], pw[pos[at]]
    return {"block": block, "ii": ii, "jj": jj, "s": s_row, "w": w}


def row_scale(pattern: dict[str, np.ndarray], h0: np.ndarray,
              scaled: np.ndarray) -> np.ndarray:
    """The factor of every ``svec`` row under ``D = diag(I, 1 / sqrt(-c))`` on the blocks
    marked in ``scaled`` (``c`` a block's constant last diagonal entry, from ``h0``):
    ``d`` on the last column's off-diagonal entries, ``d^2`` on the corner, 1 elsewhere.
    Raises ``ValueError`` if a scaled block's corner is not negative."""
    ii, jj, s_row, block = pattern["ii"], pattern["jj"], pattern["s"], pattern["block"]
    corner = (ii == s_row - 1) & (jj == s_row - 1)
    c = np.zeros(len(scaled))
    c[block[corner]] = h0[corner]
    if np.any(~(c[scaled] < 0)):
        raise ValueError("a block whose corner is scaled has a corner that is not "
                         "negative")
    d = np.ones(len(scaled))
    d[scaled] = 1.0 / np.sqrt(-c[scaled])
    db = d[block]
    return np.where(corner, db * db, np.where(jj == s_row - 1, db, 1.0))


def _offsets(specs: list[VariableSpec]) -> tuple[dict[str, list[int]], int]:
    """The first coordinate of every variable, by name (a list over the index)."""
    offsets, nx = variable_layout(specs)
    out: dict[str, list[int]] = {}
    for spec, (o, _) in zip(specs, offsets, strict=True):
        out.setdefault(spec.name, []).append(o)
    return out, nx


def _tri(n: int) -> np.ndarray:
    """``tri[a, b]``: the position of entry ``(min, max)`` in ``svec`` order (upper
    triangle by columns), the coordinate of a symmetric variable's ``(a, b)`` entry."""
    ii, jj, _ = svec_index(n)
    tri = np.zeros((n, n), dtype=int)
    tri[ii, jj] = np.arange(len(ii))
    tri[jj, ii] = np.arange(len(ii))
    return tri


def bordered_rows(data: dict, offsets: dict[str, list[int]], nx: int, r: int, n: int,
                  m: int, derivative_gain: bool) -> tuple[list, list, list, list]:
    """Theorem 3's Q blocks (eq-qii, eq-qij) and X blocks (eq-xiuq), vectorised.

    Every such block is ``[[-T_i (- T_j), low'], [low, c]]`` with ``low`` linear in ``R``,
    ``S`` and ``U`` (:func:`tsfuzzy.lmis.local_blocks`: the same blocks in the same
    order). Returns, per family ``"Q"`` then ``"X"``, the unweighted ``svec`` rows of the
    blocks' symmetric parts: ``(H, h0, sizes)`` with ``H`` a CSR ``(rows, nx)`` matrix,
    as lists of two.
    """
    A, B = np.asarray(data["A"], dtype=float), np.asarray(data["B"], dtype=float)
    phi, mu = np.asarray(data["phi"], dtype=float), data.get("mu")
    q_form = data.get("q_form", Q_FORMS[0])
    x_corner = data.get("x_corner", X_CORNERS[0])
    vertices = np.asarray(data["vertices"], dtype=float)
    zeta = [np.asarray(z, dtype=float) for z in data["zeta"]]
    use_u = derivative_gain and mu is not None
    if use_u:
        mu = np.asarray(mu, dtype=float)
    s = n + 1
    nrow = s * (s + 1) // 2
    ii, jj, _ = svec_index(s)
    top = np.flatnonzero(jj < n)         # the -T entries (a <= b < n)
    col = np.flatnonzero((jj == n) & (ii < n))  # low[c] at row (c, n), in order of c
    tri = _tri(n)[ii[top], jj[top]]      # coordinate of T's (a, b) entry
    oT = np.asarray(offsets["T"])
    oR = offsets["R"][0]
    oS = np.asarray(offsets["S"])
    oU = np.asarray(offsets["U"]) if use_u else None
    zrows = np.concatenate(zeta) if zeta else np.zeros((0, n))
    zfirst = np.concatenate([[0], np.cumsum([len(z) for z in zeta])])
    zA = np.einsum("qa,iab->qib", zrows, A)  # (Nz, r, n): z A_i
    zB = np.einsum("qa,iab->qib", zrows, B)  # (Nz, r, m): z B_i

    # -- the blocks, in the order of local_blocks: v, q, vertex, i, j >= i (Q); v, q, i (X)
    qv, qq, ql, qi, qj = [], [], [], [], []
    xv, xq, xi = [], [], []
    pairs = [(i, j) for i in range(r) for j in range(i, r)]
    P = np.array(pairs, dtype=int).reshape(-1, 2)
    for v in range(r):
        for q in range(len(zeta[v])):
            zi = zfirst[v] + q
            for ell in range(len(vertices)):
                qv.append(np.full(len(P), v))
                qq.append(np.full(len(P), zi))
                ql.append(np.full(len(P), ell))
                qi.append(P[:, 0])
                qj.append(P[:, 1])
            if use_u:
                xv.append(np.full(r, v))
                xq.append(np.full(r, zi))
                xi.append(np.arange(r))
    out_H, out_h0, out_sizes = [], [], []

    def cat(parts: list) -> np.ndarray:
        return np.concatenate(parts) if parts else np.zeros(0, dtype=int)

    # Q
    v_, z_, l_, i_, j_ = (cat(x) for x in (qv, qq, ql, qi, qj))
    nb = len(v_)
    pair = (i_ != j_).astype(float)
    base = np.arange(nb) * nrow
    rows, cols, vals = [], [], []
    # -T_i and, for a pair, -T_j
    for which, w in ((i_, np.ones(nb)), (j_, pair)):
        rows.append(base[:, None] + top[None, :])
        cols.append(oT[which][:, None] + tri[None, :])
        vals.append(np.broadcast_to(-w[:, None], (nb, len(top))))
    # low[c] = sum_a (z A_i + z A_j)[a] R[a, c] + sum_e (z B_i)[e] S_j[e, c]
    #          + (z B_j)[e] S_i[e, c] + sum_{w != v} vert_w (z B_i + z B_j)[e] U_w[e, c]
    a_, c_ = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    zAij = zA[z_, i_] + pair[:, None] * zA[z_, j_]  # (nb, n)
    rows.append(base[:, None, None] + col[c_][None])
    cols.append(np.broadcast_to(oR + a_ + c_ * n, (nb, n, n)))
    vals.append(zAij[:, :, None] * np.ones((1, 1, n)))
    e_, c2 = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    for own, other, w in ((j_, i_, np.ones(nb)), (i_, j_, pair)):
        rows.append(base[:, None, None] + col[c2][None])
        cols.append(oS[own][:, None, None] + (e_ + c2 * m)[None])
        vals.append((w[:, None] * zB[z_, other])[:, :, None] * np.ones((1, 1, n)))
    if use_u and q_form != "pdc":
        zBij = zB[z_, i_] + pair[:, None] * zB[z_, j_]  # (nb, m)
        for w in range(r):
            coef = vertices[l_, w] * (v_ != w)
            rows.append(base[:, None, None] + col[c2][None])
            cols.append(np.broadcast_to(oU[w] + e_ + c2 * m, (nb, m, n)))
            vals.append((coef[:, None] * zBij)[:, :, None] * np.ones((1, 1, n)))
    if use_u and q_form == "statement":
        corner = -(mu ** 2) * phi ** 2
    else:
        corner = -(phi ** 2)
    h0 = np.zeros(nb * nrow)
    h0[base + nrow - 1] = corner[v_] * (1.0 + pair)
    out_H.append(_csr(rows, cols, vals, nb * nrow, nx))
    out_h0.append(h0)
    out_sizes.append([s] * nb)

    # X
    v_, z_, i_ = (cat(x) for x in (xv, xq, xi))
    nb = len(v_)
    base = np.arange(nb) * nrow
    if nb:
        rows = [base[:, None] + top[None, :]]
        cols = [oT[i_][:, None] + tri[None, :]]
        vals = [np.broadcast_to(-1.0, (nb, len(top)))]
        rows.append(base[:, None, None] + col[c2][None])
        cols.append(oU[v_][:, None, None] + (e_ + c2 * m)[None])
        vals.append(zB[z_, i_][:, :, None] * np.ones((1, 1, n)))
        xc = -((1 - mu) ** 2) if x_corner == X_CORNERS[0] else -(1 - mu ** 2)
        h0 = np.zeros(nb * nrow)
        h0[base + nrow - 1] = xc[v_]
        out_H.append(_csr(rows, cols, vals, nb * nrow, nx))
        out_h0.append(h0)
        out_sizes.append([s] * nb)
    else:
        out_H.append(sparse.csr_matrix((0, nx)))
        out_h0.append(np.zeros(0))
        out_sizes.append([])
    return out_H, out_h0, out_sizes, ["Q", "X"]


def _csr(rows: list, cols: list, vals: list, nrows: int, nx: int) -> sparse.csr_matrix:
    r_ = np.concatenate([np.ravel(x) for x in rows])
    c_ = np.concatenate([np.ravel(x) for x in cols])
    v_ = np.concatenate([np.ravel(x) for x in vals])
    keep = v_ != 0
    return sparse.csr_matrix((v_[keep], (r_[keep], c_[keep])), shape=(nrows, nx))


class LogDet:
    """``max log det H`` subject to the blocks of a local method, for Clarabel.

    The decision vector is ``(x, z, t)``: ``x`` the method's coordinates
    (:func:`tsfuzzy._coefficients.variable_layout`), ``z`` the ``n (n + 1) / 2`` entries
    of the lower-triangular ``Z`` (by columns), ``t`` one per diagonal entry. Strict
    families are posed ``<= -eps I``, the others ``<= 0``; the blocks of
    ``form.scale_corners`` under their corner congruence.
    """

    def __init__(self, form: Formulation, specs: list[VariableSpec]) -> None:
        import clarabel  # noqa: F401 - fail here (and fall back) if Clarabel is missing

        if form.objective != "logdet" or not form.method.local:
            raise ValueError("the log det assembly poses the local methods of Theorem 3")
        self.form = form
        self.specs = specs
        self.layout, self.nx = variable_layout(specs)
        self.offsets, _ = _offsets(specs)
        self.n = n = form.n
        self.nz = n * (n + 1) // 2
        self.nvar = self.nx + self.nz + n
        self.checked = False
        self._logdet_rows()
        #: the bytes of the arrays built here (the formulation and the specs are
        #: counted by their owner; the data of each solve are assembled then, not kept)
        self._nbytes = buffer_bytes(self.layout, self.offsets, self.tail_A, self.tail_b,
                                    self.q)

    def nbytes(self) -> int:
        """The bytes of this assembly's own arrays (computed when it was built)."""
        return self._nbytes

    def _logdet_rows(self) -> None:
        """The constant rows of ``[[H, Z], [Z', diag(Z)]] >= 0`` and the exponential
        cones ``(t_k, 1, Z_kk)``, in ``A x + s = b`` form."""
        n, nx = self.n, self.nx
        oH = self.offsets["H"][0]
        zi, zj = np.tril_indices(n)  # Z[p, q], p >= q
        order = np.lexsort((zi, zj))  # by columns
        zi, zj = zi[order], zj[order]
        zpos = {(int(p), int(q)): nx + k for k, (p, q) in enumerate(zip(zi, zj))}
        tri = _tri(n)
        ii, jj, w = svec_index(2 * n)
        rows, cols, vals = [], [], []
        for k, (a, b) in enumerate(zip(ii, jj)):
            if b < n:                      # H[a, b]
                rows.append(k), cols.append(oH + tri[a, b]), vals.append(-w[k])
            elif a < n:                    # Z[a, b - n], lower triangular
                if a >= b - n:
                    rows.append(k), cols.append(zpos[(a, b - n)]), vals.append(-w[k])
            elif a == b:                   # diag(Z)
                rows.append(k), cols.append(zpos[(a - n, a - n)]), vals.append(-1.0)
        psd = sparse.csr_matrix((vals, (rows, cols)), shape=(len(ii), self.nvar))
        exp_rows, exp_cols, exp_vals, exp_b = [], [], [], []
        for k in range(n):
            base = 3 * k
            exp_rows += [base, base + 2]
            exp_cols += [nx + self.nz + k, zpos[(k, k)]]
            exp_vals += [-1.0, -1.0]
            exp_b += [0.0, 1.0, 0.0]
        expo = sparse.csr_matrix((exp_vals, (exp_rows, exp_cols)), shape=(3 * n, self.nvar))
        self.tail_A = sparse.vstack([psd, expo]).tocsr()
        self.tail_b = np.concatenate([np.zeros(len(ii)), np.array(exp_b)])
        self.q = np.zeros(self.nvar)
        self.q[nx + self.nz:] = -1.0

    def rows(self, data: dict) -> tuple[sparse.csr_matrix, np.ndarray, list, list]:
        """``(H, h0, sizes, families)``: every block's unweighted ``svec`` rows at
        ``data`` (unscaled), in the order of the method's families."""
        f = self.form
        r, n, m = f.r, f.n, f.m
        empty = dict(data, zeta=[np.zeros((0, n))] * r)  # every family but Q and X
        fams = f.method.blocks(affine_variables(self.specs), empty, affine_bmat)
        small = {}
        for fam, blocks in fams.items():
            if blocks:
                coef = Coefficients([G.c for _, G in blocks], [False] * len(blocks))
                small[fam] = (sparse.csr_matrix(coef.H), coef.h0, coef.sizes)
        big_H, big_h0, big_sizes, big_names = bordered_rows(
            data, self.offsets, self.nx, r, n, m, f.method.derivative_gain)
        for name, H, h0, sizes in zip(big_names, big_H, big_h0, big_sizes, strict=True):
            if sizes:
                small[name] = (H, h0, sizes)
        Hs, h0s, sizes, families = [], [], [], []
        for fam in fams:  # the method's order
            if fam in small:
                H, h0, sz = small[fam]
                Hs.append(H)
                h0s.append(h0)
                sizes += list(sz)
                families += [fam] * len(sz)
        return sparse.vstack(Hs).tocsr(), np.concatenate(h0s), sizes, families

    def check(self, data: dict, H: sparse.csr_matrix, h0: np.ndarray,
              sizes: list[int]) -> None:
        """Compare the rows with the block functions evaluated with numpy at a random
        point; raise ``RuntimeError`` if they differ."""
        f = self.form
        x = np.random.default_rng(0).uniform(-1.0, 1.0, self.nx)
        V = group_variables(self.specs, lambda spec: self._unpack(spec, x))
        want = []
        for blocks in f.method.blocks(V, data, np_bmat).values():
            for _, G in blocks:
                ii, jj, _ = svec_index(G.shape[0])
                want.append(0.5 * (G[ii, jj] + G[jj, ii]))
        want = np.concatenate(want)
        got = H @ x + h0
        scale = 1.0 + np.abs(want).max()
        if want.shape != got.shape or np.abs(got - want).max() > CHECK_RTOL * scale:
            raise RuntimeError("the assembled log det problem differs from the blocks")

    def _unpack(self, spec: VariableSpec, x: np.ndarray) -> np.ndarray:
        k = self.specs.index(spec)
        o, size = self.layout[k]
        v = x[o:o + size]
        if spec.symmetric:
            ii, jj, _ = svec_index(spec.shape[0])
            M = np.zeros(spec.shape)
            M[ii, jj] = v
            M[jj, ii] = v
            return M
        return v.reshape(spec.shape, order="F")

    def assemble(self, data: dict) -> tuple[Any, np.ndarray, list]:
        """``(A, b, cones)`` of Clarabel's ``A x + s = b`` at ``data``."""
        import clarabel

        f = self.form
        H, h0, sizes, families = self.rows(data)
        if not self.checked:
            self.check(data, H, h0, sizes)
            self.checked = True
        pattern = row_pattern(sizes)
        scaled = np.array([fam in f.scale_corners for fam in families])
        scale = row_scale(pattern, h0, scaled) if scaled.any() else 1.0
        strict = np.array([fam in f.method.strict for fam in families])[pattern["block"]]
        diag = pattern["ii"] == pattern["jj"]
        w = pattern["w"]
        ws = w * scale
        # s = -(D G D) - eps I  in svec:  A x + s = b  with  A = svec(D G_j D), b = -...
        A_blocks = sparse.csr_matrix(H.multiply(ws[:, None]))
        A_blocks = sparse.hstack([A_blocks, sparse.csr_matrix((len(h0), self.nz + self.n))])
        # the margins: eps on the strict families' diagonals, the non-strict margin on
        # the others' diagonal entries that are not structurally zero
        alive = (np.diff(H.indptr) > 0) | (h0 != 0)
        margin = np.where(strict, f.eps, np.where(alive, f.nonstrict_margin, 0.0))
        b_blocks = -ws * h0 - np.where(diag, margin, 0.0)
        A = sparse.vstack([A_blocks, self.tail_A]).tocsc()
        b = np.concatenate([b_blocks, self.tail_b])
        cones = [clarabel.PSDTriangleConeT(s) for s in sizes]
        cones.append(clarabel.PSDTriangleConeT(2 * self.n))
        cones += [clarabel.ExponentialConeT() for _ in range(self.n)]
        return A, b, cones

    def solve(self, data: dict, settings: dict,
              ) -> tuple[str, float, np.ndarray | None, None]:
        """``(status, solve_time, x, None)`` of one Clarabel run at ``data``."""
        A, b, cones = self.assemble(data)
        P = sparse.csc_matrix((self.nvar, self.nvar))
        status, solve_time, x, _ = run_clarabel(P, self.q, A, b, cones,
                                                clarabel_settings(settings), None)
        return cvxpy_status(status), solve_time, x, None

    def value(self, k: int, x: np.ndarray) -> np.ndarray:
        """The ``k``-th variable (a symmetric one as its full matrix)."""
        return self._unpack(self.specs[k], x)
