"""Names of the per-vertex fields a :class:`~growcli.surface.Surface` carries (``Surface.fields``).

Remeshing carries every field (interpolated at new vertices); the outputs write some of them as
vertex attributes (docs/manifest.md). One vocabulary, spelled here only:

- ``uv`` : (n, 2) texture coordinates of a file mesh or primitive (``projection: uv``).
- ``leaf_id`` : (n,) 0 on the grown surface, ``k`` on the vertices of rule-spawned leaf blade ``k``
  (:mod:`growcli.tools.leaves`).
- ``branch`` : (n,) int64, the branch order (depth) of the tracked tip whose apex last swept each
  vertex (0: the recipe spot's stem and the initial surface; :mod:`growcli.tools.leaves`); integer,
  so remeshing copies it, never averages it.
- ``birth`` : (n,) the time each vertex was created (0 for the initial mesh, the step's end time
  for a split's new vertex, the mean of the two for a collapse); the output ``age`` is ``t - birth``.
- ``origin`` : (n, 3) the initial-surface point a primitive's vertex came from, where its output
  UVs are computed (:mod:`growcli.output.uvs`).
- ``attach_pin``, ``attach_plane``, ``attach_line`` : (n,) bool, the vertices a constraint holds
  (:func:`attach_field`; bool fields survive remeshing by AND), and ``attach_dir`` : (n, 3) the
  plane normal or line direction of each plane- or line-held vertex.
- ``tied`` : (n,) bool, the vertices a tie holds to another inside the solve (a leaf blade's base row,
  :mod:`growcli.tools.leaves`, :mod:`growcli.mechanics.ties`); remeshing keeps them as it keeps attached ones.
- ``leaf_margin`` : (n,) 0..1, how far across its blade a leaf vertex sits (0 on the midrib, 1 on the
  margin, 0 on a petiole): where a blade's ``margin`` growth and ``rib`` stiffness act.
- ``leaf_along`` : (n,) 0..1, how far along its blade a leaf vertex sits (0 on the petiole, 1 at the
  tip): the ``margin`` growth tapers to 0 at both ends.
- ``thickness`` : (n,) the material thickness's multiplier at each vertex (absent: 1): the membrane's
  stiffness scales by it, the bending's by its cube (a leaf blade thinner than its stem).
- ``edge_scale`` : (n,) the remesh target's multiplier at each vertex (absent: 1; a blade's triangle
  budget keeps its own, finer edge as it grows).
- ``frame_dir`` : (n, 3) the painted tangent direction of surface tools and tensor ``growth``,
  re-projected into the tangent planes at each step (:mod:`growcli.tools.toolset`): the recipe's
  ``+z`` projected (:func:`growcli.growth.axis_frames`).
- ``frame_dir:<tool>`` : (n, 3) the same for a surface tool with its own ``frame`` axis, and
  ``frame_dir:`` (no tool name) for a tensor ``growth`` with one (:func:`frame_field`).
- ``mask:<tool>`` : (n,) a surface tool's region, 0..1 (:func:`mask_field`).
- ``tex:<tool>:<value>`` : (n,) a value painted by a texture or by ``interpolate`` points
  (:func:`texture_field`).
- ``field:<tool>:<value>`` : (n,) a procedural value stored at setup, and ``field:<tool>:d`` the
  material geodesic distance its expressions read (:func:`value_field`, :func:`distance_field`).

``growth`` is not carried: it is the output attribute :meth:`ToolSet.fields` computes.
"""

from __future__ import annotations

UV = "uv"
LEAF = "leaf_id"
BRANCH = "branch"
BIRTH = "birth"
ORIGIN = "origin"
FRAME_DIR = "frame_dir"
TIED = "tied"
LEAF_MARGIN = "leaf_margin"
LEAF_ALONG = "leaf_along"
EDGE_SCALE = "edge_scale"
THICKNESS = "thickness"
GROWTH = "growth"
#: the per-vertex attributes a run can write (``output.attributes``; growcli/frames.py ``vertex_attributes``)
OUTPUT_ATTRIBUTES = (GROWTH, "strain", "age", "rest_ratio", "part", LEAF, BRANCH)
ATTACH_KINDS = ("pin", "plane", "line")
ATTACH_DIR = "attach_dir"


def attach_field(kind: str) -> str:
    """The bool field of the vertices held by constraints of ``kind`` (one of :data:`ATTACH_KINDS`)."""
    return f"attach_{kind}"


def frame_field(tool: str | None) -> str:
    """The painted-frame field of surface tool ``tool`` with its own ``frame`` axis (None: of the
    recipe's global ``growth``); tools without one read :data:`FRAME_DIR`."""
    return f"{FRAME_DIR}:{tool or ''}"


def mask_field(tool: str) -> str:
    """The field holding surface tool ``tool``'s region mask."""
    return f"mask:{tool}"


def texture_field(tool: str, value: str) -> str:
    """The field holding a tool's painted ``value`` (one of :data:`growcli.paint.textures.VALUES`): sampled
    from its texture, or spread from its ``interpolate`` points (:mod:`growcli.paint.painting`)."""
    return f"tex:{tool}:{value}"


def value_field(tool: str, value: str) -> str:
    """The field holding a tool's stored procedural ``value`` (an expression without ``t``)."""
    return f"field:{tool}:{value}"


def distance_field(tool: str) -> str:
    """The field holding a tool's material geodesic distance ``d``."""
    return f"field:{tool}:d"
