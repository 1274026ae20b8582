"""Objective's energy terms: each named, together the total (the gradients: tests/test_energies.py)."""

from __future__ import annotations

import numpy as np
import pytest
from test_energies import irregular_sphere

from growcli.mechanics import bending
from growcli.mechanics.colliders import Plane
from growcli.mechanics.contact import SelfContact
from growcli.mechanics.objective import Material, Objective
from growcli.mesh import build_topology, edge_lengths


def test_terms_are_named_and_sum_to_the_total():
    V, F, _ = irregular_sphere(7)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E) * 1.1
    H = bending.mean_curvature(V, topo, rest)
    obj = Objective(topo, rest, H, Material(pressure=0.1, compression_pressure=0.5, thickness=0.05),
                    colliders=(Plane(point=[0, 0, -0.9], normal=[0, 0, 1]),),
                    contact=SelfContact(F, len(V), 0.4, 5.0, rings=2))
    assert [t.name for t in obj.energy_terms] == ["membrane", "bending", "follower", "colliders", "contact"]
    obj.linearise(V)
    terms = obj.terms(V)
    assert set(terms) == {"membrane", "bending", "follower", "colliders", "contact", "loads"}
    loads = [t.energy(V, np.zeros_like(V)) for t in obj.energy_terms if t.load]
    assert terms["loads"] == sum(loads, 0.0) and any(e != 0.0 for e in loads)
    assert [terms[t.name] for t in obj.energy_terms if t.load] == loads
    assert obj(V)[0] == pytest.approx(terms["membrane"] + terms["bending"] + terms["loads"], rel=1e-12)


def test_only_the_terms_a_surface_needs():
    V, F, _ = irregular_sphere(5)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E)
    plain = Objective(topo, rest, np.zeros(len(V)), Material())
    assert [t.name for t in plain.energy_terms] == ["membrane", "bending"]
    vol = Objective(topo, rest, np.zeros(len(V)), Material(pressure=0.2, pressure_mode="volume"))
    assert [t.name for t in vol.energy_terms] == ["membrane", "bending", "volume"] and vol.follower is None
