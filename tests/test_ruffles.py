"""Issue 22's ruffled recipes at a reduced size: the frill of `sea_slug`, the two generations of
`kale`'s rim and `celosia`'s crest (growcli/rim.py measures them).

Each grows through the CLI in-process (tests/test_gallery.py's ``grow``) with coarser ``--set``
overrides; the recipes' own values are the gallery size of ``make gallery``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_gallery import grow

from growcli.mechanics.contact import count_intersections
from growcli.output import meshfile
from growcli.rim import boundary_loops, frill_waves

pytestmark = pytest.mark.e2e

# sea_slug at the test size: a quarter of the length, an edge 1.3x the recipe's, the frills' growth
# length widened from 0.03 to 0.04 (2 edges), and no fading at the ends (on this short body it cost a
# wave: 3, the body's sides 0.102 down; without it clean here too: 4 waves, 0.091)
SLUG = ("mesh.width=1.5", "mesh.edge=0.02", "tools.1.surface.field.d1=1 + 2 * exp((abs(y) - 0.32) / 0.04)",
        "output.attributes=[growth]")


def manifest(tmp: Path, tag: str, recipe: str) -> dict:
    return json.loads((tmp / tag / recipe / "manifest.json").read_text())


@pytest.fixture(scope="module")
def slug(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("slug")
    V, F = grow(tmp, "sea_slug", *SLUG)
    _, _, attrs = meshfile.read_mesh(tmp / "run" / "sea_slug" / "sea_slug.ply")
    return V, F, attrs["growth"], manifest(tmp, "run", "sea_slug")


def test_sea_slug_frills_ruffle_into_waves(slug):
    V, F, growth, man = slug
    # an equilibrium in every frame, and a sheet that never passes through itself
    assert man["status"] == "done"
    assert all(f["capped_steps"] == 0 and f["intersections"] == 0 for f in man["frames"])
    assert count_intersections(V, F) == 0
    free = growth > 0.5 * growth.max()  # the material within 0.034 of a grown edge (growth: sqrt(d1 d2) - 1)
    # one frill, the longest free stretch; waves from mode 2 up (a straight body has no overall warp)
    waves, rms, length = frill_waves(V, F, free, first=2)
    # the free edge grew ~2.7x (1 + 2 e^0 = 3x per unit time at the edge, less just inside it) ...
    assert length > 2.2 * 1.5
    # ... and took it up in a few long waves out of the sheet (measured 4 along 1.5; counted from
    # mode 5 up, as round a leaf's rim, the strongest band would be a harmonic at 10)
    assert waves >= 3, waves
    assert rms > 0.01


def test_sea_slug_body_is_a_half_tube_held_along_its_midline(slug):
    V, F, growth, _ = slug
    # the pinned midline (the rows within 0.01 of y = 0) does not move: on z = 0 the body's full length
    mid = np.abs(V[:, 1]) < 0.01
    assert mid.sum() >= 1.5 / 0.02
    np.testing.assert_allclose(V[mid, 2], 0.0, atol=1e-9)
    assert np.ptp(V[mid, 0]) == pytest.approx(1.5, abs=0.05)
    # the body (the strip's middle 0.4, bent across at 5 per unit time for 1) curls round it: a
    # curvature 5 over its half-width 0.2 drops its sides R (1 - cos(0.2 / R)) = 0.092 (R = 0.2)
    # below the midline, where the frills start (measured 0.091): the frills do not bend it back
    body = growth < np.sqrt(1 + 2 * np.exp((0.2 - 0.32) / 0.04)) - 1  # material |y| < 0.2
    assert -V[body, 2].min() == pytest.approx(0.092, rel=0.15)
    assert V[body, 2].max() < 0.01  # a dome over its midline, not a trough


# kale at the test size, on the recipe's `lbfgs_newton`: a 0.05 start, the rim refined to 0.045 only (the
# recipe: 0.04, 0.015). Coarse, but the two generations already show (measured: bands at 6 and 18 waves,
# the finer with 2.0 of the coarser's power, a 10-wave band between); the recipe's are 6 and 20
# (bench/rim_bands.py). From a 0.06 start Newton reaches another equilibrium, 10/20/32 waves (recipe header)
KALE = ("mesh.edge=0.05", "remesh.edge=0.15", "remesh.adaptive={min_edge: 0.045, growth_rate: 0.35}")


@pytest.fixture(scope="module")
def kales(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("kale")
    return {tag: (grow(tmp, "kale", *KALE, *sets, tag=tag), manifest(tmp, tag, "kale"))
            for tag, sets in (("both", ()), ("broad", ("tools.1.surface.intensity=0",)))}


def test_kale_margin_band_puts_waves_on_the_rim(kales):
    from growcli.rim import power_spectrum, rim_profile, two_generations, wave_bands

    for (V, F), man in kales.values():
        assert man["status"] == "done"
        assert all(f["capped_steps"] == 0 and f["intersections"] == 0 for f in man["frames"])
    spectra = {}
    for tag, ((V, F), _) in kales.items():
        z, length = rim_profile(V, boundary_loops(V, F)[0])
        spectra[tag] = (power_spectrum(z), length)
    (both, l_both), (broad, l_broad) = spectra["both"], spectra["broad"]
    # the narrow band doubles the rim (measured 17.6 against the broad band's 9.4) ...
    assert l_both > 1.6 * l_broad
    # ... and puts its length into waves from mode 10 up: power there ~50x the broad band's alone
    assert both[10:].sum() > 10 * broad[10:].sum()
    # waves on waves: a coarse band of >= 5 waves and a finer one of >= 3x as many with >= 1/10 of its
    # power (growcli/rim.py two_generations), which the broad band alone does not make (its one faint
    # band, 6 waves, is all it has)
    pair = two_generations(wave_bands(both))
    assert pair is not None, wave_bands(both)
    coarse, fine = pair
    assert coarse.peak >= 5 and fine.peak >= 3 * coarse.peak and fine.power >= 0.1 * coarse.power
    assert two_generations(wave_bands(broad)) is None


# celosia at the test size: a 0.12 start, the grown annulus refined to 0.12 only (the recipe: 0.08 and
# 0.07); the recipe's time (one unit: the narrow band's first half unit)
CELOSIA = ("mesh.edge=0.12", "remesh.edge=0.24", "remesh.adaptive={min_edge: 0.12, growth_rate: 0.5}",
           "output.attributes=[growth]")


@pytest.fixture(scope="module")
def bloom(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("celosia")
    from growcli.output import state

    V, F = grow(tmp, "celosia", *CELOSIA)
    arrays, _ = state.load_checkpoint(tmp / "run" / "celosia" / "checkpoint.npz")
    return V, F, arrays, manifest(tmp, "run", "celosia")


def test_celosia_folds_on_folds_into_a_crest_over_its_held_middle(bloom):
    from growcli.mesh import face_areas
    from growcli.primitives import disc
    from growcli.rim import power_spectrum, rim_profile, wave_bands

    V, F, arrays, man = bloom
    # an equilibrium in every frame, and folds pressed together that never pass through each other
    assert man["status"] == "done"
    assert all(f["capped_steps"] == 0 and f["intersections"] == 0 for f in man["frames"])
    assert count_intersections(V, F) == 0
    # the held middle (the material within 0.4 of the centre, pinned) is where it was, and no fold
    # went under it: the floor (a plane collider at z = -0.01) holds them all above
    X, held = arrays["V"], arrays["field.attach_pin"].astype(bool)  # the simulation's float64 state
    assert held.sum() >= 20 and np.hypot(X[held, 0], X[held, 1]).max() < 0.4
    np.testing.assert_allclose(X[held, 2], 0.0, atol=1e-12)
    assert X[:, 2].min() >= -0.01 - 1e-9
    # the rim band took up the area: measured 6.6x the start disc's
    V0, F0 = disc(1.0, 0.12)
    gain = face_areas(V, F).sum() / face_areas(V0, F0).sum()
    assert gain > 5.0, gain
    # ... in a crest that rises off the floor (the rim's median height, measured 0.68) ...
    loop = boundary_loops(V, F)[0]
    assert np.median(V[loop, 2]) > 0.4
    # ... folded on folds: the rim's height has a band of >= 5 waves (the broad band's lobes, not a
    # saddle) and a finer one of >= 2.5x as many with >= 0.2 of its power (the narrow band's folds on
    # them; measured 5 and 13 waves, 0.44)
    z, length = rim_profile(V, loop)
    bands = wave_bands(power_spectrum(z))
    # the rim took its growth, 4 x 3^0.5 = 6.9x (measured 43.5, 6.93x its start), in those folds
    assert length > 6.0 * 2 * np.pi
    coarse = bands[0]
    assert coarse.peak >= 5, bands
    assert any(b.peak >= 2.5 * coarse.peak and b.power >= 0.2 * coarse.power for b in bands[1:]), bands
