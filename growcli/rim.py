"""Measurements of a grown sheet's rim: its height along the arc length, its waves and their bands.

A ruffled margin is read as the height ``z(s)`` of the boundary loop against its arc length ``s``,
resampled uniformly and taken as periodic. Its Fourier mode ``k`` is ``k`` waves along the rim. The
overall bowl (mode 0) and tilt (mode 1) are removed; a warp of the whole leaf into 2–4 lobes is a
shape, not a generation of waves, so wave bands are looked for from mode 5 up. Two generations
(waves on waves) are two separated peaks of the power spectrum (Audoly & Boudaoud's cascade near
a growing edge).

Pure array functions; the tests (tests/test_gallery.py) and bench/ scripts measure with them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mesh import build_topology, vertex_normals

#: Modes below this are the leaf's overall shape (bowl, tilt, a warp into 2–4 lobes), not waves.
FIRST_WAVE_MODE = 5


def boundary_loops(V: np.ndarray, F: np.ndarray) -> list[np.ndarray]:
    """Vertex loops of the mesh boundary, each in walking order, longest first.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int

    Returns
    -------
    list of (p,) int64
    """
    topo = build_topology(np.asarray(F, dtype=np.int64), len(V))
    E = topo.E[topo.boundary_edges]
    nxt: dict[int, list[int]] = {}
    for a, b in E:
        nxt.setdefault(int(a), []).append(int(b))
        nxt.setdefault(int(b), []).append(int(a))
    seen: set[int] = set()
    loops = []
    for start in sorted(nxt):
        if start in seen:
            continue
        loop, prev, cur = [start], -1, start
        seen.add(start)
        while True:
            cand = [w for w in nxt[cur] if w != prev and w not in seen]
            if not cand:
                break
            prev, cur = cur, cand[0]
            seen.add(cur)
            loop.append(cur)
        loops.append(np.array(loop, dtype=np.int64))
    return sorted(loops, key=len, reverse=True)


def rim_profile(V: np.ndarray, loop: np.ndarray, samples: int = 4096) -> tuple[np.ndarray, float]:
    """Height of a closed loop against its arc length, resampled at ``samples`` equal steps.

    Parameters
    ----------
    V : (n, 3) float64
    loop : (p,) int
        Vertex indices in walking order (closed: the last joins the first).
    samples : int

    Returns
    -------
    z : (samples,) float64
        Height ``V[:, 2]`` along the loop, with its mean (the bowl) removed.
    length : float
        The loop's length.
    """
    P = np.asarray(V, dtype=np.float64)[loop]
    seg = np.linalg.norm(np.roll(P, -1, axis=0) - P, axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    length = float(s[-1])
    z = np.concatenate([P[:, 2], P[:1, 2]])
    u = np.linspace(0.0, length, samples, endpoint=False)
    zi = np.interp(u, s, z)
    return zi - zi.mean(), length


def power_spectrum(z: np.ndarray) -> np.ndarray:
    """One-sided power per mode ``k`` (``k`` waves along the loop) of a periodic signal, ``(len(z)//2 + 1,)``.

    Mode ``k``'s entry is the mean square of its sinusoid (``a²/2`` for amplitude ``a``), so the
    entries sum to the signal's variance (Parseval). Modes 0 and 1 (bowl and tilt) are set to 0.
    """
    c = np.fft.rfft(np.asarray(z, dtype=np.float64)) / len(z)
    p = 2.0 * np.abs(c) ** 2
    p[: min(2, len(p))] = 0.0
    return p


@dataclass(frozen=True)
class Band:
    """A band of the rim's spectrum: its peak mode, the modes it spans and its power."""

    peak: int
    lo: int
    hi: int
    power: float

    @property
    def amplitude(self) -> float:
        """Amplitude of one sinusoid with the band's power (``sqrt(2 · power)``)."""
        return float(np.sqrt(2.0 * self.power))


def wave_bands(power: np.ndarray, *, first: int = FIRST_WAVE_MODE, width: float = 1.5, floor: float = 0.01,
               max_bands: int = 4) -> list[Band]:
    """Separated peaks of a rim spectrum, strongest first.

    The strongest mode from ``first`` up is a band's peak; the band spans the modes within a factor
    ``width`` of it, and its power is their sum. Further bands are found the same way outside the
    bands already taken, down to ``floor`` times the first band's power, and only where their peak
    is a local maximum of the spectrum (not the tail of a taken band).

    Parameters
    ----------
    power : (K,) float64
        :func:`power_spectrum`.
    first : int
    width : float
        ``> 1``.
    floor : float
    max_bands : int

    Returns
    -------
    list of Band
    """
    p = np.asarray(power, dtype=np.float64)
    free = np.zeros(len(p), dtype=bool)
    free[first:] = True
    bands: list[Band] = []
    while free.any() and len(bands) < max_bands:
        k = int(np.flatnonzero(free)[np.argmax(p[free])])
        lo, hi = max(int(np.floor(k / width)), first), min(int(np.ceil(k * width)), len(p) - 1)
        power_k = float(p[lo:hi + 1][free[lo:hi + 1]].sum())
        local_max = p[k] >= p[max(k - 1, 0)] and p[k] >= p[min(k + 1, len(p) - 1)]
        free[lo:hi + 1] = False
        if bands and (power_k < floor * bands[0].power or p[k] <= 0.0):
            break
        if local_max:
            bands.append(Band(peak=k, lo=lo, hi=hi, power=power_k))
    return bands


def two_generations(bands: list[Band], *, coarse_min: int = FIRST_WAVE_MODE, ratio: float = 3.0,
                    share: float = 0.1) -> tuple[Band, Band] | None:
    """The coarsest band with ``>= coarse_min`` waves and a finer band with ``>= ratio`` times its waves and
    ``>= share`` of its power (waves on waves), or None.

    The coarse band must itself hold ``>= share`` of the strongest band's power: a faint band below the
    leaf's main waves is not their parent generation."""
    if not bands:
        return None
    top = max(b.power for b in bands)
    ranked = sorted(bands, key=lambda b: b.peak)
    for c in ranked:
        if c.peak < coarse_min or c.power < share * top:
            continue
        for f in ranked:
            if f.peak >= ratio * c.peak and f.power >= share * c.power:
                return c, f
    return None


def rim_waves(V: np.ndarray, F: np.ndarray, samples: int = 4096) -> tuple[int, float, list[Band]]:
    """Wave count, RMS height and bands of a mesh's longest boundary loop.

    Returns
    -------
    waves : int
        Peak mode of the strongest band (waves along the rim, from :data:`FIRST_WAVE_MODE` up), 0 if none.
    rms : float
        Root-mean-square height along the rim, bowl and tilt removed.
    bands : list of Band
    """
    loop = boundary_loops(V, F)[0]
    z, _ = rim_profile(V, loop, samples)
    return profile_waves(z)


def profile_waves(z: np.ndarray, first: int = FIRST_WAVE_MODE) -> tuple[int, float, list[Band]]:
    """Wave count, RMS height and bands of a height profile along arc length.

    Parameters
    ----------
    z : (samples,) float64
        :func:`rim_profile` or :func:`open_profile`.
    first : int
        The lowest mode that counts as waves (:func:`wave_bands`).

    Returns
    -------
    waves : int
        Peak mode of the strongest band from ``first`` up, 0 if none.
    rms : float
        Root-mean-square height, modes 0 and 1 removed.
    bands : list of Band
    """
    p = power_spectrum(z)
    bands = wave_bands(p, first=first)
    return (bands[0].peak if bands else 0), float(np.sqrt(p.sum())), bands


def free_run(loop: np.ndarray, free: np.ndarray) -> np.ndarray:
    """The longest run of consecutive ``free`` vertices of a closed loop (it may wrap past the start).

    A frill grown along one edge of a strip attached by the other is not a closed rim: its waves are
    along the free stretch of the boundary only.

    Parameters
    ----------
    loop : (p,) int
        Vertex indices in walking order.
    free : (p,) bool
        Per loop position.

    Returns
    -------
    (q,) int64
        Those vertex indices in walking order; empty if no position is free.
    """
    free = np.asarray(free, dtype=bool)
    if free.all():
        return np.asarray(loop, dtype=np.int64)
    if not free.any():
        return np.zeros(0, dtype=np.int64)
    start = int(np.flatnonzero(~free)[0])  # start the walk at a taken position: runs do not wrap then
    f, lp = np.roll(free, -start), np.roll(np.asarray(loop, dtype=np.int64), -start)
    edges = np.diff(np.concatenate([[0], f.astype(np.int8), [0]]))
    lo, hi = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    k = int(np.argmax(hi - lo))
    return lp[lo[k]:hi[k]]


def open_profile(V: np.ndarray, run: np.ndarray, samples: int = 4096,
                 normal: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """Height along an open stretch of boundary against its arc length, its best straight line removed.

    The line (least squares in the arc length) is the frill's overall lean and the ends' offset, so
    the remainder is its waves and nearly periodic over the stretch; mode ``k`` of
    :func:`power_spectrum` is then ``k`` waves along it.

    Parameters
    ----------
    V : (n, 3) float64
    run : (q,) int
        ``q >= 2`` vertex indices in walking order (:func:`free_run`).
    samples : int
    normal : (3,) float64, optional
        The direction the height is measured along (default ``z``): the sheet's mean normal along
        the stretch, for a frill that is not in the ``xy`` plane (one hanging down a curved body).

    Returns
    -------
    z : (samples,) float64
    length : float
    """
    P = np.asarray(V, dtype=np.float64)[run]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    length = float(s[-1])
    u = np.linspace(0.0, length, samples)
    n = np.array([0.0, 0.0, 1.0]) if normal is None else np.asarray(normal, dtype=np.float64)
    zi = np.interp(u, s, P @ (n / np.linalg.norm(n)))
    return zi - np.polyval(np.polyfit(u, zi, 1), u), length


def frill_waves(V: np.ndarray, F: np.ndarray, free: np.ndarray, samples: int = 4096,
                first: int = FIRST_WAVE_MODE) -> tuple[int, float, float]:
    """Wave count, RMS height and length of a frill: the longest free stretch of the longest boundary loop,
    its height measured along the sheet's mean normal there (:func:`open_profile`).

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int
    free : (n,) bool
        Vertices away from where the sheet is attached.
    samples : int
    first : int
        The lowest mode that counts as waves: :data:`FIRST_WAVE_MODE` skips a leaf's overall warp;
        a frill along a straight body has none, and its line is removed, so from 2 its few long
        waves count too.

    Returns
    -------
    waves : int
        Peak mode of the strongest band from ``first`` up, 0 if none.
    rms : float
    length : float
        The free stretch's length.
    """
    loop = boundary_loops(V, F)[0]
    run = free_run(loop, np.asarray(free, dtype=bool)[loop])
    if len(run) < 2:
        return 0, 0.0, 0.0
    z, length = open_profile(V, run, samples, vertex_normals(V, F)[run].sum(axis=0))
    waves, rms, _ = profile_waves(z, first)
    return waves, rms, length


def covered(V: np.ndarray, F: np.ndarray, points: np.ndarray, direction: np.ndarray,
            clearance: float) -> np.ndarray:
    """Which points have the surface over them: a face that the ray from the point along ``direction``
    crosses farther than ``clearance`` away (a bloom's folds closing over its middle).

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int
    points : (p, 3) float64
    direction : (3,) float64
        Non-zero; normalised here.
    clearance : float
        ``>= 0``: hits nearer than this are the point's own sheet (its neighbouring faces).

    Returns
    -------
    (p,) bool
    """
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    T = np.asarray(V, dtype=np.float64)[np.asarray(F, dtype=np.int64)]
    a, e1, e2 = T[:, 0], T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]
    p_ = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p_)
    ok = np.abs(det) > 1e-300  # faces edge-on to the ray cannot cover a point
    a, e1, e2, p_, det = a[ok], e1[ok], e2[ok], p_[ok], det[ok]
    out = np.zeros(len(points), dtype=bool)
    for i, o in enumerate(np.asarray(points, dtype=np.float64)):  # Möller–Trumbore, all faces at once
        s = o - a
        u = np.einsum("ij,ij->i", s, p_) / det
        q = np.cross(s, e1)
        v = (q @ d) / det
        t = np.einsum("ij,ij->i", e2, q) / det
        out[i] = bool(np.any((u >= 0) & (v >= 0) & (u + v <= 1) & (t > clearance)))
    return out
