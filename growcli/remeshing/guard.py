"""Which of a remesh batch's new faces pass through the surface: the check that keeps a remesh from
making a self-intersection.

A flip moves the surface across its old diagonal and a collapse moves the merged vertex; where the
surface is curled tighter than an edge or two (a rolled rim), either can push a triangle through a
sheet a few edges away on the mesh that lies closer than that in space. A split keeps the surface
but can expose a crossing the counter did not see: two triangles that share a vertex are never
counted, their halves that no longer share it are. :func:`crossing_faces` finds, among the faces a
batch made, those that meet a face they share no vertex with (the test of
:func:`growcli.mechanics.contact.count_intersections`) or meet one they share a single vertex with
anywhere but there (what the counter cannot see until a split shows it), so the remesher can redo
the batch without the operations that made them.

Broad phase: a uniform grid of the new faces' boxes (sorted cell keys) that every face's box looks up;
each pair is kept in one cell only (the low corner of the boxes' overlap), as the counter's grid does.
Narrow phase: :func:`growcli.mechanics.contact.triangles_intersect`, and for faces sharing a vertex
the wedge test of :func:`_fans_cross`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..mechanics.contact import triangles_intersect


@njit(cache=True)
def _boxes(V, F):
    """``(lo, hi)``, each ``(m, 3)``: the faces' bounding boxes."""
    m = F.shape[0]
    lo = np.empty((m, 3))
    hi = np.empty((m, 3))
    for t in range(m):
        for k in range(3):
            a, b, c = V[F[t, 0], k], V[F[t, 1], k], V[F[t, 2], k]
            lo[t, k] = min(a, b, c)
            hi[t, k] = max(a, b, c)
    return lo, hi


@njit(cache=True)
def _cell(x, lo, cell, dim):
    return min(np.int64(np.floor((x - lo) / cell)), dim - 1)


@njit(cache=True)
def _candidate_pairs(F, lo_t, hi_t, query, is_query, lo, cell, dims):
    """``(p, 3)`` rows (query face, any face, shared vertices) of pairs whose boxes overlap and that share
    no vertex or one, each once."""
    q = query.shape[0]
    total = 0
    for j in range(q):
        t = query[j]
        n = 1
        for k in range(3):
            n *= _cell(hi_t[t, k], lo[k], cell, dims[k]) - _cell(lo_t[t, k], lo[k], cell, dims[k]) + 1
        total += n
    keys = np.empty(total, np.int64)
    owner = np.empty(total, np.int64)
    e = 0
    for j in range(q):
        t = query[j]
        for z in range(_cell(lo_t[t, 2], lo[2], cell, dims[2]), _cell(hi_t[t, 2], lo[2], cell, dims[2]) + 1):
            for y in range(_cell(lo_t[t, 1], lo[1], cell, dims[1]), _cell(hi_t[t, 1], lo[1], cell, dims[1]) + 1):
                for x in range(_cell(lo_t[t, 0], lo[0], cell, dims[0]), _cell(hi_t[t, 0], lo[0], cell, dims[0]) + 1):
                    keys[e] = x + dims[0] * (y + dims[1] * z)
                    owner[e] = t
                    e += 1
    o = np.argsort(keys, kind="mergesort")
    keys, owner = keys[o], owner[o]
    qlo = np.full(3, np.inf)
    qhi = np.full(3, -np.inf)
    for j in range(q):
        for k in range(3):
            qlo[k] = min(qlo[k], lo_t[query[j], k])
            qhi[k] = max(qhi[k], hi_t[query[j], k])
    cap = 64
    out = np.empty((cap, 3), np.int64)
    cnt = 0
    for g in range(F.shape[0]):
        if hi_t[g, 0] < qlo[0] or hi_t[g, 1] < qlo[1] or hi_t[g, 2] < qlo[2] \
                or lo_t[g, 0] > qhi[0] or lo_t[g, 1] > qhi[1] or lo_t[g, 2] > qhi[2]:
            continue  # outside every new face's box
        for z in range(_cell(lo_t[g, 2], lo[2], cell, dims[2]), _cell(hi_t[g, 2], lo[2], cell, dims[2]) + 1):
            for y in range(_cell(lo_t[g, 1], lo[1], cell, dims[1]), _cell(hi_t[g, 1], lo[1], cell, dims[1]) + 1):
                for x in range(_cell(lo_t[g, 0], lo[0], cell, dims[0]), _cell(hi_t[g, 0], lo[0], cell, dims[0]) + 1):
                    key = x + dims[0] * (y + dims[1] * z)
                    s = np.searchsorted(keys, key)
                    while s < total and keys[s] == key:
                        f = owner[s]
                        s += 1
                        if f == g or (is_query[g] and g < f):
                            continue  # two new faces: the pair is taken once, from the lower index
                        ok = True
                        for k in range(3):
                            if lo_t[f, k] > hi_t[g, k] or lo_t[g, k] > hi_t[f, k]:
                                ok = False
                        if not ok:
                            continue
                        own = True  # the overlap's low corner names the one cell that keeps the pair
                        for k in range(3):
                            c = _cell(max(lo_t[f, k], lo_t[g, k]), lo[k], cell, dims[k])
                            ck = x if k == 0 else (y if k == 1 else z)
                            if c != ck:
                                own = False
                        if not own:
                            continue
                        shared = 0
                        for a in range(3):
                            for b in range(3):
                                if F[f, a] == F[g, b]:
                                    shared += 1
                        if shared > 1:
                            continue  # an edge's neighbours: the flip and collapse angle guards see to them
                        if cnt == cap:
                            cap *= 2
                            grown = np.empty((cap, 3), np.int64)
                            grown[:cnt] = out[:cnt]
                            out = grown
                        out[cnt, 0] = f
                        out[cnt, 1] = g
                        out[cnt, 2] = shared
                        cnt += 1
    return out[:cnt].copy()


@njit(cache=True)
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def _in_wedge(u1, u2, n, d):
    """Direction ``d`` strictly inside the wedge spanned by ``u1, u2`` (normal ``n = u1 x u2``)."""
    return _dot(_cross(u1, d), n) > 0.0 and _dot(_cross(d, u2), n) > 0.0


@njit(cache=True)
def _fans_cross(V, F, pairs):
    """For each pair of faces sharing one vertex ``v``: whether they meet anywhere but at ``v``.

    Their intersection is convex and holds ``v``, so it holds more exactly when it holds points
    arbitrarily near ``v``: along the line where the planes meet, a direction inside both corner
    wedges; or, in one plane, a side of either wedge strictly inside the other.
    """
    out = np.zeros(pairs.shape[0], np.bool_)
    for r in range(pairs.shape[0]):
        f, g = pairs[r, 0], pairs[r, 1]
        i = 0
        j = 0
        for a in range(3):
            for b in range(3):
                if F[f, a] == F[g, b]:
                    i, j = a, b
        v = V[F[f, i]]
        p, q = V[F[f, (i + 1) % 3]], V[F[f, (i + 2) % 3]]
        s, t = V[F[g, (j + 1) % 3]], V[F[g, (j + 2) % 3]]
        u1 = (p[0] - v[0], p[1] - v[1], p[2] - v[2])
        u2 = (q[0] - v[0], q[1] - v[1], q[2] - v[2])
        w1 = (s[0] - v[0], s[1] - v[1], s[2] - v[2])
        w2 = (t[0] - v[0], t[1] - v[1], t[2] - v[2])
        n, m = _cross(u1, u2), _cross(w1, w2)
        d = _cross(n, m)
        if _dot(d, d) > 1e-12 * _dot(n, n) * _dot(m, m):  # planes more than a microradian apart
            e = (-d[0], -d[1], -d[2])
            out[r] = ((_in_wedge(u1, u2, n, d) and _in_wedge(w1, w2, m, d))
                      or (_in_wedge(u1, u2, n, e) and _in_wedge(w1, w2, m, e)))
        else:  # one plane: a fan folded over itself
            out[r] = (_in_wedge(u1, u2, n, w1) or _in_wedge(u1, u2, n, w2)
                      or _in_wedge(w1, w2, m, u1) or _in_wedge(w1, w2, m, u2))
    return out


def crossing_faces(V: np.ndarray, F: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The faces of ``faces`` that intersect a face of the mesh they share no vertex with, or that
    meet one they share a single vertex with anywhere else (a fan folded through itself).

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    faces : (q,) int64
        Indices into ``F`` (the faces an operation made or moved).

    Returns
    -------
    (r,) int64
        Sorted, unique; a pair of two new faces names both.
    """
    faces = np.unique(np.asarray(faces, dtype=np.int64))
    if not len(faces) or len(F) < 2:
        return np.zeros(0, np.int64)
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    lo_t, hi_t = _boxes(V, F)
    lo, hi = lo_t.min(axis=0), hi_t.max(axis=0)
    # cells about one new face across: the faces near a batch are about its size
    cell = max(float((hi_t[faces] - lo_t[faces]).max(axis=1).mean()), 1e-12 * float((hi - lo).max()), 1e-300)
    dims = (np.floor((hi - lo) / cell).astype(np.int64) + 1).clip(1, 1 << 20)
    cell = max(cell, float((hi - lo).max()) / float(dims.max()))
    is_query = np.zeros(len(F), dtype=np.bool_)
    is_query[faces] = True
    pairs = _candidate_pairs(F, lo_t, hi_t, faces, is_query, lo, cell, dims)
    if not len(pairs):
        return np.zeros(0, np.int64)
    hit = np.zeros(len(pairs), dtype=bool)
    apart = pairs[:, 2] == 0
    hit[apart] = triangles_intersect(V[F[pairs[apart, 0]]], V[F[pairs[apart, 1]]])
    hit[~apart] = _fans_cross(V, F, np.ascontiguousarray(pairs[~apart]))
    bad = pairs[hit]
    return np.unique(np.concatenate([bad[:, 0], bad[:, 1][is_query[bad[:, 1]]]]))
