"""Pressure terms.

Follower pressure (after the normal-stress term of Combaz & Neyret 2002, re-linearised per solver
sub-step): ``E_p = −Σ_v p_v Ã_v ñ_v · (x_v − x̃_v)``, where ``x̃`` is the shape at the start of the
sub-step and ``Ã_v``, ``ñ_v`` the vertex area and normal frozen there. It is linear in ``x``, so within a
sub-step it is an exact potential; re-linearising makes it follow the surface as it turns.

``p_v = p + c · compression_v``: the optional second term pushes compressed regions outwards, which
chooses the side a fold bulges to. ``compression_v`` is the mean over the vertex's edges of
``max(0, 1 − L/L̄)`` (how much shorter than rest they are).

A free open sheet (no attachment, no collider) feels a net force and torque from that load, so it
has no equilibrium: the solver would carry it away. There the load is *balanced*: the area-weighted
mean force and the net torque about the area centroid are removed (:func:`balance`), which leaves
the differential push (compressed parts out, the rest back), the part that shapes the sheet.

Volume pressure for closed meshes: ``E_V = −p · Volume(x)``, an exact potential.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mesh import edge_lengths, face_normals, scatter_faces
from .term import EnergyTerm


@dataclass(frozen=True)
class FollowerLoad:
    """A frozen follower load for one sub-step.

    Attributes
    ----------
    X0 : (n, 3) float64
        ``x̃``, the positions it was linearised at.
    force : (n, 3) float64
        ``p_v Ã_v ñ_v``.
    """

    X0: np.ndarray
    force: np.ndarray


def vertex_area_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``(n, 3)`` area-weighted vertex normals whose length is the barycentric vertex area."""
    # |N2| / 2 = face area; a third to each corner
    return scatter_faces(F, face_normals(V, F, unit=False) / 6.0, len(V))


def compression(V: np.ndarray, E: np.ndarray, rest_len: np.ndarray) -> np.ndarray:
    """``(n,)`` mean in-plane compression ``max(0, 1 − L/L̄)`` over each vertex's edges."""
    c = np.maximum(0.0, 1.0 - edge_lengths(V, E) / rest_len)
    n = len(V)
    num = np.bincount(E[:, 0], c, n) + np.bincount(E[:, 1], c, n)
    deg = np.bincount(E[:, 0], None, n) + np.bincount(E[:, 1], None, n)
    return np.divide(num, deg, out=np.zeros(n), where=deg > 0)


def balance(force: np.ndarray, X: np.ndarray, area: np.ndarray) -> np.ndarray:
    """``force`` minus the area-weighted uniform force and rigid rotation field that carry its net
    force and its net torque about the area centroid, so the result has neither.

    Parameters
    ----------
    force : (n, 3) float64
    X : (n, 3) float64
        Positions the torque is taken at.
    area : (n,) float64
        Vertex weights (areas), > 0 somewhere.
    """
    a = area / area.sum()
    out = force - a[:, None] * force.sum(axis=0)
    r = X - a @ X
    torque = np.cross(r, out).sum(axis=0)
    # inertia J = Σ a (|r|² I − r rᵀ): Σ r × (a ω × r) = J ω; pinv for a sheet degenerate to a line
    J = np.eye(3) * float(np.einsum("i,ij,ij->", a, r, r)) - np.einsum("i,ij,ik->jk", a, r, r)
    omega = np.linalg.pinv(J) @ torque
    return out - a[:, None] * np.cross(omega, r)


def follower_load(V: np.ndarray, F: np.ndarray, pressure: float, compression_pressure: float = 0.0,
                  E: np.ndarray | None = None, rest_len: np.ndarray | None = None,
                  balanced: bool = False, weight: np.ndarray | None = None) -> FollowerLoad:
    """Linearise the follower pressure at ``V``.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    pressure : float
        Global pressure ``p`` (force per area; positive pushes along the normals).
    compression_pressure : float
        ``c``; needs ``E : (k, 2)`` and ``rest_len : (k,)``.
    balanced : bool
        Remove the load's net force and torque (:func:`balance`), for a sheet nothing holds.
    weight : (n,) float64, optional
        Multiplies ``p_v`` per vertex (None: 1). A leaf blade has the outside on both of its sides,
        so no pressure difference across it: its vertices get 0 (an unbalanced push on a lamina
        thousands of times less stiff in bending than the stem rolls it up and never settles).
    """
    p = np.full(len(V), float(pressure))
    if compression_pressure:
        p = p + compression_pressure * compression(V, E, rest_len)
    if weight is not None:
        p = p * weight
    AN = vertex_area_normals(V, F)
    force = p[:, None] * AN
    if balanced:
        force = balance(force, V, np.linalg.norm(AN, axis=1))
    return FollowerLoad(X0=V.copy(), force=force)


def follower_energy(V: np.ndarray, load: FollowerLoad, G: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """``E_p`` and its (constant) gradient ``−p_v Ã_v ñ_v``, added into ``G`` when given."""
    if G is None:
        G = np.zeros_like(V)
    G -= load.force
    return -float(np.einsum("ij,ij->", load.force, V - load.X0)), G


def volume_energy(V: np.ndarray, F: np.ndarray, pressure: float, G: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """``−p · Volume(V)`` and its gradient for a closed, outward-oriented mesh."""
    if G is None:
        G = np.zeros_like(V)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    vol = float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)
    s = -pressure / 6.0
    np.add.at(G, F[:, 0], s * np.cross(b, c))
    np.add.at(G, F[:, 1], s * np.cross(c, a))
    np.add.at(G, F[:, 2], s * np.cross(a, b))
    return -pressure * vol, G


class FollowerTerm(EnergyTerm):
    """The follower pressure, re-linearised per sub-step (:func:`follower_load`)."""

    name, load, follows_shape = "follower", True, True

    def __init__(self, obj):
        self.obj = obj
        self.follower: FollowerLoad | None = None

    @classmethod
    def build(cls, obj):
        return cls(obj) if obj.uses_follower else None

    def linearise(self, V):
        o, m = self.obj, self.obj.material
        self.follower = follower_load(V, o.topo.F, m.pressure, m.compression_pressure, o.topo.E, o.rest_len,
                                      balanced=o.free_sheet, weight=o.pressure_weight)

    def energy(self, V, G):
        return 0.0 if self.follower is None else follower_energy(V, self.follower, G)[0]

    def sums_to_zero(self, obj):
        # a closed mesh's uniform pressure sums to zero, and a free sheet's load is balanced on
        # purpose; a pressure on an open sheet held by planes or lines, or a compression gain, is not
        return obj.material.compression_pressure == 0.0 and (obj.topo.is_closed or obj.free_sheet)


class VolumeTerm(EnergyTerm):
    """``−p·Volume`` on a closed mesh (``pressure_mode: volume``)."""

    name, load = "volume", True

    def __init__(self, F: np.ndarray, p: float):
        self.F, self.p = F, p

    @classmethod
    def build(cls, obj):
        m = obj.material
        return cls(obj.topo.F, m.pressure) if m.pressure_mode == "volume" and m.pressure else None

    def energy(self, V, G):
        return volume_energy(V, self.F, self.p, G)[0]
