# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Zielke's frequency-dependent laminar friction and its recursive approximations.

Zielke (1968): the wall shear of laminar flow in a pipe of radius R after an arbitrary flow
history is the steady term plus a convolution of the flow's rate of change with a weighting
function W(tau), tau = nu t / R^2. In the momentum equation per unit length:

    dp/dx = -(rho/A) dQ/dt - R' Q - (R'/2) * integral W(tau(t - u)) dQ/du du,
    R' = 128 mu / (pi d^4) = 8 mu / (pi R^4).

W is the series sum_i exp(-j_i^2 tau) over the zeros j_i of the Bessel function J_2; its Laplace
transform in the dimensionless s = sigma (sigma = s R^2/nu) has the closed form

    W^(sigma) = (I_0(sqrt sigma) / I_2(sqrt sigma) - 1) / 4 - 2 / sigma,

which is the same statement as the exact series impedance of the laminar pipe,
Z(s) = (rho s / A) I_0 / I_2 = rho s / A + R' (1 + sigma W^(sigma) / 2).

The kernel keeps W as a sum of exponentials, each integral updated recursively per line
step: y_k <- e_k y_k + w_k dQ, friction term (R'/2 dx) sum_k y_k.

- :func:`fitted_weights` (``line.friction: unsteady``): N_FIT exponentials with decay rates
  geometric from j_1^2 = 26.37 (W's slowest term, exact) to 3/dtau, their weights w_k fitted
  (non-negative least squares, relative error) so that the discrete recursion's transfer
  function sum_k w_k (1 - z^-1)/(1 - e_k z^-1), z = exp(i omega dtau), matches the exact
  sigma W^(i omega) z^(1/2) for omega up to 0.1 pi/dtau (a twentieth of the line grid's
  Nyquist frequency; the grid's waves are not resolved much beyond it). The factor z^(1/2):
  the kernel applies the integrals of time level n over the whole step n -> n + 1 (explicit),
  so they stand for the friction at n + 1/2; without it the friction lags half a line step,
  which on lab_rig's 100 us grid made the ringing's logarithmic decrement +3.8 % too high
  instead of +2.1 % (doc/model.md). Largest relative error of the fit in that band: about 1 %
  (:func:`fit_error`; Trikha: 15 ... 41 %).
- :func:`trikha_weights` (``line.friction: trikha``): Trikha's (1975) three exponentials,
  m = (40, 8.1, 1), n = (8000, 200, 26.4), weights m_k exp(-n_k dtau/2). Its error against
  exact Zielke friction on the lab_rig line (doc/model.md): logarithmic decrement of the
  chamber pressure ringing ~20 % too high.
"""

import functools
import math

import numpy as np

# scipy is imported where it is used: the plant's start-up (params.to_array) needs it only for
# unsteady line friction, and then once per grid (the fit is cached in memory and on disk)

TRIKHA_M = (40.0, 8.1, 1.0)
TRIKHA_N = (8000.0, 200.0, 26.4)
J2_FIRST = 26.374397     # first zero of J_2, squared: W's slowest decay rate
N_FIT = 10               # exponentials of the fit (those with weight 0 are dropped)
FIT_BAND = 0.1           # fitted band: omega <= FIT_BAND * pi / dtau
FIT_TOP = 3.0            # fastest decay rate FIT_TOP / dtau


def weighting(tau):
    """Zielke's W(tau) [-] (his two-branch formula, as published)."""
    tau = np.asarray(tau, dtype=float)
    small = np.array([0.282095, -1.25, 1.057855, 0.9375, 0.396696, -0.351563])
    rates = np.array([26.3744, 70.8493, 135.0198, 218.9216, 322.5544])
    t = np.maximum(tau, 1e-300)
    short = sum(m * t ** ((j - 1) / 2.0) for j, m in enumerate(small))
    long = sum(np.exp(-n * t) for n in rates)
    return np.where(tau <= 0.02, short, long)


def laplace_weighting(sigma):
    """Exact Laplace transform of W at the dimensionless complex frequency sigma."""
    from scipy import special
    sigma = np.asarray(sigma, dtype=complex)
    r = np.sqrt(sigma)
    return 0.25 * (special.ive(0, r) / special.ive(2, r) - 1.0) - 2.0 / sigma


def _design(rates, dtau, omega):
    z = np.exp(1j * omega * dtau)
    e = np.exp(-np.asarray(rates) * dtau)
    return (1.0 - 1.0 / z)[:, None] / (1.0 - e[None, :] / z[:, None])


def _band(dtau):
    top = FIT_BAND * math.pi / dtau
    return np.logspace(-1.0, math.log10(max(top, 1.0)), 400)


@functools.lru_cache(maxsize=64)
def fitted_weights(dtau):
    """(decay factors e_k, weights w_k) of the fitted weighting for a line step of
    dimensionless length dtau = nu dt_line / R^2 (see the module docstring).

    The fit needs scipy (Bessel functions, NNLS), whose import costs a plant's start-up about
    0.45 s; its results are kept on disk (:func:`_disk_cache`), so a plant imports scipy only
    the first time a grid is seen (``colcon build`` / ``setup.py install`` fill it for the
    presets: :mod:`hydraulic_axis.model.warm`).
    """
    cache = _disk_cache()
    key = f'{FIT_VERSION} {dtau!r}'
    if key in cache:
        decay, weights = cache[key]
        return tuple(decay), tuple(weights)
    result = _fit(dtau)
    _disk_store(key, result)
    return result


FIT_VERSION = f'zielke-fit {N_FIT} {FIT_BAND!r} {FIT_TOP!r} {J2_FIRST!r} 2'


def _cache_path():
    from hydraulic_axis.paths import cache_dir

    base = cache_dir()
    return None if base is None else base / 'zielke_weights.json'


def _disk_cache() -> dict:
    """The fits kept on disk (key -> [decay factors, weights]); {} when there are none."""
    import json

    path = _cache_path()
    try:
        data = json.loads(path.read_text()) if path is not None else {}
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _disk_store(key, result):
    """Add one fit to the file (written whole, then renamed); a failure costs the saving."""
    import json
    import os
    import tempfile

    path = _cache_path()
    if path is None:
        return
    data = _disk_cache()
    data[key] = [list(result[0]), list(result[1])]
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix='.zielke-')
        with os.fdopen(fd, 'w') as f:
            json.dump(data, f)
        os.replace(tmp, path)
    except OSError:
        pass


def _fit(dtau):
    from scipy import optimize
    top = max(FIT_TOP / dtau, 100.0 * J2_FIRST)
    rates = J2_FIRST * (top / J2_FIRST) ** (np.arange(N_FIT) / (N_FIT - 1.0))
    omega = _band(dtau)
    exact = _target(omega, dtau)
    a = _design(rates, dtau, omega) / np.abs(exact)[:, None]
    b = exact / np.abs(exact)
    w, _ = optimize.nnls(np.vstack([a.real, a.imag]), np.concatenate([b.real, b.imag]))
    keep = w > 0.0
    return tuple(np.exp(-rates[keep] * dtau)), tuple(w[keep])


def _target(omega, dtau):
    """The recursion's target: sigma W^(i omega), half a step ahead (the kernel applies the
    integrals of level n over the step n -> n + 1)."""
    return 1j * omega * laplace_weighting(1j * omega) * np.exp(0.5j * omega * dtau)


def trikha_weights(dtau):
    """(decay factors, weights) of Trikha's three exponentials for a step dtau."""
    return (tuple(math.exp(-n * dtau) for n in TRIKHA_N),
            tuple(m * math.exp(-0.5 * n * dtau) for m, n in zip(TRIKHA_M, TRIKHA_N)))


def fit_error(decay, weights, dtau):
    """Largest relative error of the recursion's transfer function against the exact
    sigma W^(i omega) z^(1/2) over the fitted band of dtau (see :func:`_target`)."""
    omega = _band(dtau)
    rates = -np.log(np.asarray(decay)) / dtau
    exact = _target(omega, dtau)
    got = _design(rates, dtau, omega) @ np.asarray(weights)
    return float(np.max(np.abs(got - exact) / np.abs(exact)))
