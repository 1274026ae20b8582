"""The rim measurements (growcli/rim.py) on synthetic rims whose waves are known."""

from __future__ import annotations

import numpy as np
import pytest

from growcli.primitives import disc
from growcli.rim import boundary_loops, power_spectrum, rim_profile, rim_waves, two_generations, wave_bands


def wavy_disc(*waves: tuple[int, float], bowl: float = 0.0, tilt: float = 0.0):
    """A unit disc whose height is a sum of ``a · sin(k θ)`` plus a bowl ``bowl · r²`` and a tilt."""
    V, F = disc(1.0, 0.03)
    theta = np.arctan2(V[:, 1], V[:, 0])
    r = np.hypot(V[:, 0], V[:, 1])
    V[:, 2] = bowl * r**2 + tilt * V[:, 0] + sum(a * r**4 * np.sin(k * theta) for k, a in waves)
    return V, F


def test_a_single_wave_is_its_mode_and_amplitude():
    V, F = wavy_disc((7, 0.1), bowl=0.3, tilt=0.2)  # the bowl and the tilt are not waves
    waves, rms, bands = rim_waves(V, F)
    assert waves == 7
    # (the rim is a polygon of ~19 vertices a wave: its piecewise linear height holds a few % less)
    assert rms == pytest.approx(0.1 / np.sqrt(2), rel=0.05)
    assert bands[0].peak == 7 and bands[0].amplitude == pytest.approx(0.1, rel=0.05)
    assert two_generations(bands) is None


def test_waves_on_waves_are_two_generations():
    V, F = wavy_disc((6, 0.1), (24, 0.04))
    loop = boundary_loops(V, F)[0]
    z, length = rim_profile(V, loop)
    assert length > 2 * np.pi  # the 3-d length of the wavy loop
    p = power_spectrum(z)
    assert p.sum() == pytest.approx(np.mean(z**2), rel=1e-9)  # Parseval, modes 0 and 1 are 0 here
    bands = wave_bands(p)
    pair = two_generations(bands)
    assert pair is not None
    coarse, fine = pair
    assert (coarse.peak, fine.peak) == (6, 24)
    # 0.16 in the polar angle; along the 3-d arc length (longer where the fine wave is steep) the fine
    # wave's power spreads over neighbouring modes, so its band holds less
    assert 0.1 < fine.power / coarse.power <= 0.16


def test_a_weak_or_near_second_band_is_not_a_generation():
    assert two_generations(wave_bands(power_spectrum(rim_profile(*_rim((6, 0.1), (24, 0.02)))[0]))) is None  # 4 % power
    assert two_generations(wave_bands(power_spectrum(rim_profile(*_rim((6, 0.1), (12, 0.08)))[0]))) is None  # 2x only
    # a faint coarse band under the main waves is not their parent (2 % of the 12-wave band's power)
    assert two_generations(wave_bands(power_spectrum(rim_profile(*_rim((6, 0.015), (12, 0.1), (40, 0.02)))[0]))) is None
    # a warp into 3 lobes is the leaf's shape: no band starts below mode 5
    assert all(b.peak >= 5 for b in wave_bands(power_spectrum(rim_profile(*_rim((3, 0.3), (9, 0.05)))[0])))


def _rim(*waves):
    V, F = wavy_disc(*waves)
    return V, boundary_loops(V, F)[0]


def test_a_frill_is_counted_along_its_free_edge_only():
    from growcli.primitives import rectangle
    from growcli.rim import free_run, frill_waves

    V, F = rectangle(4.0, 0.4, 0.02)
    s = (V[:, 1] + 0.2) / 0.4  # 0 on the attached edge, 1 on the free one
    # 23 waves along the free edge on a lean of the whole frill (not a wave)
    V[:, 2] = s**2 * (0.05 * np.sin(2 * np.pi * 23 * (V[:, 0] + 2.0) / 4.0) + 0.3 * V[:, 0])
    free = s > 0.9  # the free edge and the top tenth of the short sides
    waves, rms, length = frill_waves(V, F, free)
    # the short sides' ends add ~1 % of arc length and carry the lean's ramp: within a wave of 23
    assert abs(waves - 23) <= 1
    assert rms == pytest.approx(0.05 / np.sqrt(2), rel=0.15)
    assert length > 1.5 * 4.0  # the 3-d length of the steep waves (slope up to 1.8)
    # the attached edge's waves are not the frill's: flat free edge, wavy attached one
    V[:, 2] = (1 - s) ** 2 * 0.05 * np.sin(2 * np.pi * 23 * (V[:, 0] + 2.0) / 4.0)
    assert frill_waves(V, F, free)[1] < 1e-3
    # the same frill hanging down a body's side (turned into the xz plane, waving along y): its height
    # is measured along the sheet's mean normal there, not along z
    V[:, 2] = s**2 * (0.05 * np.sin(2 * np.pi * 23 * (V[:, 0] + 2.0) / 4.0) + 0.3 * V[:, 0])
    hung = V[:, [0, 2, 1]] * [1.0, 1.0, -1.0]
    assert frill_waves(hung, F, free)[0] == waves
    assert frill_waves(hung, F, free)[1] == pytest.approx(rms, rel=1e-6)
    # a run that wraps past the loop's start is one run
    assert list(free_run(np.arange(6), np.array([1, 1, 0, 0, 1, 1], dtype=bool))) == [4, 5, 0, 1]
    assert len(free_run(np.arange(3), np.zeros(3, dtype=bool))) == 0


def test_covered_sees_a_fold_over_the_middle_and_not_the_sheet_itself():
    from growcli.rim import covered

    V, F = disc(1.0, 0.1)
    lid = V.copy()
    lid[:, 2] += 0.3  # a second sheet 0.3 above, over r < 0.5 only
    keep = np.hypot(V[:, 0], V[:, 1]) < 0.5
    Fl = F[keep[F].all(axis=1)] + len(V)
    W, G = np.vstack([V, lid]), np.vstack([F, Fl])
    P = np.array([[0.0, 0.0, 0.0], [0.2, 0.1, 0.0], [0.8, 0.0, 0.0]])
    up = np.array([0.0, 0.0, 1.0])
    # under the lid from above, not at r = 0.8; the own sheet (t = 0) never counts
    assert covered(W, G, P, up, 0.05).tolist() == [True, True, False]
    assert not covered(W, G, P, -up, 0.05).any()
    assert not covered(V, F, P, up, 0.05).any()
    # a hit nearer than the clearance is the point's own sheet
    assert not covered(W, G, P, up, 0.4).any()
