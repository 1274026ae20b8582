"""Numba kernels of the remesher (:mod:`growcli.remeshing.remesh`): the sequential selections of independent
edge sets for splits, collapses and flips, the geometric checks they make, and the anchor relocation.

Pure array functions compiled with ``numba.njit(cache=True)``; the passes that call them, and the
rules of how the rest state is carried, are in :mod:`growcli.remeshing.remesh`.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _angle_at(o, u, w):
    """Angle at ``o`` between ``u - o`` and ``w - o`` (all (3,)); scalar arithmetic, no allocation."""
    ux, uy, uz = u[0] - o[0], u[1] - o[1], u[2] - o[2]
    wx, wy, wz = w[0] - o[0], w[1] - o[1], w[2] - o[2]
    cx, cy, cz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    return np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), ux * wx + uy * wy + uz * wz)


@njit(cache=True)
def _tri_min_angle(p0, p1, p2):
    """Smallest interior angle of the triangle with corners ``p0, p1, p2 : (3,)``."""
    return min(_angle_at(p0, p1, p2), _angle_at(p1, p2, p0), _angle_at(p2, p0, p1))


@njit(cache=True)
def _valence_change(val, ideal, a, b, c0, c1):
    """Change of ``sum |valence - ideal|`` when edge ``(a, b)`` is flipped into ``(c0, c1)``."""
    d = 0
    for x, s in ((a, -1), (b, -1), (c0, 1), (c1, 1)):
        d += abs(val[x] + s - ideal[x]) - abs(val[x] - ideal[x])
    return d


@njit(cache=True)
def greedy_disjoint(items: np.ndarray, n_ids: int) -> np.ndarray:
    """Accept rows of ``items : (c, w)`` in order unless they share an id (``>= 0``) with an accepted row."""
    used = np.zeros(n_ids, dtype=np.bool_)
    ok = np.zeros(items.shape[0], dtype=np.bool_)
    for r in range(items.shape[0]):
        free = True
        for j in range(items.shape[1]):
            i = items[r, j]
            if i >= 0 and used[i]:
                free = False
                break
        if free:
            ok[r] = True
            for j in range(items.shape[1]):
                i = items[r, j]
                if i >= 0:
                    used[i] = True
    return ok


@njit(cache=True)
def select_flips(a, b, c0, c1, f0, f1, q_old, q_new, valence, ideal, boundary, angle_floor, min_gain, n_faces):
    """Greedy face-disjoint set of wanted flips, in the given order.

    Valence is updated after each accepted flip, so each decision is the one a sequential flipper
    would make (the geometric criteria do not change: the faces are disjoint). Valence flips may
    cost angle down to the floor; quality flips need a real gain, and may cost valence only in
    triangles already below the floor, so neither kind undoes the other.
    """
    used = np.zeros(n_faces, dtype=np.bool_)
    val = valence.copy()
    ok = np.zeros(a.shape[0], dtype=np.bool_)
    for r in range(a.shape[0]):
        if used[f0[r]] or used[f1[r]]:
            continue
        A, B, C0, C1 = a[r], b[r], c0[r], c1[r]
        if val[A] < (3 if boundary[A] else 4) or val[B] < (3 if boundary[B] else 4):
            continue  # a and b lose an edge
        dv = _valence_change(val, ideal, A, B, C0, C1)
        gain = q_new[r] - q_old[r]
        if dv < 0:
            want = q_new[r] >= min(q_old[r], angle_floor)
        elif dv == 0:
            want = gain > min_gain
        else:
            want = q_old[r] < angle_floor and gain > min_gain
        if not want:
            continue
        ok[r] = True
        used[f0[r]] = True
        used[f1[r]] = True
        val[A] -= 1
        val[B] -= 1
        val[C0] += 1
        val[C1] += 1
    return ok


@njit(cache=True)
def _closest_bary(p, a, b, c):
    """Barycentrics of the point of triangle ``abc`` closest to ``p`` (Ericson, RTCD §5.1.5)."""
    ab = b - a
    ac = c - a
    ap = p - a
    d1 = ab @ ap
    d2 = ac @ ap
    if d1 <= 0.0 and d2 <= 0.0:
        return 1.0, 0.0, 0.0
    bp = p - b
    d3 = ab @ bp
    d4 = ac @ bp
    if d3 >= 0.0 and d4 <= d3:
        return 0.0, 1.0, 0.0
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0 and d1 - d3 > 0.0:
        v = d1 / (d1 - d3)
        return 1.0 - v, v, 0.0
    cp = p - c
    d5 = ab @ cp
    d6 = ac @ cp
    if d6 >= 0.0 and d5 <= d6:
        return 0.0, 0.0, 1.0
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0 and d2 - d6 > 0.0:
        w = d2 / (d2 - d6)
        return 1.0 - w, 0.0, w
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and d4 - d3 >= 0.0 and d5 - d6 >= 0.0 and (d4 - d3) + (d5 - d6) > 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return 0.0, 1.0 - w, w
    s = va + vb + vc
    if s <= 0.0:  # degenerate triangle: fall back to its first corner
        return 1.0, 0.0, 0.0
    v = vb / s
    w = vc / s
    return 1.0 - v - w, v, w


@njit(cache=True)
def relocate_anchors(face, bary, V_old, F_old, V_new, F_new, face_map, face_op, op_ptr, op_faces):
    """Move anchors out of replaced faces onto the closest point of their operation's new faces."""
    p = face.shape[0]
    out_face = np.empty(p, dtype=np.int64)
    out_bary = np.empty((p, 3))
    for j in range(p):
        f = face[j]
        op = face_op[f]
        if op < 0:
            out_face[j] = face_map[f]
            for i in range(3):
                out_bary[j, i] = bary[j, i]
            continue
        x = bary[j, 0] * V_old[F_old[f, 0]] + bary[j, 1] * V_old[F_old[f, 1]] + bary[j, 2] * V_old[F_old[f, 2]]
        best = np.inf
        for t in range(op_ptr[op], op_ptr[op + 1]):
            g = op_faces[t]
            a = V_new[F_new[g, 0]]
            b = V_new[F_new[g, 1]]
            c = V_new[F_new[g, 2]]
            w0, w1, w2 = _closest_bary(x, a, b, c)
            d = x - (w0 * a + w1 * b + w2 * c)
            dist = d @ d
            if dist < best:
                best = dist
                out_face[j] = g
                out_bary[j, 0] = w0
                out_bary[j, 1] = w1
                out_bary[j, 2] = w2
    for j in range(p):  # clamp round-off and renormalise
        s = 0.0
        for i in range(3):
            out_bary[j, i] = max(out_bary[j, i], 0.0)
            s += out_bary[j, i]
        for i in range(3):
            out_bary[j, i] /= s
    return out_face, out_bary


@njit(cache=True)
def min_angles(P0, P1, P2):
    """``(t,)`` smallest interior angle (radians) of triangles ``P0, P1, P2 : (t, 3)``."""
    out = np.empty(P0.shape[0])
    for t in range(P0.shape[0]):
        out[t] = _tri_min_angle(P0[t], P1[t], P2[t])
    return out


@njit(cache=True)
def face_min_angle(V, F):
    """Smallest interior angle (radians) over faces ``F`` of ``V``."""
    best = np.inf
    for f in range(F.shape[0]):
        best = min(best, _tri_min_angle(V[F[f, 0]], V[F[f, 1]], V[F[f, 2]]))
    return best


@njit(cache=True)
def flip_prefilter(V, E, EO, ideal, valence):
    """Interior edges worth a closer look: flipping lowers the valence deviation, or the edge is not
    locally Delaunay (opposite angles sum past pi). Returns the mask and the deviation change."""
    k = E.shape[0]
    keep = np.zeros(k, dtype=np.bool_)
    dv = np.zeros(k, dtype=np.int64)
    for e in range(k):
        c0 = EO[e, 0]
        c1 = EO[e, 1]
        if c0 < 0 or c1 < 0:
            continue
        a = E[e, 0]
        b = E[e, 1]
        d = _valence_change(valence, ideal, a, b, c0, c1)
        dv[e] = d
        if d < 0:
            keep[e] = True
            continue
        keep[e] = _angle_at(V[c0], V[a], V[b]) + _angle_at(V[c1], V[a], V[b]) > np.pi
    return keep, dv


@njit(cache=True)
def _collapse_geometry_ok(keep, rem, pos, moved, V, F, nbr_ptr, nbr, vf_ptr, vf, max_len, cos_normal, angle_floor):
    """Geometric checks of collapsing ``rem`` into ``keep`` placed at ``pos``.

    No edge ``(x, merged)`` longer than the mean of ``max_len : (n,)`` at its ends is created (the merged
    vertex takes the mean of ``keep`` and ``rem`` if it moved, else ``keep``'s); no face whose geometry
    changes turns by more than ``acos(cos_normal)`` or degenerates; their smallest angle stays above
    ``min(angle_floor, their smallest angle before)``.
    """
    own = 0.5 * (max_len[keep] + max_len[rem]) if moved else max_len[keep]
    for s in range(2):
        w = rem if s == 0 else keep
        if s == 1 and not moved:
            break
        other = keep if s == 0 else rem
        for t in range(nbr_ptr[w], nbr_ptr[w + 1]):
            x = nbr[t]
            d0, d1, d2 = V[x, 0] - pos[0], V[x, 1] - pos[1], V[x, 2] - pos[2]
            lim = 0.5 * (max_len[x] + own)
            if x != other and d0 * d0 + d1 * d1 + d2 * d2 > lim * lim:
                return False
    old_min = np.inf
    new_min = np.inf
    P = np.empty((3, 3))
    for s in range(2):
        w = rem if s == 0 else keep
        if s == 1 and not moved:
            break
        for t in range(vf_ptr[w], vf_ptr[w + 1]):
            f = vf[t]
            old_min = min(old_min, _tri_min_angle(V[F[f, 0]], V[F[f, 1]], V[F[f, 2]]))
            n_moved = 0
            for k in range(3):
                vk = F[f, k]
                if vk == rem or vk == keep:
                    P[k] = pos
                    n_moved += 1
                else:
                    P[k] = V[vk]
            if n_moved == 2:
                continue  # removed by the collapse
            a, b, c = V[F[f, 0]], V[F[f, 1]], V[F[f, 2]]
            o0 = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1])
            o1 = (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2])
            o2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
            u, v, z = P[0], P[1], P[2]
            n0 = (v[1] - u[1]) * (z[2] - u[2]) - (v[2] - u[2]) * (z[1] - u[1])
            n1 = (v[2] - u[2]) * (z[0] - u[0]) - (v[0] - u[0]) * (z[2] - u[2])
            n2 = (v[0] - u[0]) * (z[1] - u[1]) - (v[1] - u[1]) * (z[0] - u[0])
            nn = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
            no = np.sqrt(o0 * o0 + o1 * o1 + o2 * o2)
            if nn <= 0.0 or no <= 0.0 or n0 * o0 + n1 * o1 + n2 * o2 < cos_normal * nn * no:
                return False
            new_min = min(new_min, _tri_min_angle(u, v, z))
    return new_min >= min(old_min, angle_floor)


@njit(cache=True)
def _carried(rest, old, new, x):
    """Rest length of edge ``(old, x)`` once ``old`` moves to ``new``: same rest/current ratio."""
    lo = np.sqrt((old[0] - x[0]) ** 2 + (old[1] - x[1]) ** 2 + (old[2] - x[2]) ** 2)
    ln = np.sqrt((new[0] - x[0]) ** 2 + (new[1] - x[1]) ** 2 + (new[2] - x[2]) ** 2)
    return rest * ln / lo if lo > 0.0 else rest


@njit(cache=True)
def select_collapses(
    order, V, F, E, EO, nbr_ptr, nbr, nbr_edge, vf_ptr, vf, fixed, boundary, rest, max_len, cos_normal,
    angle_floor,
):
    """Greedy independent set of valid collapses, shortest first.

    Returns ``keep, remove, edge, pos, moved`` per accepted collapse and the rewired rest lengths
    ``(ra, rb, rv)``: edge ``(ra, rb)`` gets rest ``rv``.
    """
    n = V.shape[0]
    mark = np.zeros(n, dtype=np.bool_)
    valence = nbr_ptr[1:] - nbr_ptr[:-1]
    q_max = order.shape[0]
    keep_o = np.empty(q_max, dtype=np.int64)
    rem_o = np.empty(q_max, dtype=np.int64)
    edge_o = np.empty(q_max, dtype=np.int64)
    pos_o = np.empty((q_max, 3))
    moved_o = np.empty(q_max, dtype=np.bool_)
    ra = np.empty(rest.shape[0], dtype=np.int64)
    rb = np.empty(rest.shape[0], dtype=np.int64)
    rv = np.empty(rest.shape[0])
    q = 0
    r = 0
    for e in order:
        u0 = E[e, 0]
        v0 = E[e, 1]
        if fixed[u0] and fixed[v0]:
            continue
        # Independence: no endpoint in the closed 1-ring of an accepted collapse, i.e. their face
        # stars are disjoint. Then each one's link condition, positions and faces are untouched by
        # the others; only the valence of a shared opposite vertex adds up, and is tracked.
        if mark[u0] or mark[v0]:
            continue
        c0 = EO[e, 0]
        c1 = EO[e, 1]
        if c0 < 0 or c1 < 0:
            continue
        # Link condition: the only common neighbours are the two opposite vertices.
        i = nbr_ptr[u0]
        j = nbr_ptr[v0]
        common = 0
        while i < nbr_ptr[u0 + 1] and j < nbr_ptr[v0 + 1]:
            if nbr[i] == nbr[j]:
                common += 1
                i += 1
                j += 1
            elif nbr[i] < nbr[j]:
                i += 1
            else:
                j += 1
        if common != 2:
            continue
        # Opposite vertices lose an edge: keep them at valence >= 3 (2 on a boundary).
        if valence[c0] < (3 if boundary[c0] else 4) or valence[c1] < (3 if boundary[c1] else 4):
            continue
        # Midpoint, or onto the fixed endpoint (boundary or locked vertices never move).
        if fixed[u0] or fixed[v0]:
            keep, rem = (v0, u0) if fixed[v0] else (u0, v0)
            moved = False
            pos = V[keep].copy()
        else:
            keep, rem, moved = u0, v0, True
            pos = 0.5 * (V[u0] + V[v0])
        if not _collapse_geometry_ok(keep, rem, pos, moved, V, F, nbr_ptr, nbr, vf_ptr, vf, max_len, cos_normal,
                                     angle_floor):
            continue
        mark[keep] = True
        mark[rem] = True
        for t in range(nbr_ptr[keep], nbr_ptr[keep + 1]):
            mark[nbr[t]] = True
        for t in range(nbr_ptr[rem], nbr_ptr[rem + 1]):
            mark[nbr[t]] = True
        valence[c0] -= 1
        valence[c1] -= 1
        keep_o[q] = keep
        rem_o[q] = rem
        edge_o[q] = e
        pos_o[q] = pos
        moved_o[q] = moved
        q += 1
        # Rewired edges of the removed vertex; the merged pairs average what each side carries.
        for t in range(nbr_ptr[rem], nbr_ptr[rem + 1]):
            x = nbr[t]
            if x == keep:
                continue
            val = _carried(rest[nbr_edge[t]], V[rem], pos, V[x])
            if x == c0 or x == c1:
                for tk in range(nbr_ptr[keep], nbr_ptr[keep + 1]):
                    if nbr[tk] == x:
                        val = 0.5 * (val + _carried(rest[nbr_edge[tk]], V[keep], pos, V[x]))
                        break
            ra[r] = keep
            rb[r] = x
            rv[r] = val
            r += 1
        if moved:  # the kept vertex's own edges moved with it
            for tk in range(nbr_ptr[keep], nbr_ptr[keep + 1]):
                x = nbr[tk]
                if x == rem or x == c0 or x == c1:
                    continue
                ra[r] = keep
                rb[r] = x
                rv[r] = _carried(rest[nbr_edge[tk]], V[keep], pos, V[x])
                r += 1
    return keep_o[:q], rem_o[:q], edge_o[:q], pos_o[:q], moved_o[:q], ra[:r], rb[:r], rv[:r]



@njit(cache=True)
def csr(rows, cols, extra, n):
    """Stable counting sort of ``(rows, cols, extra)`` by row: ``ptr (n+1,), cols, extra`` in row order."""
    ptr = np.zeros(n + 1, dtype=np.int64)
    for r in rows:
        ptr[r + 1] += 1
    for i in range(n):
        ptr[i + 1] += ptr[i]
    fill = ptr[:-1].copy()
    out_c = np.empty_like(cols)
    out_x = np.empty_like(extra)
    for t in range(rows.shape[0]):
        j = fill[rows[t]]
        out_c[j] = cols[t]
        out_x[j] = extra[t]
        fill[rows[t]] += 1
    return ptr, out_c, out_x

