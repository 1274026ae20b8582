"""The state of a growing surface: current shape, reference state and per-vertex fields."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from .mechanics import bending, shell
from .mechanics.constraints import Attachments
from .fields import ATTACH_DIR, ATTACH_KINDS, BIRTH, TIED, attach_field
from .mesh import Topology, build_topology, edge_lengths

# Per-vertex attachment fields; bool fields survive remeshing by AND (see growcli.remeshing.remesh), so a
# vertex created between two attached vertices is attached, and one next to a free vertex is free.
ATTACH_FIELDS = tuple(attach_field(k) for k in ATTACH_KINDS)


@dataclass
class Surface:
    """A triangle mesh with its reference state (docs/model.md §1).

    Attributes
    ----------
    V : (n, 3) float64
        Current positions.
    F : (m, 3) int64
        Consistently oriented faces.
    rest_len : (k,) float64
        Rest length per edge of ``topo.E``.
    rest_H : (n,) float64
        Rest mean curvature per vertex (the ``hinge`` and ``mean_curvature`` bending forms).
    fields : dict of str to (n, ...) arrays
        Per-vertex fields (growth parameters, birth time, attachment masks...).
    anchor_face : (p,) int64
        Surface-attached points (tool anchors, curve control points): their face...
    anchor_bary : (p, 3) float64
        ...and barycentric coordinates.
    rest_b : (m, 3) float64
        Rest second fundamental form per face, as its values ``b̄(ē_i, ē_i)`` on the face's rest
        edges (the ``shell`` form, :mod:`growcli.mechanics.shell`); None: the isotropic
        ``b̄ = H̄ ā`` of ``rest_H``.
    """

    V: np.ndarray
    F: np.ndarray
    rest_len: np.ndarray
    rest_H: np.ndarray
    fields: dict = field(default_factory=dict)
    anchor_face: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    anchor_bary: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    rest_b: np.ndarray | None = None

    def rest_form(self) -> np.ndarray:
        """``(m, 3) float64`` the rest second fundamental form (``rest_b``, or ``b̄ = H̄ ā``)."""
        if self.rest_b is not None:
            return self.rest_b
        return shell.isotropic_rest_b(self.topo, self.rest_len, self.rest_H)

    @cached_property
    def topo(self) -> Topology:
        return build_topology(self.F, len(self.V))

    @classmethod
    def from_mesh(cls, V: np.ndarray, F: np.ndarray, flat_tol: float = 1e-9) -> "Surface":
        """A surface at rest in its initial shape: rest lengths are the current ones and rest
        curvature is measured (exactly 0 where the mesh is flat to ``flat_tol`` radians, so a flat
        start has no spurious rest bend)."""
        V = np.ascontiguousarray(V, dtype=np.float64)
        F = np.ascontiguousarray(F, dtype=np.int64)
        topo = build_topology(F, len(V))
        L = edge_lengths(V, topo.E)
        hinges, _ = bending.hinge_table(topo)
        theta = bending.dihedral_angles(V, hinges)
        bent = np.abs(theta).max(initial=0.0) > flat_tol
        H = bending.mean_curvature(V, topo, L) if bent else np.zeros(len(V))
        B = shell.second_form(V, topo) if bent else np.zeros((len(F), 3))
        s = cls(V=V, F=F, rest_len=L, rest_H=H, rest_b=B, fields={BIRTH: np.zeros(len(V))})
        s.__dict__["topo"] = topo
        return s

    def with_(self, **changes) -> "Surface":
        """A copy with some attributes replaced (the arrays are shared, not copied). The cached
        topology carries over unless ``F`` changes, so the engine never rebuilds it needlessly."""
        out = replace(self, **changes)
        if "F" not in changes and "topo" in self.__dict__:
            out.__dict__["topo"] = self.topo
        return out

    def attachments(self) -> Attachments:
        """Attachments from the ``attach_*`` fields (direction in ``attach_dir``)."""
        n = len(self.V)
        items = []
        d = self.fields.get(ATTACH_DIR)
        for name, kind in zip(ATTACH_FIELDS, ATTACH_KINDS):
            mask = self.fields.get(name)
            if mask is None or not mask.any():
                continue
            ids = np.flatnonzero(mask)
            if kind == "pin":
                items.append((kind, ids, None))
            else:
                # directions may differ per vertex: one item per distinct direction keeps it exact
                for v in ids.tolist():
                    items.append((kind, [v], d[v]))
        return Attachments.build(n, items) if items else Attachments.empty()

    def locked(self) -> np.ndarray:
        """``(n,) bool`` vertices remeshing must neither move nor remove (attached and tied ones)."""
        mask = np.zeros(len(self.V), dtype=bool)
        for name in (*ATTACH_FIELDS, TIED):
            if name in self.fields:
                mask |= self.fields[name]
        return mask

    def anchor_points(self) -> np.ndarray:
        """``(p, 3)`` current 3D positions of the surface-attached points."""
        return np.einsum("pi,pij->pj", self.anchor_bary, self.V[self.F[self.anchor_face]])
