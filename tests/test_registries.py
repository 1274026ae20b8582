"""Each enumerated list and default lives once: the schema's choices are the registries' lists,
and its defaults the engine's (issue 25)."""

from __future__ import annotations

import dataclasses
from typing import get_args

import numpy as np
import pytest

from growcli import recipe as rc
from growcli.fields import OUTPUT_ATTRIBUTES
from growcli.mechanics import bending, objective, registry
from growcli.output.meshfile import ATTRIBUTE_FORMATS, FORMATS, FileInfo
from growcli.tools.kernels import KERNELS, kernel_weight


def _choices(model, name):
    """The literal choices of field ``name`` (of a list's items for a list field)."""
    ann = model.model_fields[name].annotation
    if getattr(ann, "__origin__", None) is list:
        ann = get_args(ann)[0]
    return get_args(ann)


def test_schema_choices_are_the_registries():
    assert _choices(rc.Material, "bending") == objective.BENDING_FORMS == ("shell", *bending.FORMS)
    assert _choices(rc.Material, "pressure_mode") == objective.PRESSURE_MODES
    assert _choices(rc.Output, "formats") == FORMATS and set(ATTRIBUTE_FORMATS) <= set(FORMATS)
    assert _choices(rc.Output, "attributes") == OUTPUT_ATTRIBUTES
    assert get_args(rc.Kernel) == KERNELS
    for k in KERNELS:  # every kernel the schema offers is one the tools compute
        assert kernel_weight(k, np.array([0.0]))[0] == 1.0
    with pytest.raises(ValueError):
        kernel_weight("cosine", np.array([0.0]))


def test_the_terms_blocks_are_the_material_blocks_with_the_engine_defaults():
    blocks = registry.blocks()
    assert set(blocks) == {"gravity", "foundation"}
    for key, dc in blocks.items():
        model = rc.Material.model_fields[key].annotation.__args__[0]  # `Block | None`
        fields = {f.name: f for f in dataclasses.fields(dc)}
        assert set(model.model_fields) == set(fields)
        for name, f in fields.items():
            got = model.model_fields[name].get_default(call_default_factory=True)
            if f.default is dataclasses.MISSING:
                assert model.model_fields[name].is_required(), (key, name)
            else:
                assert (tuple(got) if isinstance(got, list) else got) == f.default, (key, name)


def test_material_defaults_are_the_engines():
    engine, schema = objective.Material(), rc.Material()
    for f in dataclasses.fields(engine):
        if f.name != "blocks":
            assert getattr(schema, f.name) == getattr(engine, f.name), f.name
    assert schema.engine() == engine
    assert rc.Output().meters_per_unit == FileInfo().meters_per_unit


def test_a_block_reaches_the_engine_as_its_dataclass():
    from growcli.mechanics.gravity import Gravity

    m = rc.Material.model_validate({"gravity": {"weight": 1e-4}}).engine()
    assert m.blocks == {"gravity": Gravity(1e-4, (0.0, 0.0, -1.0))}
