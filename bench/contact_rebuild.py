"""Self-contact's candidate rebuild (:meth:`growcli.mechanics.contact.SelfContact.update`) against the
path it replaced, in the same run: `make bench`'s ``contact_rebuild``.

The old path, kept here as the baseline only: vertices sorted by cell key, every face's grown box
binary-searching each cell it overlaps, and three binary searches into the vertex's k-ring row per
vertex in the box; face sizes and the vertices' box from numpy reductions. The new one: a dense
grid (counting sort), a row of cells along x scanned as one run, the k-ring by stamps from the
face's corners, one compiled pass for the sizes. Both give the same pairs (checked here).

The mesh: a strip rolled into an Archimedean spiral whose turns lie 1.5 contact distances apart, so
every turn is in contact with the next (``n`` vertices)::

    .venv/bin/python bench/contact_rebuild.py [n ...]
"""

from __future__ import annotations

import sys
import time

import numpy as np
from numba import njit

from growcli.mechanics.contact import SelfContact
from growcli.primitives import rectangle


@njit(cache=True)
def _in_sorted(indices, start, stop, j):
    while start < stop:
        mid = (start + stop) >> 1
        v = indices[mid]
        if v == j:
            return True
        if v < j:
            start = mid + 1
        else:
            stop = mid
    return False


@njit(cache=True)
def _dist2(p, a, b, c):
    """Squared distance from ``p`` to triangle ``abc`` (Ericson 5.1.5), as the old path took it."""
    ab = b - a
    ac = c - a
    ap = p - a
    d1 = ab @ ap
    d2 = ac @ ap
    if d1 <= 0.0 and d2 <= 0.0:
        q = a
    else:
        bp = p - b
        d3 = ab @ bp
        d4 = ac @ bp
        vc = d1 * d4 - d3 * d2
        cp = p - c
        d5 = ab @ cp
        d6 = ac @ cp
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        if d3 >= 0.0 and d4 <= d3:
            q = b
        elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
            q = a + d1 / (d1 - d3) * ab
        elif d6 >= 0.0 and d5 <= d6:
            q = c
        elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
            q = a + d2 / (d2 - d6) * ac
        elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
            q = b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b)
        elif va + vb + vc <= 0.0:
            q = a
        else:
            q = a + (vb / (va + vb + vc)) * ab + (vc / (va + vb + vc)) * ac
    e = p - q
    return e @ e


@njit(cache=True)
def _old_close_pairs(V, F, order, cell_keys, cell_start, lo, cell, dims, r, ring_ptr, ring_idx):
    r2 = r * r
    nx, ny = dims[0], dims[1]
    ncell = len(cell_keys)
    cap = max(64, len(order))
    out = np.empty((cap, 2), np.int64)
    cnt = 0
    c0 = np.empty(3, np.int64)
    c1 = np.empty(3, np.int64)
    blo = np.empty(3)
    bhi = np.empty(3)
    for f in range(F.shape[0]):
        for k in range(3):
            blo[k] = min(V[F[f, 0], k], V[F[f, 1], k], V[F[f, 2], k]) - r
            bhi[k] = max(V[F[f, 0], k], V[F[f, 1], k], V[F[f, 2], k]) + r
            c0[k] = max(np.int64(np.floor((blo[k] - lo[k]) / cell)), 0)
            c1[k] = min(np.int64(np.floor((bhi[k] - lo[k]) / cell)), dims[k] - 1)
        for z in range(c0[2], c1[2] + 1):
            for y in range(c0[1], c1[1] + 1):
                for x in range(c0[0], c1[0] + 1):
                    key = x + nx * (y + ny * z)
                    b = np.searchsorted(cell_keys, key)
                    if b == ncell or cell_keys[b] != key:
                        continue
                    for ii in range(cell_start[b], cell_start[b + 1]):
                        i = order[ii]
                        if (V[i, 0] < blo[0] or V[i, 0] > bhi[0] or V[i, 1] < blo[1] or V[i, 1] > bhi[1]
                                or V[i, 2] < blo[2] or V[i, 2] > bhi[2]):
                            continue
                        s0, s1 = ring_ptr[i], ring_ptr[i + 1]
                        if (_in_sorted(ring_idx, s0, s1, F[f, 0]) or _in_sorted(ring_idx, s0, s1, F[f, 1])
                                or _in_sorted(ring_idx, s0, s1, F[f, 2])):
                            continue
                        if _dist2(V[i], V[F[f, 0]], V[F[f, 1]], V[F[f, 2]]) >= r2:
                            continue
                        if cnt == cap:
                            cap *= 2
                            grown = np.empty((cap, 2), np.int64)
                            grown[:cnt] = out[:cnt]
                            out = grown
                        out[cnt, 0] = i
                        out[cnt, 1] = f
                        cnt += 1
    return out[:cnt].copy()


def old_update(sc: SelfContact, V: np.ndarray, F: np.ndarray, ring_ptr: np.ndarray, ring_idx: np.ndarray) -> np.ndarray:
    """``(p, 2)`` the old rebuild's sorted pairs (every vertex of ``F`` active)."""
    r = sc.d0 * (1.0 + sc.skin)
    active = np.unique(F)
    X = V[active]
    lo = X.min(axis=0)
    T = V[F]
    size = float((T.max(axis=1) - T.min(axis=1)).max(axis=1).mean())
    cell = max(r, size)
    dims = np.floor((X.max(axis=0) - lo) / cell).astype(np.int64) + 1
    C = np.minimum(np.floor((X - lo) / cell).astype(np.int64), dims - 1)
    keys = C[:, 0] + dims[0] * (C[:, 1] + dims[1] * C[:, 2])
    srt = np.argsort(keys, kind="stable")
    keys = keys[srt]
    first = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    cell_start = np.r_[first, len(keys)].astype(np.int64)
    pairs = _old_close_pairs(V, F, active[srt], keys[first], cell_start, lo, cell, dims, r, ring_ptr, ring_idx)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def spiral(n: int) -> tuple[np.ndarray, np.ndarray, float]:
    """A strip of about ``n`` vertices (edge ``h``) rolled into a spiral with turns ``1.5 d0`` apart,
    ``d0 = h / 2``: ``(V, F, d0)``."""
    h = 0.02
    width = 0.5
    length = n * h * h * np.sqrt(3.0) / 2.0 / width
    V, F = rectangle(length, width, h)
    d0 = 0.5 * h
    gap = 1.5 * d0
    s = V[:, 0] - V[:, 0].min()
    # arc length s of r = r0 + gap θ / 2π, r0 well above the gap (the turns stay flat on the mesh)
    r0 = 0.2
    theta = (np.sqrt(r0 * r0 + gap * s / np.pi) - r0) * 2.0 * np.pi / gap
    rad = r0 + gap * theta / (2.0 * np.pi)
    X = np.column_stack([rad * np.cos(theta), rad * np.sin(theta), V[:, 1]])
    return X, F, d0


def measure(n: int, repeats: int = 5) -> dict:
    """Median seconds of the new and the old rebuild on :func:`spiral` ``(n)``, and their pairs."""
    V, F, d0 = spiral(n)
    sc = SelfContact(F, len(V), d0, 1.0)
    ring_ptr, ring_idx = SelfContact._k_rings(F, len(V), sc.rings, np.empty((0, 2), np.int64))
    sc.update(V)
    old = old_update(sc, V, F, ring_ptr, ring_idx)
    if not np.array_equal(old, sc.pairs):
        raise SystemExit("the new and the old rebuild found different pairs")

    def timed(fn):
        ts = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
        return float(np.median(ts))

    t_new = timed(lambda: sc.update(V))
    t_old = timed(lambda: old_update(sc, V, F, ring_ptr, ring_idx))
    return {"vertices": len(V), "faces": len(F), "pairs": len(old), "new": t_new, "old": t_old}


def main(argv: list[str]) -> int:
    for n in [int(a) for a in argv] or [20000, 50000]:
        m = measure(n)
        print(f"{m['vertices']} vertices, {m['pairs']} pairs: rebuild {1e3 * m['new']:.1f} ms, "
              f"old path {1e3 * m['old']:.1f} ms ({m['old'] / m['new']:.2f}x)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
