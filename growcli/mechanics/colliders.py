"""Static solid colliders: signed distances, a penalty energy and an exact projection.

Every collider is a frozen dataclass built from plain floats / arrays and validated on construction.
``signed_distance(X)`` returns the exact signed distance to the solid's surface (negative inside) and
its gradient, the unit outward normal of the nearest surface point. The solver adds
:func:`collider_energy` to its objective and calls :func:`project_out` after each solve so that no
vertex ends inside a solid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .term import EnergyTerm

__all__ = [
    "Collider",
    "Plane",
    "Sphere",
    "Box",
    "Capsule",
    "CollidersTerm",
    "collider_energy",
    "default_stiffness",
    "project_out",
]

#: The penalty's stiffness per vertex, relative to ``Y t`` (module notes of :func:`default_stiffness`).
STIFFNESS_RATIO = 10.0

# Relative overshoot of project_out, so that the recomputed distance is >= margin despite roundoff.
_SLACK = 1e-12


def _vec3(name: str, value) -> np.ndarray:
    v = np.array(value, dtype=np.float64)
    if v.shape != (3,):
        raise ValueError(f"{name} must be a 3-vector, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {v.tolist()}")
    v.setflags(write=False)
    return v


def _positive(name: str, value) -> float:
    x = float(value)
    if not np.isfinite(x) or x <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return x


def _points(X) -> np.ndarray:
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2 or X.shape[1] != 3:
        raise ValueError(f"points must have shape (p, 3), got {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError("points must be finite")
    return X


def _unit_rows(R: np.ndarray, fallback: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Norms of the rows of ``R`` and the rows normalised (``fallback`` where a row is zero)."""
    norm = np.sqrt(np.einsum("ij,ij->i", R, R))
    safe = norm > 0.0
    G = np.empty_like(R)
    G[safe] = R[safe] / norm[safe, None]
    G[~safe] = fallback
    return norm, G


class Collider:
    """Base class of the static solids. Subclasses implement :meth:`signed_distance`."""

    def signed_distance(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance to the surface and its gradient.

        Parameters
        ----------
        X : (p, 3) float64
            Query points.

        Returns
        -------
        d : (p,) float64
            Signed distance, negative inside the solid.
        grad : (p, 3) float64
            Unit gradient of ``d`` (outward normal of the nearest surface point). Where ``d`` is not
            differentiable (medial axis) one of the one-sided gradients is returned.
        """
        raise NotImplementedError

    @property
    def scale(self) -> float:
        """Magnitude of the collider's coordinates; sets the roundoff slack of :func:`project_out`."""
        raise NotImplementedError


@dataclass(frozen=True)
class Plane(Collider):
    """Half-space solid: everything on the side of ``point`` opposite the ``normal``.

    Parameters
    ----------
    point : (3,) float
        A point of the plane.
    normal : (3,) float
        Non-zero normal pointing out of the solid; stored normalised.
    """

    point: np.ndarray
    normal: np.ndarray

    def __post_init__(self):
        point = _vec3("plane point", self.point)
        normal = np.array(_vec3("plane normal", self.normal))
        length = float(np.linalg.norm(normal))
        if length == 0.0:
            raise ValueError("plane normal must be non-zero")
        normal /= length
        normal.setflags(write=False)
        object.__setattr__(self, "point", point)
        object.__setattr__(self, "normal", normal)

    def signed_distance(self, X):
        X = _points(X)
        d = (X - self.point) @ self.normal
        return d, np.broadcast_to(self.normal, X.shape).copy()

    @property
    def scale(self) -> float:
        return float(np.abs(self.point).max())


@dataclass(frozen=True)
class Sphere(Collider):
    """Solid ball.

    Parameters
    ----------
    center : (3,) float
    radius : float
        Must be > 0.
    """

    center: np.ndarray
    radius: float

    def __post_init__(self):
        object.__setattr__(self, "center", _vec3("sphere center", self.center))
        object.__setattr__(self, "radius", _positive("sphere radius", self.radius))

    def signed_distance(self, X):
        X = _points(X)
        # At the centre every direction is nearest; +z is an arbitrary but fixed choice.
        norm, G = _unit_rows(X - self.center, np.array([0.0, 0.0, 1.0]))
        return norm - self.radius, G

    @property
    def scale(self) -> float:
        return float(np.abs(self.center).max() + self.radius)


@dataclass(frozen=True)
class Box(Collider):
    """Solid oriented box ``{center + R @ l : |l_i| <= half_extents_i}``.

    Parameters
    ----------
    center : (3,) float
    half_extents : (3,) float
        All > 0.
    rotation : (3, 3) float, optional
        Proper rotation whose columns are the box axes in world coordinates (identity by default).
    """

    center: np.ndarray
    half_extents: np.ndarray
    rotation: np.ndarray | None = None

    def __post_init__(self):
        center = _vec3("box center", self.center)
        half = _vec3("box half_extents", self.half_extents)
        if np.any(half <= 0.0):
            raise ValueError(f"box half_extents must all be > 0, got {half.tolist()}")
        if self.rotation is None:
            R = np.eye(3)
        else:
            R = np.array(self.rotation, dtype=np.float64)
            if R.shape != (3, 3):
                raise ValueError(f"box rotation must have shape (3, 3), got {R.shape}")
            if not np.all(np.isfinite(R)):
                raise ValueError("box rotation must be finite")
            if np.abs(R.T @ R - np.eye(3)).max() > 1e-8:
                raise ValueError("box rotation must be orthonormal (R.T @ R == I)")
            if np.linalg.det(R) < 0.0:
                raise ValueError("box rotation must be a proper rotation (det = +1), got a reflection")
        R.setflags(write=False)
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "half_extents", half)
        object.__setattr__(self, "rotation", R)

    def signed_distance(self, X):
        X = _points(X)
        L = (X - self.center) @ self.rotation  # box-local coordinates
        sign = np.where(L >= 0.0, 1.0, -1.0)
        Q = np.abs(L) - self.half_extents
        Qp = np.maximum(Q, 0.0)
        outside, Gl = _unit_rows(Qp, np.zeros(3))
        # Inside (all Q <= 0) the nearest face is the one with the largest Q; ties take the first axis.
        inside = ~(outside > 0.0)
        k = np.argmax(Q, axis=1)
        rows = np.flatnonzero(inside)
        Gl[rows] = 0.0
        Gl[rows, k[rows]] = 1.0
        d = outside + np.minimum(Q.max(axis=1), 0.0)
        return d, (Gl * sign) @ self.rotation.T

    @property
    def scale(self) -> float:
        return float(np.abs(self.center).max() + self.half_extents.max())


@dataclass(frozen=True)
class Capsule(Collider):
    """Solid capsule: points within ``radius`` of the segment ``a``-``b``.

    Parameters
    ----------
    a, b : (3,) float
        Distinct segment end points (use :class:`Sphere` for ``a == b``).
    radius : float
        Must be > 0.
    """

    a: np.ndarray
    b: np.ndarray
    radius: float

    def __post_init__(self):
        a = _vec3("capsule a", self.a)
        b = _vec3("capsule b", self.b)
        if np.array_equal(a, b):
            raise ValueError("capsule end points a and b must differ (use a sphere for a == b)")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "radius", _positive("capsule radius", self.radius))

    def signed_distance(self, X):
        X = _points(X)
        ab = self.b - self.a
        t = np.clip((X - self.a) @ ab / (ab @ ab), 0.0, 1.0)
        # On the axis every radial direction is nearest: take a fixed one perpendicular to it.
        axis = int(np.argmin(np.abs(ab)))
        perp = np.cross(ab, np.eye(3)[axis])
        norm, G = _unit_rows(X - (self.a + t[:, None] * ab), perp / np.linalg.norm(perp))
        return norm - self.radius, G

    @property
    def scale(self) -> float:
        return float(max(np.abs(self.a).max(), np.abs(self.b).max()) + self.radius)


def _check_colliders(colliders) -> tuple[Collider, ...]:
    if isinstance(colliders, Collider) or not isinstance(colliders, Sequence):
        raise ValueError("colliders must be a list or tuple of Collider objects")
    for i, c in enumerate(colliders):
        if not isinstance(c, Collider):
            raise ValueError(f"colliders[{i}] is a {type(c).__name__}, not a Collider")
    return tuple(colliders)


def _check_margin(margin) -> float:
    m = float(margin)
    if not np.isfinite(m) or m < 0.0:
        raise ValueError(f"margin must be a finite number >= 0, got {margin!r}")
    return m


def default_stiffness(young: float, thickness: float) -> float:
    """The collider penalty's stiffness ``k = 10 Y t`` (energy / length²).

    ``Y t`` is the stiffness a vertex of the membrane has (a displacement ``δ`` of one vertex of a
    mesh of edge ``h`` strains its edges by ``δ / h``, over an area ``~h²``: energy ``~Y t δ²``, for
    any ``h``), and what the solver's preconditioner, the membrane's stiffness matrix, scales its
    steps by. A penalty ten times that keeps the solve well conditioned, and a vertex pressed in by a
    force ``F`` sinks ``F / (10 Y t)``: a tenth of an edge for a force of ``Y t h``, the force of a
    unit strain on an edge, far beyond the sheet's weight or its folds' push. :func:`project_out`
    then lifts it onto the surface. The former ``10³ Y t / h̄`` (``3·10⁴ Y t`` at ``h̄ = 0.035``) made
    the solves crawl: the steps the preconditioner proposed pushed contact vertices thousands of
    times too deep, line searches cut them to almost nothing, and a sheet on a box ended every step on
    the iteration cap or in a stalled line search with forces of up to 50 ``Y t h̄``.
    """
    return STIFFNESS_RATIO * float(young) * float(thickness)


def collider_energy(
    V: np.ndarray, colliders: Sequence[Collider], stiffness: float, margin: float = 0.0
) -> tuple[float, np.ndarray]:
    """Penalty energy keeping vertices at least ``margin`` outside every collider.

    ``E = 0.5 * stiffness * sum_c sum_v max(0, margin - d_c(v))**2``; C1 in ``V``.

    Parameters
    ----------
    V : (n, 3) float64
        Vertex positions.
    colliders : sequence of Collider
    stiffness : float
        Penalty stiffness (energy / length**2), >= 0.
    margin : float
        Distance outside the surface below which the penalty starts, >= 0.

    Returns
    -------
    E : float
    G : (n, 3) float64
        Exact gradient ``dE/dV``.
    """
    V = _points(V)
    colliders = _check_colliders(colliders)
    k = float(stiffness)
    if not np.isfinite(k) or k < 0.0:
        raise ValueError(f"stiffness must be a finite number >= 0, got {stiffness!r}")
    margin = _check_margin(margin)
    E = 0.0
    G = np.zeros_like(V)
    for c in colliders:
        d, g = c.signed_distance(V)
        act = np.flatnonzero(d < margin)
        if len(act) == 0:
            continue
        pen = margin - d[act]
        E += 0.5 * k * float(pen @ pen)
        G[act] -= (k * pen)[:, None] * g[act]
    return E, G


def project_out(
    V: np.ndarray, colliders: Sequence[Collider], margin: float = 0.0, max_sweeps: int = 100
) -> np.ndarray:
    """Move every vertex closer than ``margin`` to a collider out along the distance gradient.

    A single convex collider is left in one step (the moved vertex lands at distance ``margin``, plus
    a relative roundoff slack of 1e-12). Overlapping colliders are swept Gauss-Seidel style, each
    sweep revisiting only the vertices the previous one moved, until no vertex is closer than
    ``margin`` to any collider. Vertices that are already clear are returned bit-identical.

    Parameters
    ----------
    V : (n, 3) float64
        Vertex positions (not modified).
    colliders : sequence of Collider
    margin : float
        Required clearance, >= 0.
    max_sweeps : int
        Cap on the number of sweeps.

    Returns
    -------
    V_out : (n, 3) float64
        Positions with ``d_c(V_out[v]) >= margin`` for every collider ``c`` and vertex ``v``.

    Raises
    ------
    RuntimeError
        If vertices are still inside after ``max_sweeps`` (colliders that leave no room, e.g. two
        facing half-spaces, or a vertex wedged in a cusp between solids).
    """
    V = _points(V)
    colliders = _check_colliders(colliders)
    margin = _check_margin(margin)
    if int(max_sweeps) < 1:
        raise ValueError(f"max_sweeps must be >= 1, got {max_sweeps!r}")
    out = V.copy()
    todo = np.arange(len(V))
    for _ in range(int(max_sweeps)):
        moved = np.zeros(len(todo), dtype=bool)
        for c in colliders:
            X = out[todo]
            d, g = c.signed_distance(X)
            act = np.flatnonzero(d < margin)
            if len(act) == 0:
                continue
            scale = 1.0 + np.abs(X[act]).max(axis=1) + c.scale + margin
            push = margin - d[act] + _SLACK * scale
            out[todo[act]] = X[act] + push[:, None] * g[act]
            moved[act] = True
        todo = todo[moved]
        if len(todo) == 0:
            return out
    worst = int(todo[0])
    raise RuntimeError(
        f"project_out: {len(todo)} vertices still within margin {margin} of a collider after "
        f"{int(max_sweeps)} sweeps (first: vertex {worst} at {out[worst].tolist()}); "
        "the colliders leave no room there"
    )


class CollidersTerm(EnergyTerm):
    """The penalty of ``Objective.colliders`` (:func:`collider_energy`)."""

    name, load = "colliders", True

    def __init__(self, colliders: tuple, stiffness: float):
        self.colliders, self.stiffness = colliders, stiffness

    @classmethod
    def build(cls, obj):
        return cls(obj.colliders, obj.collider_stiffness) if obj.colliders else None

    def energy(self, V, G):
        Ec, Gc = collider_energy(V, self.colliders, self.stiffness)
        G += Gc
        return Ec

    def sums_to_zero(self, obj):
        return False
