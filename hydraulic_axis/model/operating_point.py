# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Valve coefficients derived from the paper's reported operating point (PAPER.md, 2 and 4).

The paper reports, during the extension at constant speed with p_S = 210 bar: Q_A = 15.9 l/min
into A, Q_B = 9.9 l/min out of B, p_B = 6.5 bar (and p_A = 4 bar, which the force balance with
the printed friction cannot give). This module recomputes c_v1 (P->A) and c_v4 (B->T) from those
numbers so that the preset cannot drift from its derivation (a test compares them).
"""

import math
from typing import NamedTuple

LPM = 1e-3 / 60.0   # 1 l/min in m^3/s
BAR = 1e5           # 1 bar in Pa

PAPER_Q_A_LPM = 15.9
PAPER_Q_B_LPM = 9.9
PAPER_P_B_BAR = 6.5
PAPER_P_A_BAR = 4.0


class OperatingPoint(NamedTuple):
    """Steady extension implied by the paper's numbers (SI units)."""

    velocity: float   # v = Q_A / A_p [m/s]
    q_a: float        # [m^3/s]
    q_b: float        # alpha * A_p * v [m^3/s] (continuity; the paper's 9.9 l/min rounded)
    friction: float   # F_f(v), equation (11) [N]
    p_a: float        # force balance (10) [Pa]
    p_b: float        # [Pa]
    cv_pa: float      # c_v1 = Q_A / sqrt(p_S - p_A) [m^3/(s*sqrt(Pa))]
    cv_bt: float      # c_v4 = Q_B / sqrt(p_B - p_T) [m^3/(s*sqrt(Pa))]


def stribeck(v, viscous, coulomb, stribeck_force, stribeck_velocity):
    """Sliding friction F_f(v) of equation (11) for v != 0 [N]."""
    return viscous * v + math.copysign(
        coulomb + stribeck_force * math.exp(-abs(v) / stribeck_velocity), v)


def derive(p_s=210e5, area=1.25e-3, alpha=0.625, viscous=220.0, coulomb=200.0,
           stribeck_force=600.0, stribeck_velocity=0.015, f_ext=0.0,
           q_a=PAPER_Q_A_LPM * LPM, p_b=PAPER_P_B_BAR * BAR) -> OperatingPoint:
    """c_v1 and c_v4 that make the model's steady extension pass q_a [m^3/s] at p_b [Pa].

    Without leakage, continuity fixes v = q_a/A_p and the outflow alpha*A_p*v; the force
    balance (10) at that speed fixes p_A = (F_f(v) + F_ext + alpha*A_p*p_B)/A_p.
    """
    v = q_a / area
    q_b = alpha * area * v
    friction = stribeck(v, viscous, coulomb, stribeck_force, stribeck_velocity)
    p_a = (friction + f_ext + alpha * area * p_b) / area
    return OperatingPoint(v, q_a, q_b, friction, p_a, p_b,
                          q_a / math.sqrt(p_s - p_a), q_b / math.sqrt(p_b))
