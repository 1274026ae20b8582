"""Mechanics: energies, colliders, contact and the quasi-static solver."""
