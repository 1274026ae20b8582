"""Parts of a grown asset as data: which vertex and face is stem, leaf or petal (docs/manifest.md,
"Parts").

A renderer shades a stem and its leaves apart, and a layout tool picks a plant's leaves, only if the
files say which is which. The run knows it exactly: rule-spawned blades are their own connected
components and carry ``leaf_id`` (``k`` on blade ``k``, 0 on the grown surface;
:mod:`growcli.tools.leaves`), which remeshing keeps exact inside each blade. So the part of a vertex
is read off ``leaf_id`` when the files are written, not carried as another field that could drift
from it: a blade is a petal when its ``leaf_id`` is one of a flower's (the live petals of
:mod:`growcli.tools.petals`, kept in the checkpoint). The ``part`` attribute holds the code of
:data:`PARTS` (``stem`` 0, ``leaf`` 1, ``petal`` 2), the
``leaf_id`` attribute the blade number; GLB gives each part its own primitive and USD its own
``GeomSubset``, each with the part's material (:data:`growcli.output.meshfile.PART_LOOKS`).
"""

from __future__ import annotations

import numpy as np

from .fields import LEAF

__all__ = ["PART", "PARTS", "face_parts", "vertex_parts"]

#: The output attribute holding each vertex's part code.
PART = "part"
#: Part names; a part's code (the ``part`` attribute) is its index.
PARTS = ("stem", "leaf", "petal")


def vertex_parts(fields, n: int, petals=()) -> np.ndarray:
    """``(n,) float64`` the part code of every vertex: 2 (petal) where ``leaf_id`` is one of
    ``petals``, 1 (leaf) where it is another number above 0, else 0 (stem).

    Parameters
    ----------
    fields : mapping of str to array
        A surface's fields (or a file's attributes); without ``leaf_id`` every vertex is stem.
    n : int
        Number of vertices.
    petals : iterable of int
        The ``leaf_id`` of the blades that are petals.
    """
    lid = fields.get(LEAF)
    if lid is None:
        return np.zeros(n)
    ids = np.rint(np.asarray(lid, dtype=np.float64))
    part = (ids > 0).astype(np.float64)
    petal = np.asarray(list(petals), dtype=np.float64)
    if len(petal):
        part[(ids > 0) & np.isin(ids, petal)] = float(PARTS.index("petal"))
    return part


def face_parts(part: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``(m,) int64`` the part code of every face: the highest of its corners' (a face of a blade
    has only blade corners; a LOD vertex's averaged code rounds to its own part).

    Parameters
    ----------
    part : (n,) float64
        Part codes per vertex (:func:`vertex_parts`, or a file's ``part`` attribute).
    F : (m, 3) int64
    """
    return np.rint(np.asarray(part, dtype=np.float64))[np.asarray(F)].max(axis=1).astype(np.int64)
