"""Exact sparse Hessians of the membrane and of the ``shell`` bending energy.

Both are sums over faces of a function of a small vertex stencil: the membrane's of the face's
three vertices, the shell's of those and the three vertices opposite its edges (the mid-edge normals
read the neighbouring faces' normals, :mod:`.shell`). Each face's dense block is assembled by the
second-order chain rule: ``∇²E = Jᵀ ∇²_q E J + Σ_ops λ_op · ∇²op`` over the intermediate operations
(cross products, normalisations, the bilinear ``q``), with ``J`` their forward Jacobians and ``λ``
their reverse adjoints, so no second derivative is approximated. Blocks are accumulated into a
vertex-pair pattern fixed per topology (:class:`Pattern`) and returned as ``(3n, 3n)`` matrices on
``V.ravel()``'s order (``3 v + axis``).

The Hessians are indefinite where the sheet is compressed (the membrane's geometric stiffness), and
that softening is what the slow buckling modes are made of; the solver regularises the sum by
blending in its constant stiffness until it factors (growcli/mechanics/solver.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
import scipy.sparse as sp

from ..mesh import Topology
from .membrane import MembraneParams
from .shell import ShellParams


@dataclass(frozen=True)
class Pattern:
    """Vertex-pair sparsity of the shell stencils of a topology (the membrane's is a subset).

    Attributes
    ----------
    stencil : (m, 6) int64
        Per face its vertices, then the vertex opposite each edge ``i`` across it (``-1`` on a
        boundary edge).
    slot : (m, 6, 6) int64
        Index of each stencil vertex pair in the block list (``-1`` when a vertex is absent).
    indptr : (n + 1,) int64
    indices : (nb,) int64
        The block pattern, row-major (a BSR matrix's).
    rows : (nb,) int64
        Each block's row.
    near : (nb,) bool
        Blocks on the diagonal or a mesh edge (the others couple vertices two edges apart).
    """

    stencil: np.ndarray
    slot: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    rows: np.ndarray
    near: np.ndarray

    @property
    def n_vertices(self) -> int:
        return len(self.indptr) - 1


def pattern(topo: Topology) -> Pattern:
    """The :class:`Pattern` of ``topo``'s shell stencils."""
    F, FE, EO = topo.F, topo.FE, topo.EO
    n = topo.n_vertices
    opp = EO[FE]  # (m, 3, 2): both vertices opposite each face edge
    mine = F[:, :, None]
    other = np.where(opp[..., 0] == mine[..., 0], opp[..., 1], opp[..., 0])
    stencil = np.ascontiguousarray(np.concatenate([F, other], axis=1), dtype=np.int64)
    a = stencil[:, :, None]
    b = stencil[:, None, :]
    valid = (a >= 0) & (b >= 0)
    keys = np.where(valid, a * n + b, -1)
    uniq, inv = np.unique(keys[valid], return_inverse=True)
    slot = np.full(keys.shape, -1, dtype=np.int64)
    slot[valid] = inv
    rows = uniq // n
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    cols = uniq % n
    E = topo.E
    near = np.isin(uniq, np.concatenate([E[:, 0] * n + E[:, 1], E[:, 1] * n + E[:, 0]])) | (rows == cols)
    return Pattern(stencil=stencil, slot=np.ascontiguousarray(slot), indptr=indptr,
                   indices=np.ascontiguousarray(cols), rows=rows, near=near)


def _to_matrix(blocks: np.ndarray, pat: Pattern) -> sp.csr_matrix:
    n = pat.n_vertices
    return sp.bsr_matrix((blocks, pat.indices, pat.indptr), shape=(3 * n, 3 * n)).tocsr()


def lump_far(blocks: np.ndarray, pat: Pattern) -> sp.csr_matrix:
    """``(3n, 3n)`` the matrix of ``blocks : (nb, 3, 3)`` with each block coupling vertices two edges
    apart (the shell's wing-to-wing terms) replaced by its Frobenius norm on both vertices'
    diagonals: a matrix ``≥`` the full one (``[[0, B], [Bᵀ, 0]] ≤ |B| I``) on the mesh-edge
    pattern, whose factor has a fraction of the full pattern's fill."""
    n = pat.n_vertices
    far = ~pat.near
    norms = np.sqrt(np.einsum("kab,kab->k", blocks[far], blocks[far]))
    diag = np.bincount(pat.rows[far], norms, minlength=n)
    near = np.flatnonzero(pat.near)
    counts = np.bincount(pat.rows[near], minlength=n)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    kept = sp.bsr_matrix((blocks[near], pat.indices[near], indptr), shape=(3 * n, 3 * n))
    return (kept.tocsr() + sp.diags(np.repeat(diag, 3))).tocsr()


def membrane_hessian(V: np.ndarray, params: MembraneParams, pat: Pattern) -> sp.csr_matrix:
    """``(3n, 3n)`` exact Hessian of :func:`growcli.mechanics.membrane.energy` at ``V : (n, 3)``."""
    blocks = np.zeros((len(pat.indices), 3, 3))
    _membrane_blocks(np.ascontiguousarray(V, dtype=np.float64), params.F, params.K, params.rest_sq, pat.slot, blocks)
    return _to_matrix(blocks, pat)


def shell_hessian(V: np.ndarray, params: ShellParams, pat: Pattern) -> sp.csr_matrix:
    """``(3n, 3n)`` exact Hessian of :func:`growcli.mechanics.shell.energy` at ``V : (n, 3)``."""
    blocks = np.zeros((len(pat.indices), 3, 3))
    _shell_blocks(np.ascontiguousarray(V, dtype=np.float64), params.F, params.FE, params.EF, params.K,
                  params.rest_b, pat.stencil, pat.slot, blocks)
    return _to_matrix(blocks, pat)


def elastic_hessian(V: np.ndarray, params_m: MembraneParams, params_b: ShellParams | None,
                    pat: Pattern, lump: bool = False) -> sp.csr_matrix:
    """``(3n, 3n)`` exact Hessian of membrane + shell bending (bending left out when None), in one
    block accumulation; ``lump``: its far blocks lumped onto the diagonal (:func:`lump_far`)."""
    blocks = np.zeros((len(pat.indices), 3, 3))
    X = np.ascontiguousarray(V, dtype=np.float64)
    _membrane_blocks(X, params_m.F, params_m.K, params_m.rest_sq, pat.slot, blocks)
    if params_b is not None:
        _shell_blocks(X, params_b.F, params_b.FE, params_b.EF, params_b.K, params_b.rest_b, pat.stencil,
                      pat.slot, blocks)
    return lump_far(blocks, pat) if lump else _to_matrix(blocks, pat)


@nb.njit(cache=True)
def _membrane_blocks(V, F, K, rest_sq, slot, blocks):
    """Per face ``E = ½ sᵀ K s``, ``s_i = |e_i|² − l̄_i²``: ``∇²E = Σ K_ij ∇s_i ∇s_jᵀ + Σ q_i ∇²s_i``
    with ``q = K s`` and ``∇²s_i = 2 [I −I; −I I]`` on the edge's head and tail."""
    g = np.zeros((3, 9))  # ∇s_i on the face's 9 coordinates
    e = np.empty((3, 3))
    s = np.empty(3)
    H = np.empty((9, 9))
    for t in range(F.shape[0]):
        g[:] = 0.0
        for i in range(3):
            tail = (i + 1) % 3
            head = (i + 2) % 3
            sq = 0.0
            for c in range(3):
                e[i, c] = V[F[t, head], c] - V[F[t, tail], c]
                sq += e[i, c] * e[i, c]
                g[i, 3 * head + c] = 2.0 * e[i, c]
                g[i, 3 * tail + c] = -2.0 * e[i, c]
            s[i] = sq - rest_sq[t, i]
        for a in range(9):
            for b in range(9):
                h = 0.0
                for i in range(3):
                    for j in range(3):
                        h += K[t, i, j] * g[i, a] * g[j, b]
                H[a, b] = h
        for i in range(3):
            q = K[t, i, 0] * s[0] + K[t, i, 1] * s[1] + K[t, i, 2] * s[2]
            tail = (i + 1) % 3
            head = (i + 2) % 3
            for c in range(3):
                H[3 * head + c, 3 * head + c] += 2.0 * q
                H[3 * tail + c, 3 * tail + c] += 2.0 * q
                H[3 * head + c, 3 * tail + c] -= 2.0 * q
                H[3 * tail + c, 3 * head + c] -= 2.0 * q
        for u in range(3):
            for w in range(3):
                k = slot[t, u, w]
                for a in range(3):
                    for b in range(3):
                        blocks[k, a, b] += H[3 * u + a, 3 * w + b]


@nb.njit(cache=True, inline="always")
def _skew(v, out, sign):
    out[0, 0] = 0.0; out[0, 1] = -sign * v[2]; out[0, 2] = sign * v[1]
    out[1, 0] = sign * v[2]; out[1, 1] = 0.0; out[1, 2] = -sign * v[0]
    out[2, 0] = -sign * v[1]; out[2, 1] = sign * v[0]; out[2, 2] = 0.0


@nb.njit(cache=True, inline="always")
def _normalise_hessian(g, y, r, out):
    """``Σ_k g_k ∇²y_k`` of ``y = u / |u|`` with respect to ``u`` (``r = |u|``)."""
    gy = g[0] * y[0] + g[1] * y[1] + g[2] * y[2]
    r2 = r * r
    for a in range(3):
        for b in range(3):
            d = 1.0 if a == b else 0.0
            out[a, b] = -(g[a] * y[b] + y[a] * g[b] + gy * (d - 3.0 * y[a] * y[b])) / r2


@nb.njit(cache=True, inline="always")
def _mid_edge_hessian(g, y, r, out):
    """``Σ_k g_k ∇²m_k`` of the mid-edge normal ``m = 2 u / |u|²`` with respect to ``u``
    (:mod:`.shell`; ``y = u / |u|``, ``r = |u|``)."""
    gy = g[0] * y[0] + g[1] * y[1] + g[2] * y[2]
    r3 = r * r * r
    for a in range(3):
        for b in range(3):
            d = 1.0 if a == b else 0.0
            out[a, b] = -4.0 * (g[a] * y[b] + y[a] * g[b] + gy * (d - 4.0 * y[a] * y[b])) / r3


@nb.njit(cache=True)
def _add_JtHJ(H, J, M, MJ):
    """``H += Jᵀ M J`` for ``J : (3, 18)``, ``M : (3, 3)``, skipping J's zero columns (``MJ : (3, 18)``
    scratch)."""
    MJ[:, :] = 0.0
    for a in range(3):
        for b in range(3):
            m = M[a, b]
            if m != 0.0:
                for c in range(18):
                    MJ[a, c] += m * J[b, c]
    for c in range(18):
        if J[0, c] == 0.0 and J[1, c] == 0.0 and J[2, c] == 0.0:
            continue
        for d in range(18):
            H[c, d] += J[0, c] * MJ[0, d] + J[1, c] * MJ[1, d] + J[2, c] * MJ[2, d]


@nb.njit(cache=True)
def _shell_blocks(V, F, FE, EF, K, rest_b, stencil, slot, blocks):
    """Per face, ``E_t = ½ dᵀ K d`` with ``d = q − q̄`` on its 6-vertex stencil (18 coordinates):
    forward Jacobians of the four face normals' cross products ``N`` (this face, slot 0, and the
    neighbour across each edge, slot ``1 + i``), their normalisations ``n``, the mid-edge normals
    ``m`` and ``q``; then the reverse adjoints, and per operation its second-order term."""
    X = np.zeros((6, 3))
    loc = np.empty((4, 3), dtype=np.int64)  # per face slot its corners as stencil slots
    has = np.zeros(4, dtype=np.bool_)
    JN = np.zeros((4, 3, 18))
    Jn = np.zeros((4, 3, 18))
    Nn = np.zeros((4, 3))
    rN = np.zeros(4)
    Jm = np.zeros((3, 3, 18))
    Mm = np.zeros((3, 3))
    Uh = np.zeros((3, 3))
    ru = np.zeros(3)
    Ju = np.zeros((3, 3, 18))
    inner = np.zeros(3, dtype=np.bool_)
    Jq = np.zeros((3, 18))
    e = np.zeros((3, 3))
    lm = np.zeros((3, 3))
    ln = np.zeros((4, 3))
    H = np.zeros((18, 18))
    Mh = np.zeros((3, 3))
    A = np.zeros(3)
    B = np.zeros(3)
    S = np.zeros((3, 3))
    lu = np.zeros(3)
    MJ = np.zeros((3, 18))
    d = np.zeros(3)
    cq = np.zeros(3)
    for t in range(F.shape[0]):
        for s in range(6):
            v = stencil[t, s]
            for c in range(3):
                X[s, c] = V[v, c] if v >= 0 else 0.0
        # the faces: this one and its neighbours, with corners as stencil slots
        has[0] = True
        loc[0, 0], loc[0, 1], loc[0, 2] = 0, 1, 2
        for i in range(3):
            ed = FE[t, i]
            g = EF[ed, 0] if EF[ed, 0] != t else EF[ed, 1]
            has[1 + i] = g >= 0
            inner[i] = g >= 0
            if g < 0:
                continue
            for j in range(3):
                v = F[g, j]
                if v == F[t, 0]:
                    loc[1 + i, j] = 0
                elif v == F[t, 1]:
                    loc[1 + i, j] = 1
                elif v == F[t, 2]:
                    loc[1 + i, j] = 2
                else:
                    loc[1 + i, j] = 3 + i
        # forward: N = (x_b − x_a) × (x_c − x_a), n = N / |N|
        for f in range(4):
            if not has[f]:
                continue
            a, b, c = loc[f, 0], loc[f, 1], loc[f, 2]
            for k in range(3):
                A[k] = X[b, k] - X[a, k]
                B[k] = X[c, k] - X[a, k]
            N0 = A[1] * B[2] - A[2] * B[1]
            N1 = A[2] * B[0] - A[0] * B[2]
            N2 = A[0] * B[1] - A[1] * B[0]
            r = np.sqrt(N0 * N0 + N1 * N1 + N2 * N2)
            r = max(r, 1e-300)
            rN[f] = r
            Nn[f, 0], Nn[f, 1], Nn[f, 2] = N0 / r, N1 / r, N2 / r
            JN[f, :, :] = 0.0
            # dN = −[B]× dA + [A]× dB
            _skew(B, S, -1.0)
            for p in range(3):
                for k in range(3):
                    JN[f, p, 3 * b + k] += S[p, k]
                    JN[f, p, 3 * a + k] -= S[p, k]
            _skew(A, S, 1.0)
            for p in range(3):
                for k in range(3):
                    JN[f, p, 3 * c + k] += S[p, k]
                    JN[f, p, 3 * a + k] -= S[p, k]
            for p in range(3):
                for col in range(18):
                    acc = 0.0
                    for k in range(3):
                        pk = (1.0 if p == k else 0.0) - Nn[f, p] * Nn[f, k]
                        acc += pk * JN[f, k, col]
                    Jn[f, p, col] = acc / r
        # mid-edge normals m_i of the face's edge i
        for i in range(3):
            if inner[i]:
                ux = Nn[0, 0] + Nn[1 + i, 0]; uy = Nn[0, 1] + Nn[1 + i, 1]; uz = Nn[0, 2] + Nn[1 + i, 2]
                u = max(np.sqrt(ux * ux + uy * uy + uz * uz), 1e-300)
                ru[i] = u
                Uh[i, 0], Uh[i, 1], Uh[i, 2] = ux / u, uy / u, uz / u
                s2 = 2.0 / (u * u)  # m = 2 u / |u|², dm = 2 / |u|² (I − 2 û ûᵀ) du
                Mm[i, 0], Mm[i, 1], Mm[i, 2] = ux * s2, uy * s2, uz * s2
                for p in range(3):
                    for col in range(18):
                        Ju[i, p, col] = Jn[0, p, col] + Jn[1 + i, p, col]
                for p in range(3):
                    for col in range(18):
                        acc = 0.0
                        for k in range(3):
                            pk = (1.0 if p == k else 0.0) - 2.0 * Uh[i, p] * Uh[i, k]
                            acc += pk * Ju[i, k, col]
                        Jm[i, p, col] = acc * s2
            else:
                for p in range(3):
                    Mm[i, p] = Nn[0, p]
                    for col in range(18):
                        Jm[i, p, col] = Jn[0, p, col]
        # q_i = 2 (m_p − m_q) · e_i, e_i from corner i+1 to corner i+2
        for i in range(3):
            ta = (i + 1) % 3
            hd = (i + 2) % 3
            pp = (i + 1) % 3
            qq = (i + 2) % 3
            q = 0.0
            for k in range(3):
                e[i, k] = X[hd, k] - X[ta, k]
                q += 2.0 * (Mm[pp, k] - Mm[qq, k]) * e[i, k]
            d[i] = q - rest_b[t, i]
            for col in range(18):
                acc = 0.0
                for k in range(3):
                    acc += e[i, k] * (Jm[pp, k, col] - Jm[qq, k, col])
                Jq[i, col] = 2.0 * acc
            for k in range(3):
                dm = 2.0 * (Mm[pp, k] - Mm[qq, k])
                Jq[i, 3 * hd + k] += dm
                Jq[i, 3 * ta + k] -= dm
        for i in range(3):
            cq[i] = K[t, i, 0] * d[0] + K[t, i, 1] * d[1] + K[t, i, 2] * d[2]
        # Gauss-Newton part Jqᵀ K Jq
        for a in range(18):
            for b in range(18):
                h = 0.0
                for i in range(3):
                    if Jq[i, a] != 0.0:
                        for j in range(3):
                            h += K[t, i, j] * Jq[i, a] * Jq[j, b]
                H[a, b] = h
        # bilinear q: c_i · 2 (dm_p − dm_q) · de_i, both orders; adjoints of m
        lm[:, :] = 0.0
        for i in range(3):
            ta = (i + 1) % 3
            hd = (i + 2) % 3
            pp = (i + 1) % 3
            qq = (i + 2) % 3
            w = 2.0 * cq[i]
            for k in range(3):
                lm[pp, k] += w * e[i, k]
                lm[qq, k] -= w * e[i, k]
                for col in range(18):
                    dj = w * (Jm[pp, k, col] - Jm[qq, k, col])
                    H[3 * hd + k, col] += dj
                    H[3 * ta + k, col] -= dj
                    H[col, 3 * hd + k] += dj
                    H[col, 3 * ta + k] -= dj
        # the mid-edge normalisations; adjoints of the face normals
        ln[:, :] = 0.0
        for i in range(3):
            if inner[i]:
                _mid_edge_hessian(lm[i], Uh[i], ru[i], Mh)
                _add_JtHJ(H, Ju[i], Mh, MJ)
                lmm = lm[i, 0] * Uh[i, 0] + lm[i, 1] * Uh[i, 1] + lm[i, 2] * Uh[i, 2]
                for k in range(3):
                    lu[k] = (lm[i, k] - 2.0 * lmm * Uh[i, k]) * 2.0 / (ru[i] * ru[i])
                    ln[0, k] += lu[k]
                    ln[1 + i, k] += lu[k]
            else:
                for k in range(3):
                    ln[0, k] += lm[i, k]
        # the face-normal normalisations and cross products
        for f in range(4):
            if not has[f]:
                continue
            _normalise_hessian(ln[f], Nn[f], rN[f], Mh)
            _add_JtHJ(H, JN[f], Mh, MJ)
            lnn = ln[f, 0] * Nn[f, 0] + ln[f, 1] * Nn[f, 1] + ln[f, 2] * Nn[f, 2]
            for k in range(3):
                lu[k] = (ln[f, k] - lnn * Nn[f, k]) / rN[f]
            # λ · (A × B): ∂²/∂A∂B = −[λ]×, A = x_b − x_a, B = x_c − x_a
            _skew(lu, S, -1.0)
            a, b, c = loc[f, 0], loc[f, 1], loc[f, 2]
            for x in range(2):
                ua = b if x == 0 else a
                sa = 1.0 if x == 0 else -1.0
                for y in range(2):
                    wb = c if y == 0 else a
                    sb = 1.0 if y == 0 else -1.0
                    for p in range(3):
                        for k in range(3):
                            h = sa * sb * S[p, k]
                            H[3 * ua + p, 3 * wb + k] += h
                            H[3 * wb + k, 3 * ua + p] += h
        for u in range(6):
            if stencil[t, u] < 0:
                continue
            for w in range(6):
                k = slot[t, u, w]
                if k < 0:
                    continue
                for a in range(3):
                    for b in range(3):
                        blocks[k, a, b] += H[3 * u + a, 3 * w + b]
