# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Unsteady line friction against an independent reference: the exact Laplace-domain line with
Zielke's frequency-dependent friction (hydraulic_axis.model.reference.line_chamber_step,
Bessel functions, inverted numerically), and the weighting fit against Zielke's W(tau)."""

import math

import numpy as np
import pytest
from scipy.integrate import trapezoid

from hydraulic_axis.model import load_preset, simulate, zielke
from hydraulic_axis.model.reference import line_chamber_step

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

RIG = load_preset('lab_rig')
STEP = 100e5      # supply step at the valve port [Pa]
T_OPEN = 0.01
# lab_rig's line A (2 m x 8 mm, hose c = 780 m/s, ISO VG 46) with the port held at the supply:
# an ideal valve with the largest edge (its orifice drop is 0.05 % of the step), piston
# locked, chamber A at its dead volume; the chamber pressure rings at c/4L ~ 92 Hz
RINGING = RIG.replace(supply__mode='constant', supply__pressure=STEP, valve__model='ideal',
                      valve__dead_time_on=0.0, valve__travel_time_on=0.0,
                      valve__dead_time_off=0.0, valve__travel_time_off=0.0,
                      valve__cv_pa=1e-5, valve__transition_pressure=1e3, valve__overlap_pa=0.0,
                      friction__coulomb=1e5, friction__stribeck=1e5, sensor__model='none')


def ringing(x, t):
    """(frequency [Hz], logarithmic decrement [-]) of x(t) ringing about 0: the frequency from
    12 half periods between interpolated zero crossings, the decrement from the areas of the
    half-period lobes, ln(A_i / A_i+2) averaged over 10 periods' worth (both robust to the
    square-wave shape of a line's ringing)."""
    i = np.nonzero(np.diff(np.sign(x)) != 0)[0]
    crossings = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    lobes = np.array([trapezoid(np.abs(x[a + 1:b + 1]), t[a + 1:b + 1])
                      for a, b in zip(i[:-1], i[1:])])
    return 0.5 / np.mean(np.diff(crossings[:13])), float(np.mean(np.log(lobes[:10] / lobes[2:12])))


def model_and_reference(friction, time_step):
    params = RINGING.replace(line__friction=friction, line__time_step=time_step)
    dt = time_step
    trace = simulate(params, lambda t: 1.0 if t >= T_OPEN else 0.0, 0.16, dt=dt)
    after = trace.t >= T_OPEN - 1e-12
    t = trace.t[after] - trace.t[after][0]
    grid = params.line_grid(dt)
    exact = 'steady' if friction == 'steady' else 'zielke'
    # the reference at the grid's wave speed (the grid's adjustment of c, <= 2 %, is a choice
    # documented in doc/model.md; here the friction is under test)
    ref = line_chamber_step(t, params.line.length_a, params.line.diameter_a,
                            params.fluid.density, params.fluid.viscosity, grid.speed[0],
                            params.cylinder.dead_volume_a, params.fluid.bulk_modulus, exact)
    return ringing(trace.p_a[after] / STEP - 1.0, t), ringing(ref - 1.0, t)


def test_reference_inversion_is_exact_for_a_lossless_line():
    # steady friction with ~0 viscosity: the closed end doubles the step and rings as a
    # square wave at c/4L; quarter-period plateaus at 0 and 2
    t = np.arange(0, 0.05, 1e-6)
    p = line_chamber_step(t, 2.0, 0.008, 850.0, 1e-9, 1000.0, 1e-12, 1.8e9, 'steady')
    quarter = 2.0 / 1000.0
    for lo, hi, level in ((0.2, 0.8, 0.0), (1.2, 1.8, 2.0), (2.2, 2.8, 2.0), (3.2, 3.8, 0.0)):
        sel = (t > lo * quarter) & (t < hi * quarter)
        assert np.max(np.abs(p[sel] - level)) < 0.02


def test_laplace_weighting_is_the_series_of_bessel_zeros():
    from scipy import special
    rates = special.jn_zeros(2, 40000) ** 2
    for sigma in (1.0, 100.0, 5.0 + 300.0j):
        series = np.sum(1.0 / (sigma + rates))
        assert zielke.laplace_weighting(sigma) == pytest.approx(series, abs=1e-5)
    # and its small-tau branch: W ~ 0.282/sqrt(tau) <-> W^ ~ 0.5/sqrt(sigma) for large sigma
    assert zielke.laplace_weighting(1e8).real * math.sqrt(1e8) == pytest.approx(0.5, rel=1e-3)


@pytest.mark.parametrize('dtau', [2.875e-4, 2.875e-5, 1e-3])
def test_fitted_weighting_matches_zielke_in_the_grid_band(dtau):
    decay, weights = zielke.fitted_weights(dtau)
    assert 3 <= len(decay) <= 12
    # against sigma W^ half a step ahead (the kernel's explicit friction, zielke._target):
    # 5.5-5.9 % at the band's top, 1.3 % at a third of it (0.5 % against the unshifted target
    # before, which left the friction half a step late)
    assert zielke.fit_error(decay, weights, dtau) < 0.06
    t_decay, t_weights = zielke.trikha_weights(dtau)
    assert zielke.fit_error(t_decay, t_weights, dtau) > 0.2


def test_unsteady_friction_rings_as_the_exact_zielke_line():
    # the issue-19 criterion on a 10 us grid (256 reaches): decrement within 3 %, frequency
    # within 0.3 % of the exact line (measured: +0.46 % and -0.01 %)
    (f, d), (f_ref, d_ref) = model_and_reference('unsteady', 1e-5)
    assert f == pytest.approx(f_ref, rel=3e-3)
    assert d == pytest.approx(d_ref, rel=0.03)
    assert 0.3 < d_ref < 0.45          # Zielke damps three times as much as steady friction


def test_unsteady_friction_on_the_lab_rig_grid():
    # the issue-19 criterion on lab_rig's own 100 us grid (25 reaches): measured frequency
    # -0.07 %, decrement +2.1 % (+3.8 % with the friction half a step late, zielke._target;
    # 0.2 % of it is the port orifice, which scales as 1/c_v^2)
    (f, d), (f_ref, d_ref) = model_and_reference('unsteady', 1e-4)
    assert f == pytest.approx(f_ref, rel=3e-3)
    assert d == pytest.approx(d_ref, rel=0.03)


def test_trikha_overdamps_the_ringing():
    # kept as line.friction: trikha; its measured error (doc/model.md)
    (f, d), (f_ref, d_ref) = model_and_reference('trikha', 1e-5)
    assert 0.15 < d / d_ref - 1.0 < 0.30
    assert -0.01 < f / f_ref - 1.0 < -0.004


def test_fitted_weights_from_the_disk_cache_equal_the_fit(tmp_path, monkeypatch):
    """The fit is kept on disk (a plant start then needs no scipy); read back bit for bit, and
    a damaged file only costs fitting again."""
    from hydraulic_axis.model import zielke

    monkeypatch.setenv('HYDRAULIC_AXIS_CACHE_DIR', str(tmp_path))
    dtau = 2.34567e-4
    fresh = zielke._fit(dtau)
    zielke.fitted_weights.cache_clear()
    try:
        assert zielke.fitted_weights(dtau) == fresh
        stored = tmp_path / 'zielke_weights.json'
        assert f'{zielke.FIT_VERSION} {dtau!r}' in stored.read_text()
        zielke.fitted_weights.cache_clear()
        assert zielke.fitted_weights(dtau) == fresh          # read from the file
        stored.write_text('{"damaged')
        zielke.fitted_weights.cache_clear()
        assert zielke.fitted_weights(dtau) == fresh          # fitted again, file rewritten
        assert f'{zielke.FIT_VERSION} {dtau!r}' in stored.read_text()
    finally:
        zielke.fitted_weights.cache_clear()
