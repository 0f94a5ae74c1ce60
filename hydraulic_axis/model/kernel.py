# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Compiled right-hand side and fixed-step integrator of the valve + lines + cylinder model.

Equations (1)-(11) of Gregov & Siminiati (2010) in SI units, gauge pressures, tank at 0 Pa,
extended by transmission lines between the valve ports and the chambers, land overlaps of the
four valve edges and mass-conserving cavitation.

Why numba: one 1 ms plant step needs a few dozen RK4 substeps and, with transmission lines,
some ten line time steps over a few dozen line nodes. Pure Python spends microseconds on one
evaluation of the right-hand side, so one step would cost milliseconds; numpy vectorisation
does not help a 7-state ODE. ``numba.njit(cache=True)`` compiles the scalar code to machine
code once (the cache in ``__pycache__`` makes later starts cheap).

All compiled code lives in this one file on purpose: numba's on-disk cache is invalidated by
the modification time of the file that defines a function, not by the files of functions it
calls, so splitting the kernel over modules would let a stale cache survive an edit.

Speed: the right-hand side (``derivatives``), ``_chamber_fix`` and the helpers they call are
inlined by numba (``inline='always'``), which halves a substep's cost (calls that pass arrays
cost tens of ns each); it is kept to those, with the four RK4 stages in one loop around one
``derivatives`` call, because every inlined site adds numba compile time (inlining all
helpers everywhere made a cold compile take 105 s instead of about 15 s). Plant.step makes
one compiled call, :func:`plant_step`, on one packed work array.

Spool: the kernel does not model the spool dynamics (``valve.py`` does); every step gets the
spool position y [-] at its start and end and interpolates linearly in between.

Lines (``line.model``):
  lumped (0)        the line is a volume added to its chamber (the paper's model; its volume
                    pi/4 d^2 L counts with the compressibility E'/B_line of the line oil).
  transmission (1)  method of characteristics on a fixed grid (Courant number 1): the line of
                    length L is N reaches dx = c*dt_l plus a half reach dx/2 whose oil is
                    lumped into the chamber (this keeps the chamber node soft enough for the
                    substeps), with c adjusted so that (N + 1/2) dx = L; the chamber-end node
                    is the chamber (its pressure, its void as the cavity at that end).
                    Friction: laminar R' = 128 mu/(pi d^4) per metre (the whole line's over
                    the N reaches), trapezoidal along each characteristic (exact in steady
                    flow); optional frequency-dependent friction after Zielke, his weighting
                    function as up to N_EXP_MAX exponentials (zielke.py: fitted to the grid,
                    or Trikha's three), updated recursively. The valve end couples the
                    characteristic p = C_M + B q to the orifice law of the two edges of that
                    port (safeguarded Newton on one scalar); the chamber end couples
                    p = C_P - B q to the chamber ODE, integrated with the mechanics by RK4
                    substeps inside each line step, C_P interpolated linearly over the line
                    step. Line cavitation: discrete vapour cavity model (a cavity volume at
                    every node where the pressure would fall below the cavitation pressure;
                    the node stays at that pressure until the cavity is refilled, and a
                    collapse is closed exactly, so the oil balance holds: line_oil).

Chamber cavitation is mass-conserving: at the floor the chamber pressure stays at the
cavitation pressure and a void volume takes the missing oil; the pressure rises again only
after the inflow has refilled the void.

State vector ``s`` (float64[N_STATE]):
    x [m] piston position (0 retracted .. stroke), v [m/s], p_a, p_b [Pa] chamber pressures,
    p_s [Pa] supply pressure (pump mode), void_a, void_b [m^3] chamber void volumes, spool [-]
    position at the end of the last step, stuck (1.0: piston at rest, held by static friction
    or an end stop), direction (+1/-1: sign of the sliding friction while sliding), C_P of
    lines A and B at the chamber end [Pa] (transmission), the transducer readings of A and B
    [Pa] and their rates [Pa/s] (second order; 0 otherwise). The oil balance
    (plant.OilBalance) [m^3]: QIN_A/B oil into the chambers through their ports (integrated
    with the substeps, after void_b), PORT_A/B oil into the lines at the valve ports, LOIL_A/B
    the lines' oil and LCAV_A/B their cavities (line_oil), COUPLE_A/B the chamber-line
    coupling's quadrature difference left after _chamber_take (rounding); LINE_PMIN the
    lowest node pressure of the last step; SUP_DRAW the oil drawn from the supply through the
    P edges (P->A, P->B; the tandem centre's P->T flow is the supply's, see axes_step).

Transducers (``sensor.*``): a linear low-pass per pressure, integrated exactly (ramp-invariant
update: the input taken linear between the ends of each RK4 substep, or, for valve-end sensors
on transmission lines, of each line step, whose valve-port pressures it reads), so the sensed
pressure is that of the continuous model whatever the plant's output step.

Line state ``ln`` (float64[2, N_LFIELD, nodes]): per line (A, B) and node 0 (valve port) ..
N (chamber end): pressure, flow on the valve side and on the chamber side of the node (equal
unless a vapour cavity sits at the node), cavity volume, the sum of the unsteady-friction
integrals and the N_EXP_MAX integrals.

Parameter vector ``p`` (float64[N_PARAM]): built by ``params.Params.to_array``; indices below.
"""

import math

import numpy as np

from hydraulic_axis.model.jit import njit

# state indices
(X, V, PA, PB, PSUP, VOID_A, VOID_B, QIN_A, QIN_B, SPOOL, STUCK, DIRECTION, CEND_A, CEND_B,
 SEN_A, SEN_A_RATE, SEN_B, SEN_B_RATE, PORT_A, PORT_B, LOIL_A, LOIL_B, LCAV_A, LCAV_B,
 COUPLE_A, COUPLE_B, LINE_PMIN, SUP_DRAW) = range(28)
N_STATE = 28
N_ODE = 9

# parameter indices
(MODE, P_SUPPLY, P_RELIEF, RELIEF_OVERRIDE, Q_PUMP, V_SUPPLY,
 CV_PA, CV_AT, CV_PB, CV_BT, P_TRANSITION, OV_PA, OV_AT, OV_PB, OV_BT,
 AREA, ALPHA, STROKE, V_A0, V_B0,
 BULK, P_CAV, C_LI, C_LEA, C_LEB,
 SIGMA, F_C, F_S, C_S, MASS, F_EXT, AIR,
 LINE_MODEL, LINE_STEPS, P_TANK, CV_PT, PT_CLOSE, R_TANK, ACC_V, ACC_P) = range(40)
LINE0 = 40
# per line j (0: A, 1: B), at LINE0 + j * LINE_STRIDE + field
# (L_NEXP exponentials of the unsteady-friction weighting: decay factors at L_EXP + i, weights
# at L_EXP + N_EXP_MAX + i)
N_EXP_MAX = 12
(L_NSEG, L_BP, L_BM, L_RU, L_NEXP, L_EXP) = range(6)
LINE_STRIDE = L_EXP + 2 * N_EXP_MAX
SENSOR0 = LINE0 + 2 * LINE_STRIDE
# transducers: model (0 none, 1 first, 2 second order), location (0 cylinder, 1 valve), the
# substep h [s], and (Phi 2x2 row-major, D 2) of the exact update over a substep / line step
SEN_MODEL, SEN_LOCATION, SEN_H = SENSOR0, SENSOR0 + 1, SENSOR0 + 2
SEN_SUB = SENSOR0 + 3
SEN_LINE = SENSOR0 + 9
N_PARAM = SENSOR0 + 15
SEN_SNAP = 1e-6    # [Pa], [Pa/s]: a reading this close to rest is at rest (no ulp creep)
P_ATM = 1.0e5      # absolute pressure of gauge 0 [Pa]
KAPPA = 1.4        # polytropic exponent of entrained air (adiabatic)

# line fields: pressure, flows on the valve and the chamber side, cavity volume, the sum of
# the unsteady-friction integrals and the N_EXP_MAX integrals (LY + i)
LP, LQU, LQD, LVC, LYS, LY = range(6)
N_LFIELD = LY + N_EXP_MAX

# output indices of ``outputs``
OUT_QA, OUT_QB, OUT_PS, OUT_FORCE, OUT_END, OUT_PVA, OUT_PVB = range(7)
N_OUT = 7

# fields of one plant sample (plant.Sample's order), filled by sample_row
(R_T, R_U, R_SPOOL, R_X, R_V, R_PA, R_PB, R_QA, R_QB, R_PS, R_FORCE, R_END, R_PVA, R_PVB,
 R_VOID_A, R_VOID_B, R_SEN_A, R_SEN_B) = range(18)
N_ROW = 18

# packed work array of plant.Plant: state, parameters, outputs, sample row, dt [s], substeps
W_S = 0
W_P = W_S + N_STATE
W_OUT = W_P + N_PARAM
W_ROW = W_OUT + N_OUT
W_DT = W_ROW + N_ROW
W_N = W_DT + 1
N_WORK = W_N + 1

# state of the shared supply of axes_step: pressure [Pa]; the oil [m^3] pumped, passed by the
# relief valve, passed by the tandem centres and drawn through the axes' P edges
SU_P, SU_PUMPED, SU_RELIEVED, SU_CENTRE, SU_DRAWN = range(5)
N_SU = 5

# context of one step (spool interpolation, chamber-end characteristics over the line step)
CX_Y0, CX_Y1, CX_DT, CX_CA0, CX_CA1, CX_CB0, CX_CB1, CX_T0, CX_DTL = range(9)
N_CTX = 9


@njit(cache=True)
def orifice(dp, p_tr):
    """Regularised square-root law: sign(dp)*sqrt(|dp|) [sqrt(Pa)], C1 laminar blend below p_tr."""
    a = abs(dp)
    if a >= p_tr:
        r = math.sqrt(a)
        return r if dp > 0.0 else -r
    z = dp / p_tr
    return dp / math.sqrt(p_tr) * (1.25 - 0.25 * z * z)


@njit(cache=True)
def orifice_slope(dp, p_tr):
    """d orifice / d dp [1/sqrt(Pa)]."""
    a = abs(dp)
    if a >= p_tr:
        return 0.5 / math.sqrt(a)
    z = dp / p_tr
    return (1.25 - 0.75 * z * z) / math.sqrt(p_tr)


@njit(cache=True, inline='always')
def drain(dp, g, p):
    """Flow [m^3/s] and its slope d q / d dp [m^3/(s*Pa)] of a path to tank: an edge of
    coefficient g (orifice law) in series with the return line's flow-dependent part,
    p_T(q) = valve.tank_pressure + valve.tank_resistance * q (dp: port pressure minus
    valve.tank_pressure). With no resistance (the presets) the orifice law itself, inline;
    else :func:`_drain_series`."""
    if p[R_TANK] == 0.0:
        p_tr = p[P_TRANSITION]
        return g * orifice(dp, p_tr), g * orifice_slope(dp, p_tr)
    return _drain_series(dp, g, p)


@njit(cache=True, inline='always')
def drain_flow(dp, g, p):
    """The flow of :func:`drain` alone [m^3/s] (no slope computed without resistance)."""
    if p[R_TANK] == 0.0:
        return g * orifice(dp, p[P_TRANSITION])
    return _drain_series(dp, g, p)[0]


@njit(cache=True)
def _drain_series(dp, g, p):
    """:func:`drain` with a resistance R > 0: the orifice drop d solves d + R g f(d) = dp
    (strictly increasing in d; Newton from the turbulent closed form, bisection as the
    safeguard)."""
    p_tr = p[P_TRANSITION]
    r = p[R_TANK]
    if g == 0.0:
        return 0.0, 0.0
    if dp == 0.0:
        gs = g * orifice_slope(0.0, p_tr)
        return 0.0, gs / (1.0 + r * gs)
    a = abs(dp)
    rg = r * g
    q = 2.0 * a * g / (rg + math.sqrt(rg * rg + 4.0 * a))     # turbulent: (q/g)^2 + R q = a
    lo = min(0.0, dp)
    hi = max(0.0, dp)
    d = dp - r * q if dp >= 0.0 else dp + r * q
    for _ in range(60):
        d = min(max(d, lo), hi)
        fd = orifice(d, p_tr)
        h = d + r * g * fd - dp
        if h > 0.0:
            hi = d
        else:
            lo = d
        slope = 1.0 + r * g * orifice_slope(d, p_tr)
        step = h / slope
        if abs(step) < 1e-6 + 1e-12 * abs(dp):
            d -= step
            break
        dn = d - step
        d = dn if lo < dn < hi else 0.5 * (lo + hi)
        if hi - lo < 1e-6:
            break
    gs = g * orifice_slope(d, p_tr)
    return g * orifice(d, p_tr), gs / (1.0 + r * gs)


@njit(cache=True)
def opening(y, overlap):
    """Opening [-] (0..1 of full) of an edge that opens for y > 0, with land overlap [-].

    overlap > 0: the edge stays shut until y exceeds it; < 0 (underlap): open already at
    y = overlap; the opening is linear and reaches 1 at y = 1.
    """
    a = (y - overlap) / (1.0 - overlap)
    if a <= 0.0:
        return 0.0
    return a if a < 1.0 else 1.0


@njit(cache=True, inline='always')
def bulk_modulus(p_gauge, p):
    """Effective bulk modulus [Pa]: E' of the oil, lowered by entrained air when AIR > 0.

    Air volume fraction eps at atmospheric pressure, compressed polytropically:
    r = eps/(1-eps)*(p_atm/p_abs)**(1/kappa), E_eff = E'(1 + r)/(1 + r*E'/(kappa*p_abs)).
    """
    e = p[BULK]
    eps = p[AIR]
    if eps <= 0.0:
        return e
    p_abs = max(p_gauge + P_ATM, 1e3)
    r = eps / (1.0 - eps) * (P_ATM / p_abs) ** (1.0 / KAPPA)
    return e * (1.0 + r) / (1.0 + r * e / (KAPPA * p_abs))


@njit(cache=True, inline='always')
def supply_gain(p_s, p):
    """dp_S/dV of the supply node [Pa/m^3]: its oil volume (E') and a gas-charged accumulator
    (supply.accumulator_volume V_0 at precharge p_0, polytropic KAPPA: it holds oil only
    above p_0, dV_oil/dp = V_0/KAPPA * p0_abs^(1/KAPPA) * p_abs^(-1/KAPPA - 1))."""
    v0 = p[ACC_V]
    if v0 > 0.0 and p_s > p[ACC_P]:
        pa = p_s + P_ATM
        c = v0 / KAPPA * ((p[ACC_P] + P_ATM) / pa) ** (1.0 / KAPPA) / pa
        return 1.0 / (p[V_SUPPLY] / bulk_modulus(p_s, p) + c)
    return bulk_modulus(p_s, p) / p[V_SUPPLY]


@njit(cache=True)
def relief_flow(p_s, p):
    """Flow through the relief valve [m^3/s]: linear above cracking, C1 knee of 10 % override."""
    g = p[Q_PUMP] / p[RELIEF_OVERRIDE]
    w = 0.1 * p[RELIEF_OVERRIDE]
    d = p_s - p[P_RELIEF]
    if d <= 0.0:
        return 0.0
    if d < w:
        return g * d * d / (2.0 * w)
    return g * (d - 0.5 * w)


@njit(cache=True)
def relief_slope(p_s, p):
    g = p[Q_PUMP] / p[RELIEF_OVERRIDE]
    w = 0.1 * p[RELIEF_OVERRIDE]
    d = p_s - p[P_RELIEF]
    if d <= 0.0:
        return 0.0
    return g * d / w if d < w else g


@njit(cache=True)
def edge_gains(spool, p):
    """Edge conductances (P->A, A->T, P->B, B->T) [m^3/(s*sqrt(Pa))] at spool position y."""
    return (p[CV_PA] * opening(spool, p[OV_PA]), p[CV_AT] * opening(-spool, p[OV_AT]),
            p[CV_PB] * opening(-spool, p[OV_PB]), p[CV_BT] * opening(spool, p[OV_BT]))


@njit(cache=True)
def valve_flows(spool, p_sup, p_a, p_b, p):
    """Edge flows (q1 P->A, q2 A->T, q3 P->B, q4 B->T) [m^3/s], equations (2)-(3).

    p_a, p_b are the pressures at the valve ports.
    """
    p_tr = p[P_TRANSITION]
    p_t = p[P_TANK]
    g1, g2, g3, g4 = edge_gains(spool, p)
    q1 = g1 * orifice(p_sup - p_a, p_tr) if g1 > 0.0 else 0.0
    q3 = g3 * orifice(p_sup - p_b, p_tr) if g3 > 0.0 else 0.0
    if p[R_TANK] == 0.0:   # drain_flow of both edges, R tested once (per edge: a slower step)
        q2 = g2 * orifice(p_a - p_t, p_tr) if g2 > 0.0 else 0.0
        q4 = g4 * orifice(p_b - p_t, p_tr) if g4 > 0.0 else 0.0
    else:
        q2 = _drain_series(p_a - p_t, g2, p)[0] if g2 > 0.0 else 0.0
        q4 = _drain_series(p_b - p_t, g4, p)[0] if g4 > 0.0 else 0.0
    return q1, q2, q3, q4


@njit(cache=True)
def centre_flow(spool, p_sup, p):
    """Flow P->T through a tandem centre [m^3/s]: valve.cv_pt times an opening that falls
    linearly from 1 at the centre to 0 at |y| = valve.pt_closing."""
    g = p[CV_PT]
    if g == 0.0:
        return 0.0
    a = 1.0 - abs(spool) / p[PT_CLOSE]
    if a <= 0.0:
        return 0.0
    return drain_flow(p_sup - p[P_TANK], g * a, p)


@njit(cache=True)
def centre_slope(spool, p_sup, p):
    """d centre_flow / d p_sup [m^3/(s*Pa)]."""
    g = p[CV_PT]
    if g == 0.0:
        return 0.0
    a = 1.0 - abs(spool) / p[PT_CLOSE]
    if a <= 0.0:
        return 0.0
    return drain(p_sup - p[P_TANK], g * a, p)[1]


@njit(cache=True)
def port_solve(c, bp, p_sup, g_in, g_out, p_tr, guess, p_t, p):
    """Port pressure p [Pa] with p = c + bp*q and q = g_in*f(p_sup - p) - g_out*f(p - p_t)
    (p_t: the tank port's back-pressure).

    g(p) = p - c - bp*q(p) is strictly increasing; its root lies in [min(c, p_t, p_sup),
    max(c, p_t, p_sup)]. Newton from ``guess`` (the port's pressure at the last line step),
    done when the Newton step is below 1e-4 Pa (+1e-12 relative); bisection of the bracket as
    the safeguard where a step would leave it.
    """
    if g_in == 0.0 and g_out == 0.0:
        return c
    lo = min(c, p_t, p_sup)
    hi = max(c, p_t, p_sup)
    x = min(max(guess, lo), hi)
    for _ in range(60):
        q = 0.0
        dq = 0.0
        if g_in > 0.0:
            q += g_in * orifice(p_sup - x, p_tr)
            dq += g_in * orifice_slope(p_sup - x, p_tr)
        if g_out > 0.0:
            qo, so = drain(x - p_t, g_out, p)
            q -= qo
            dq += so
        g = x - c - bp * q
        step = g / (1.0 + bp * dq)
        if abs(step) < 1e-4 + 1e-12 * abs(x):
            return x - step       # converged (also where the step is below x's resolution)
        if g > 0.0:
            hi = x
        else:
            lo = x
        xn = x - step
        if xn <= lo or xn >= hi:
            xn = 0.5 * (lo + hi)
        if hi - lo < 1e-4:
            return xn
        x = xn
    return x


@njit(cache=True)
def port_flow(p_port, p_sup, g_in, g_out, p_tr, p_t, p):
    """Net flow into the line at a valve port [m^3/s] and the inflow edge's part."""
    q_in = g_in * orifice(p_sup - p_port, p_tr) if g_in > 0.0 else 0.0
    q_out = drain_flow(p_port - p_t, g_out, p) if g_out > 0.0 else 0.0
    return q_in - q_out, q_in


@njit(cache=True, inline='always')
def hydraulic_force(p_a, p_b, p):
    """Net driving force without friction [N]: (p_a - alpha*p_b)*A_p - F_ext."""
    return p[AREA] * (p_a - p[ALPHA] * p_b) - p[F_EXT]


@njit(cache=True, inline='always')
def _liquid_pressure(p_ch, void, vol, p):
    """Chamber pressure [Pa] that the pair (p_ch, void) stands for, below the floor if the
    void exceeds what the pressure above the floor holds (RK4 stages mix both)."""
    if void == 0.0:
        return p_ch
    return p_ch - void * bulk_modulus(p[P_CAV], p) / vol


@njit(cache=True, inline='always')
def derivatives(x, v, pa_, pb_, p_s, void_a, void_b, tau, ctx, stuck, direction, p):
    """Time derivatives of (x, v, p_a, p_b, p_s, void_a, void_b) at step time tau [s], the
    flows into the chambers through their ports (line ends or valve ports) [m^3/s], whose
    integrals QIN_A, QIN_B the oil balance keeps, and the flow drawn from the supply through
    the P edges (lumped lines; 0 with transmission lines, whose ports draw it) [m^3/s].

    Cavitation: the oil deficit d = void - (p - p_cav)*V/E' has d' = -(net inflow) on both
    sides of the floor; above it the pressure moves, at it the void does.
    """
    area = p[AREA]
    alpha = p[ALPHA]
    x_c = min(max(x, 0.0), p[STROKE])
    vol_a = p[V_A0] + area * x_c
    vol_b = p[V_B0] + alpha * area * (p[STROKE] - x_c)
    p_cav = p[P_CAV]
    la = _liquid_pressure(pa_, void_a, vol_a, p)
    lb = _liquid_pressure(pb_, void_b, vol_b, p)
    p_a = la if la > p_cav else p_cav
    p_b = lb if lb > p_cav else p_cav
    p_sup = p[P_SUPPLY] if p[MODE] == 0.0 else p_s
    dps = 0.0
    q_sup = 0.0
    if p[LINE_MODEL] == 0.0:
        spool = ctx[CX_Y0] + (ctx[CX_Y1] - ctx[CX_Y0]) * (tau / ctx[CX_DT])
        q1, q2, q3, q4 = valve_flows(spool, p_sup, p_a, p_b, p)
        qin_a = q1 - q2
        qin_b = q3 - q4
        q_sup = q1 + q3
        if p[MODE] != 0.0:
            dps = supply_gain(p_s, p) * (p[Q_PUMP] - relief_flow(p_s, p) - q1 - q3
                                         - centre_flow(spool, p_s, p))
            if p_s <= p[P_CAV] and dps < 0.0:
                dps = 0.0
    else:
        f = (tau - ctx[CX_T0]) / ctx[CX_DTL]
        ca = ctx[CX_CA0] + (ctx[CX_CA1] - ctx[CX_CA0]) * f
        cb = ctx[CX_CB0] + (ctx[CX_CB1] - ctx[CX_CB0]) * f
        ja = LINE0
        jb = LINE0 + LINE_STRIDE
        qin_a = (ca - p_a) / p[ja + L_BP]
        qin_b = (cb - p_b) / p[jb + L_BP]
    if stuck != 0.0:
        vel = 0.0
        acc = 0.0
    else:
        vel = v
        r = abs(v) / p[C_S]
        stribeck = p[F_S] * math.exp(-r) if r < 40.0 else 0.0
        friction = p[SIGMA] * v + direction * (p[F_C] + stribeck)
        acc = (hydraulic_force(p_a, p_b, p) - friction) / p[MASS]
    q_li = p[C_LI] * (p_a - p_b)
    net_a = qin_a - area * vel - q_li - p[C_LEA] * p_a
    net_b = qin_b + alpha * area * vel + q_li - p[C_LEB] * p_b
    if la < p_cav or (la == p_cav and net_a < 0.0):
        dpa = 0.0
        dva = -net_a
    else:
        dpa = bulk_modulus(p_a, p) / vol_a * net_a
        dva = 0.0
    if lb < p_cav or (lb == p_cav and net_b < 0.0):
        dpb = 0.0
        dvb = -net_b
    else:
        dpb = bulk_modulus(p_b, p) / vol_b * net_b
        dvb = 0.0
    return vel, acc, dpa, dpb, dps, dva, dvb, qin_a, qin_b, q_sup


@njit(cache=True)
def rhs(y, tau, ctx, stuck, direction, p, dy):
    """:func:`derivatives` of the array y = (x, v, p_a, p_b, p_s, void_a, void_b) into dy
    (and the two port flows into dy[7], dy[8])."""
    d = derivatives(y[0], y[1], y[2], y[3], y[4], y[5], y[6], tau, ctx, stuck, direction, p)
    for i in range(N_ODE):
        dy[i] = d[i]


@njit(cache=True, inline='always')
def _chamber_fix(s, ip, iv, vol, p):
    """Normalise (pressure, void) to the oil they hold: void only at the floor."""
    p_cav = p[P_CAV]
    liquid = _liquid_pressure(s[ip], s[iv], vol, p)
    if liquid < p_cav:
        s[iv] = (p_cav - liquid) * vol / bulk_modulus(p_cav, p)
        s[ip] = p_cav
    else:
        s[iv] = 0.0
        s[ip] = liquid if abs(liquid) >= 1e-9 else 0.0   # no subnormal decay towards 0 Pa


@njit(cache=True)
def _rk4(s, t, h, ctx, p):
    """Classical RK4 over [t, t + h] [s] of the continuous states, mode frozen.

    The four stages run in one loop around one call of :func:`derivatives` (inlined once,
    which keeps numba's compile time down); the sums are formed in the textbook order.
    """
    y0, y1, y2, y3, y4, y5, y6 = s[0], s[1], s[2], s[3], s[4], s[5], s[6]
    stuck = s[STUCK]
    direction = s[DIRECTION]
    hh = 0.5 * h
    k0 = k1 = k2 = k3 = k4 = k5 = k6 = 0.0
    a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = a8 = a9 = 0.0
    for stage in range(4):
        if stage == 0:
            c, tau = 0.0, t
        elif stage == 3:
            c, tau = h, t + h
        else:
            c, tau = hh, t + hh
        k0, k1, k2, k3, k4, k5, k6, k7, k8, k9 = derivatives(
            y0 + c * k0, y1 + c * k1, y2 + c * k2, y3 + c * k3, y4 + c * k4, y5 + c * k5,
            y6 + c * k6, tau, ctx, stuck, direction, p)
        if stage == 0:
            a0, a1, a2, a3, a4, a5, a6 = k0, k1, k2, k3, k4, k5, k6
            a7, a8, a9 = k7, k8, k9
        elif stage == 3:
            a0, a1, a2, a3 = a0 + k0, a1 + k1, a2 + k2, a3 + k3
            a4, a5, a6 = a4 + k4, a5 + k5, a6 + k6
            a7, a8, a9 = a7 + k7, a8 + k8, a9 + k9
        else:
            a0, a1, a2, a3 = a0 + 2.0 * k0, a1 + 2.0 * k1, a2 + 2.0 * k2, a3 + 2.0 * k3
            a4, a5, a6 = a4 + 2.0 * k4, a5 + 2.0 * k5, a6 + 2.0 * k6
            a7, a8, a9 = a7 + 2.0 * k7, a8 + 2.0 * k8, a9 + 2.0 * k9
    h6 = h / 6.0
    s[QIN_A] += h6 * a7
    s[QIN_B] += h6 * a8
    s[SUP_DRAW] += h6 * a9
    s[0] = y0 + h6 * a0
    s[1] = y1 + h6 * a1
    s[2] = y2 + h6 * a2
    s[3] = y3 + h6 * a3
    s[4] = y4 + h6 * a4
    s[5] = y5 + h6 * a5
    s[6] = y6 + h6 * a6
    x_c = min(max(s[X], 0.0), p[STROKE])
    _chamber_fix(s, PA, VOID_A, p[V_A0] + p[AREA] * x_c, p)
    _chamber_fix(s, PB, VOID_B, p[V_B0] + p[ALPHA] * p[AREA] * (p[STROKE] - x_c), p)
    if p[MODE] == 0.0:
        s[PSUP] = p[P_SUPPLY]
    elif s[PSUP] < p[P_CAV]:
        s[PSUP] = p[P_CAV]
    if stuck != 0.0:
        s[V] = 0.0


@njit(cache=True)
def _settle(s, p):
    """Mode change at the end of a piece without locating it inside (used after a split)."""
    breakaway = p[F_C] + p[F_S]
    force = hydraulic_force(s[PA], s[PB], p)
    if s[STUCK] != 0.0:
        if force > breakaway and s[X] < p[STROKE]:
            s[STUCK] = 0.0
            s[DIRECTION] = 1.0
        elif force < -breakaway and s[X] > 0.0:
            s[STUCK] = 0.0
            s[DIRECTION] = -1.0
        return
    if s[X] <= 0.0:
        s[X] = 0.0
        s[V] = 0.0
        s[STUCK] = 1.0
    elif s[X] >= p[STROKE]:
        s[X] = p[STROKE]
        s[V] = 0.0
        s[STUCK] = 1.0
    elif s[V] * s[DIRECTION] <= 0.0:
        s[V] = 0.0
        if abs(force) <= breakaway:
            s[STUCK] = 1.0
        else:
            s[DIRECTION] = -s[DIRECTION]


@njit(cache=True)
def substep(s, t, h, ctx, p, save):
    """One RK4 substep over [t, t + h] [s] with the hybrid events located inside it.

    Breakaway (|F| crosses F_c0 + F_s0 while stuck), end-stop impact (x crosses 0 or the
    stroke) and velocity reversal (stick if |F| <= breakaway, else slide on reversed) are
    located by linear interpolation within the substep; the substep is then redone in two
    pieces, before and after the event, with the new mode.
    """
    for i in range(N_STATE):
        save[i] = s[i]
    _rk4(s, t, h, ctx, p)
    breakaway = p[F_C] + p[F_S]
    stroke = p[STROKE]
    theta = 2.0
    event = 0
    if save[STUCK] != 0.0:
        f1 = hydraulic_force(s[PA], s[PB], p)
        if f1 > breakaway and s[X] < stroke:
            event = 4
            target = breakaway
        elif f1 < -breakaway and s[X] > 0.0:
            event = 5
            target = -breakaway
        else:
            return
        f0 = hydraulic_force(save[PA], save[PB], p)
        theta = (target - f0) / (f1 - f0) if f1 != f0 else 1.0
    else:
        x0, v0, x1, v1 = save[X], save[V], s[X], s[V]
        if x1 <= 0.0 and x1 < x0:
            theta, event = x0 / (x0 - x1), 1
        elif x1 >= stroke and x1 > x0:
            theta, event = (stroke - x0) / (x1 - x0), 2
        if v1 * save[DIRECTION] <= 0.0:
            tv = v0 / (v0 - v1) if v0 != v1 else 0.0
            if tv < theta:
                theta, event = tv, 3
        if event == 0:
            return
    theta = min(max(theta, 0.0), 1.0)
    for i in range(N_STATE):
        s[i] = save[i]
    for piece in range(2):
        start = t if piece == 0 else t + theta * h
        length = theta * h if piece == 0 else (1.0 - theta) * h
        if length > 0.0:
            _rk4(s, start, length, ctx, p)
        if piece == 1:
            _settle(s, p)
        elif event == 1 or event == 2:
            s[X] = 0.0 if event == 1 else stroke
            s[V] = 0.0
            s[STUCK] = 1.0
        elif event == 3:
            s[V] = 0.0
            if abs(hydraulic_force(s[PA], s[PB], p)) <= breakaway:
                s[STUCK] = 1.0
            else:
                s[DIRECTION] = -s[DIRECTION]
        else:
            s[STUCK] = 0.0
            s[DIRECTION] = 1.0 if event == 4 else -1.0


@njit(cache=True)
def _line_end_c(ln, j, p):
    """C_P of line j arriving at its chamber-end node N, from node N-1 [Pa]."""
    b = LINE0 + j * LINE_STRIDE
    n = int(p[b + L_NSEG])
    i = n - 1
    f = 0.5 * p[b + L_RU] * (ln[j, LYS, i] + ln[j, LYS, n])
    return ln[j, LP, i] + p[b + L_BM] * ln[j, LQD, i] - f


@njit(cache=True)
def _line_interior(ln, j, p, dtl, new):
    """MOC update of the interior nodes 1..N-1 of line j into new[(LP, LQU, LQD, LVC), i].

    Also returns C_M arriving at the valve-end node 0 from node 1 (old values).

    Unsteady friction enters both characteristics of a reach with the mean of the two nodes'
    integrals, so that it moves no oil (see :func:`line_oil`). Cavities (discrete vapour
    cavity model, Wylie & Streeter; Bergant & Simpson with psi = 1): the cavity volume
    changes by dtl * (q_d - q_u) at the new time level; where it would fall to <= 0, the node
    pressure is set so that the flows close exactly what was left of the cavity
    (q_d - q_u = -V/dtl), so collapsing cavities neither create nor lose oil.
    """
    b = LINE0 + j * LINE_STRIDE
    n = int(p[b + L_NSEG])
    bp = p[b + L_BP]
    bm = p[b + L_BM]
    hr = 0.5 * p[b + L_RU]
    p_v = p[P_CAV]
    lp = ln[j, LP]
    lqu = ln[j, LQU]
    lqd = ln[j, LQD]
    lvc = ln[j, LVC]
    ys = ln[j, LYS]
    for i in range(1, n):
        cp = lp[i - 1] + bm * lqd[i - 1] - hr * (ys[i - 1] + ys[i])
        cm = lp[i + 1] - bm * lqu[i + 1] + hr * (ys[i] + ys[i + 1])
        vc = lvc[i]
        pp = 0.5 * (cp + cm)
        if vc > 0.0:
            pp -= 0.5 * bp * vc / dtl     # the liquid solution that closes the cavity
        if pp >= p_v:
            qu = (cp - pp) / bp
            qd = (pp - cm) / bp
            vcn = 0.0
        else:
            pp = p_v
            qu = (cp - p_v) / bp
            qd = (p_v - cm) / bp
            vcn = vc + dtl * (qd - qu)
        new[0, i] = pp
        new[1, i] = qu
        new[2, i] = qd
        new[3, i] = vcn
    c_m = lp[1] - bm * lqu[1] + hr * (ys[0] + ys[1])
    return c_m


@njit(cache=True)
def _port(ln, j, p, c_m, spool, p_sup, dtl, new):
    """Valve-end node 0 of line j at the new time level into new[:, 0]; returns
    (q_in, q_valve): the inflow edge's flow and the net flow through the valve port.

    A cavity at the port as at the interior nodes: it changes by dtl * (q_line - q_valve);
    a collapsing one is closed exactly by the port pressure (the orifice law solved with the
    characteristic shifted by -bp * V/dtl).
    """
    b = LINE0 + j * LINE_STRIDE
    bp = p[b + L_BP]
    p_v = p[P_CAV]
    p_tr = p[P_TRANSITION]
    g1, g2, g3, g4 = edge_gains(spool, p)
    g_in = g1 if j == 0 else g3
    g_out = g2 if j == 0 else g4
    vc = ln[j, LVC, 0]
    c = c_m - bp * vc / dtl if vc > 0.0 else c_m
    p0 = port_solve(c, bp, p_sup, g_in, g_out, p_tr, ln[j, LP, 0], p[P_TANK], p)
    if p0 >= p_v:
        q_valve, q_in = port_flow(p0, p_sup, g_in, g_out, p_tr, p[P_TANK], p)
        q_line = (p0 - c_m) / bp
        vcn = 0.0
    else:
        p0 = p_v
        q_line = (p_v - c_m) / bp
        q_valve, q_in = port_flow(p_v, p_sup, g_in, g_out, p_tr, p[P_TANK], p)
        vcn = vc + dtl * (q_line - q_valve)
        if vcn < 0.0:
            vcn = 0.0     # only by rounding: p0 < p_v means the cavity grows
    new[0, 0] = p0
    new[1, 0] = q_valve
    new[2, 0] = q_line
    new[3, 0] = vcn
    return q_in, q_valve


@njit(cache=True)
def _line_commit(ln, j, p, new, c_p, p_ch):
    """Chamber-end node N from C_P and the chamber pressure; friction integrals; copy new.

    The chamber-end node is the chamber (the half reach and its oil are lumped into it, the
    line's resistance spread over the N reaches): p_N = p_ch, q_N = (C_P - p_ch)/B_P, so it
    never goes below the floor, and the chamber's void is the cavity at this end. Returns
    the lowest node pressure at the new time level [Pa].
    """
    b = LINE0 + j * LINE_STRIDE
    n = int(p[b + L_NSEG])
    bp = p[b + L_BP]
    q_n = (c_p - p_ch) / bp
    new[0, n] = p_ch
    new[1, n] = q_n
    new[2, n] = q_n
    new[3, n] = 0.0
    m = int(p[b + L_NEXP]) if p[b + L_RU] != 0.0 else 0
    dq = new[4]
    ys = ln[j, LYS]
    p_min = p_ch
    for i in range(n + 1):
        qu = new[1, i]
        qd = new[2, i]
        if abs(qu) < 1e-30:
            qu = 0.0
        if abs(qd) < 1e-30:
            qd = 0.0
        if i < n:
            dq[i] = 0.5 * ((qu + qd) - (ln[j, LQU, i] + ln[j, LQD, i]))
        else:
            dq[i] = qd - ln[j, LQD, i]
        ys[i] = 0.0
        ln[j, LP, i] = new[0, i]
        ln[j, LQU, i] = qu
        ln[j, LQD, i] = qd
        ln[j, LVC, i] = new[3, i]
        if new[0, i] < p_min:
            p_min = new[0, i]
    for e in range(m):      # one exponential at a time along the nodes (contiguous, SIMD)
        decay = p[b + L_EXP + e]
        weight = p[b + L_EXP + N_EXP_MAX + e]
        y = ln[j, LY + e]
        for i in range(n + 1):
            y[i] = decay * y[i] + weight * dq[i]
            ys[i] += y[i]
    return p_min


@njit(cache=True)
def line_oil(ln, j, p, dtl):
    """(oil, cavity) of line j [m^3]: the oil the discrete line holds, as a volume
    at gauge 0 relative to the line at 0 Pa, and the total volume of its cavities.

    oil = dtl/(2 Z) * sum over reaches (i-1, i) of the two characteristics leaving the reach's
    ends into it, (p + B_M q_d)_{i-1} + (p - B_M q_u)_i, minus the cavities. Every line step
    changes that by exactly dtl * (q_valve - q_N) at the new time level (valve port flow in,
    chamber-end flow out; the discrete scheme's own continuity equation). The chamber's
    substeps take in the integral of q_N(t) over the step instead, for which the line
    counts the trapezoid dtl/2 * (q_N(t) + q_N(t + dtl)): so dtl/2 * q_N, the oil between
    the two, is counted here. The chamber is made to take in that trapezoid
    (:func:`_chamber_take`); what it took beyond it is kept apart in the state (COUPLE_A,
    COUPLE_B: rounding since; test/test_model_oil.py).
    """
    b = LINE0 + j * LINE_STRIDE
    n = int(p[b + L_NSEG])
    bp = p[b + L_BP]
    bm = p[b + L_BM]
    z2 = bp + bm
    total = 0.0
    cav = 0.0
    for i in range(n + 1):
        cav += ln[j, LVC, i]
        if i < n:
            total += ln[j, LP, i] + bm * ln[j, LQD, i]
        if i > 0:
            total += ln[j, LP, i] - bm * ln[j, LQU, i]
    return dtl / z2 * total - cav + 0.5 * dtl * ln[j, LQD, n], cav


@njit(cache=True)
def _sense(s, i, u0, u1, p, base):
    """Transducer state s[i], s[i + 1] over one interval with the input linear u0 -> u1 [Pa]."""
    e0 = s[i] - u0
    e1 = s[i + 1]
    du = u1 - u0
    r = p[base] * e0 + p[base + 1] * e1 + p[base + 4] * du
    q = p[base + 2] * e0 + p[base + 3] * e1 + p[base + 5] * du
    if abs(r) < SEN_SNAP and abs(q) < SEN_SNAP:
        r = 0.0
        q = 0.0
    s[i] = u1 + r
    s[i + 1] = q


@njit(cache=True)
def _at_rest(s, ctx, p, w):
    """True if the chamber and mechanics state is an exact equilibrium of the step: stuck
    and held, no void and none forming, every rate exactly 0 (with ctx's valve flows or
    line characteristics), transducers at their input, nothing the RK4 clean-up would move."""
    if s[STUCK] == 0.0 or ctx[CX_Y0] != ctx[CX_Y1] or s[V] != 0.0:
        return False
    if s[VOID_A] != 0.0 or s[VOID_B] != 0.0:
        return False
    for i in (PA, PB):
        if s[i] != 0.0 and abs(s[i]) < 1e-9:     # _chamber_fix would flush it to 0
            return False
    if p[SEN_MODEL] != 0.0 and (s[SEN_A] != s[PA] or s[SEN_B] != s[PB] or
                                s[SEN_A_RATE] != 0.0 or s[SEN_B_RATE] != 0.0):
        return False
    y, d = w[0], w[1]
    for i in range(N_ODE):
        y[i] = s[i]
    rhs(y, ctx[CX_T0], ctx, 1.0, s[DIRECTION], p, d)
    force = hydraulic_force(s[PA], s[PB], p)
    breakaway = p[F_C] + p[F_S]
    held = not ((force > breakaway and s[X] < p[STROKE]) or
                (force < -breakaway and s[X] > 0.0))
    return (held and d[2] == 0.0 and d[3] == 0.0 and d[4] == 0.0 and d[5] == 0.0
            and d[6] == 0.0)


@njit(cache=True)
def _shortcut(s, ctx, p, w):
    """True if the state is an exact equilibrium of the step (at rest, spool still, lumped)."""
    if p[LINE_MODEL] != 0.0:
        return False
    return _at_rest(s, ctx, p, w)


@njit(cache=True)
def _lines_at_rest(s, ln, p, spool):
    """True if both transmission lines are an exact fixed point of a line step: all four
    valve edges shut at ``spool``, and at every node the oil at rest at its chamber's
    pressure (no flow, no cavity, no friction history), as the chamber-end characteristic."""
    g1, g2, g3, g4 = edge_gains(spool, p)
    if g1 != 0.0 or g2 != 0.0 or g3 != 0.0 or g4 != 0.0:
        return False
    for j in range(2):
        p_ch = s[PA] if j == 0 else s[PB]
        if s[CEND_A + j] != p_ch:
            return False
        m = int(p[LINE0 + j * LINE_STRIDE + L_NEXP])
        for i in range(int(p[LINE0 + j * LINE_STRIDE + L_NSEG]) + 1):
            if (ln[j, LP, i] != p_ch or ln[j, LQU, i] != 0.0 or ln[j, LQD, i] != 0.0
                    or ln[j, LVC, i] != 0.0 or ln[j, LYS, i] != 0.0):
                return False
            for e in range(m):
                if ln[j, LY + e, i] != 0.0:
                    return False
    return True


@njit(cache=True)
def _chamber_take(s, ip, iv, iq, vol, q0, c_p, bp, dtl, qin0, p):
    """Make the chamber take in, over one line step dtl [s], exactly the oil the line gives.

    The line's continuity (line_oil) counts the chamber-end flow q_N = (C_P - p_ch)/B_P as
    the trapezoid dtl/2 * (q_N(t) + q_N(t + dtl)); the RK4 substeps integrate q_N(t) inside
    the step, which differs by O(dtl^3 * p_ch''/B_P) per step (1.4e-3 of the largest cavity
    on a 250 us grid before). The chamber's oil is corrected by that difference, implicit in
    the end pressure (q_N(t + dtl) moves with it): liquid, p_ch += -a*r/(1 + a*g) with
    a = E'/V, g = dtl/(2 B_P), r the difference at the substeps' end pressure; at the floor
    its void takes it. The correction is of the order of the quadrature error, so the
    accuracy is that of the substeps; the oil the chamber holds is then the line's.
    qin0: the chamber's port integral at the line step's start (state index iq).
    """
    taken = s[iq] - qin0
    g = 0.5 * dtl / bp
    p1 = s[ip]
    r = taken - 0.5 * dtl * q0 - g * (c_p - p1)
    if r == 0.0:
        return
    p_cav = p[P_CAV]
    a = bulk_modulus(p1, p) / vol
    void = s[iv]
    if void == 0.0:
        delta = -a * r / (1.0 + a * g)
        if p1 + delta >= p_cav:
            s[ip] = p1 + delta
            s[iq] = qin0 + taken - r - g * delta
            return
    # at (or crossing) the floor: the void takes the difference, unless it refills
    a = bulk_modulus(p_cav, p) / vol if void > 0.0 else a
    d1 = void - (p1 - p_cav) / a                 # oil deficit relative to the floor
    oil_floor = 0.5 * dtl * q0 + g * (c_p - p_cav)
    d = d1 - (oil_floor - taken)
    if d >= 0.0:
        s[ip] = p_cav
        s[iv] = d
        s[iq] = qin0 + oil_floor
        return
    pf = max((p_cav / a - d1 + 0.5 * dtl * q0 + g * c_p - taken) / (1.0 / a + g), p_cav)
    s[ip] = pf       # > p_cav since d < 0 (max: against rounding only)
    s[iv] = 0.0
    s[iq] = qin0 + 0.5 * dtl * q0 + g * (c_p - pf)


@njit(cache=True)
def _supply_step(s, p, dtl, q1, q3, spool):
    """Supply pressure (pump mode) over one line step dtl [s] with P-edge flows q1, q3
    [m^3/s] and the tandem centre's P->T flow at ``spool``: linearly implicit in the relief
    valve."""
    ps = s[PSUP]
    gain = supply_gain(ps, p)
    f = gain * (p[Q_PUMP] - relief_flow(ps, p) - q1 - q3 - centre_flow(spool, ps, p))
    ps += dtl * f / (1.0 + dtl * gain * (relief_slope(ps, p) + centre_slope(spool, ps, p)))
    s[PSUP] = max(ps, p[P_CAV])


@njit(cache=True)
def _substeps(s, first, k, h, ctx, p, save, sensing):
    """k RK4 substeps of h [s] (:func:`substep`), numbered from ``first`` (substep i starts at
    i*h from the start of ctx's interval); with ``sensing`` the chamber transducers follow each."""
    for i in range(k):
        ua = s[PA]
        ub = s[PB]
        substep(s, (first + i) * h, h, ctx, p, save)
        if sensing:
            _sense(s, SEN_A, ua, s[PA], p, SEN_SUB)
            _sense(s, SEN_B, ub, s[PB], p, SEN_SUB)


@njit(cache=True)
def _line_step(s, ln, p, spool, dtl, k, h, ctx, save, new_a, new_b):
    """One line step dtl [s] of both lines and the chambers (k RK4 substeps of h), the valve
    ports at the step's end with the spool at ``spool``; returns (q1, q3, low): the P-edge
    flows at the ports [m^3/s] (also added to SUP_DRAW) and the lowest node pressure [Pa].
    new_a, new_b: scratch (5, nodes) for the lines' new time level."""
    sensing = p[SEN_MODEL] != 0.0
    at_chamber = sensing and p[SEN_LOCATION] == 0.0
    at_port = sensing and p[SEN_LOCATION] != 0.0
    na = int(p[LINE0 + L_NSEG])
    nb = int(p[LINE0 + LINE_STRIDE + L_NSEG])
    c_ma = _line_interior(ln, 0, p, dtl, new_a)
    c_mb = _line_interior(ln, 1, p, dtl, new_b)
    c_pa = _line_end_c(ln, 0, p)
    c_pb = _line_end_c(ln, 1, p)
    ctx[CX_CA0] = s[CEND_A]
    ctx[CX_CA1] = c_pa
    ctx[CX_CB0] = s[CEND_B]
    ctx[CX_CB1] = c_pb
    ctx[CX_T0] = 0.0    # substep times from the line step's start: the same bits for a
    # line step whatever the plant step it falls in (the spool enters only at the port)
    ctx[CX_DTL] = dtl
    qin_a = s[QIN_A]
    qin_b = s[QIN_B]
    _substeps(s, 0, k, h, ctx, p, save, at_chamber)
    x_c = min(max(s[X], 0.0), p[STROKE])
    _chamber_take(s, PA, VOID_A, QIN_A, p[V_A0] + p[AREA] * x_c, ln[0, LQD, na], c_pa,
                  p[LINE0 + L_BP], dtl, qin_a, p)
    _chamber_take(s, PB, VOID_B, QIN_B, p[V_B0] + p[ALPHA] * p[AREA] * (p[STROKE] - x_c),
                  ln[1, LQD, nb], c_pb, p[LINE0 + LINE_STRIDE + L_BP], dtl, qin_b, p)
    s[CEND_A] = c_pa
    s[CEND_B] = c_pb
    p_sup = p[P_SUPPLY] if p[MODE] == 0.0 else s[PSUP]
    q1, qva = _port(ln, 0, p, c_ma, spool, p_sup, dtl, new_a)
    q3, qvb = _port(ln, 1, p, c_mb, spool, p_sup, dtl, new_b)
    s[PORT_A] += dtl * qva
    s[PORT_B] += dtl * qvb
    s[SUP_DRAW] += dtl * (q1 + q3)
    if at_port:
        _sense(s, SEN_A, ln[0, LP, 0], new_a[0, 0], p, SEN_LINE)
        _sense(s, SEN_B, ln[1, LP, 0], new_b[0, 0], p, SEN_LINE)
    qe_a = ln[0, LQD, na]
    qe_b = ln[1, LQD, nb]
    low = min(_line_commit(ln, 0, p, new_a, c_pa, s[PA]),
              _line_commit(ln, 1, p, new_b, c_pb, s[PB]))
    s[COUPLE_A] += (s[QIN_A] - qin_a) - 0.5 * dtl * (qe_a + ln[0, LQD, na])
    s[COUPLE_B] += (s[QIN_B] - qin_b) - 0.5 * dtl * (qe_b + ln[1, LQD, nb])
    return q1, q3, low


@njit(cache=True)
def advance(s, ln, y0, y1, p, dt, n):
    """Advance state s and lines ln in place by exactly dt [s], spool y0 -> y1 (linear).

    n: RK4 substeps per step (lumped), or in total over the LINE_STEPS line steps
    (transmission; n // LINE_STEPS per line step).
    """
    y0 = min(max(y0, -1.0), 1.0)
    y1 = min(max(y1, -1.0), 1.0)
    w = np.empty((6, N_ODE))
    save = np.empty(N_STATE)
    ctx = np.empty(N_CTX)
    ctx[CX_Y0] = y0
    ctx[CX_Y1] = y1
    ctx[CX_DT] = dt
    s[SPOOL] = y0
    sensing = p[SEN_MODEL] != 0.0
    if p[LINE_MODEL] == 0.0:
        if not _shortcut(s, ctx, p, w):
            _substeps(s, 0, n, dt / n, ctx, p, save, sensing)
        s[SPOOL] = y1
        s[PORT_A] = s[QIN_A]      # lumped: the chamber's port is the valve port
        s[PORT_B] = s[QIN_B]
        s[LINE_PMIN] = min(s[PA], s[PB])
        return
    m = int(p[LINE_STEPS])
    k = max(1, n // m)
    dtl = dt / m
    h = dtl / k
    if s[STUCK] != 0.0 and y0 == y1 and _lines_at_rest(s, ln, p, y0):
        ctx[CX_CA0] = ctx[CX_CA1] = s[CEND_A]
        ctx[CX_CB0] = ctx[CX_CB1] = s[CEND_B]
        ctx[CX_T0] = 0.0
        ctx[CX_DTL] = dtl
        if _at_rest(s, ctx, p, w):     # an exact fixed point: only the supply moves
            if p[MODE] == 0.0:
                s[PSUP] = p[P_SUPPLY]
            else:
                for j in range(m):
                    _supply_step(s, p, dtl, 0.0, 0.0, y0)
            s[SPOOL] = y1
            s[LINE_PMIN] = min(s[PA], s[PB])
            s[LOIL_A], s[LCAV_A] = line_oil(ln, 0, p, dtl)
            s[LOIL_B], s[LCAV_B] = line_oil(ln, 1, p, dtl)
            return
    nodes = ln.shape[2]
    new_a = np.empty((5, nodes))
    new_b = np.empty((5, nodes))
    p_min = min(s[PA], s[PB])
    for j in range(m):
        spool = y0 + (y1 - y0) * (((j + 1) * dtl) / dt)
        q1, q3, low = _line_step(s, ln, p, spool, dtl, k, h, ctx, save, new_a, new_b)
        if low < p_min:
            p_min = low
        if p[MODE] != 0.0:
            _supply_step(s, p, dtl, q1, q3, spool)
    s[SPOOL] = y1
    s[LINE_PMIN] = p_min
    s[LOIL_A], s[LCAV_A] = line_oil(ln, 0, p, dtl)
    s[LOIL_B], s[LCAV_B] = line_oil(ln, 1, p, dtl)


@njit(cache=True)
def _port_now(ln, j, p, spool, p_sup):
    """Valve-port pressure and net inflow of line j now, with the spool at ``spool``."""
    b = LINE0 + j * LINE_STRIDE
    bp = p[b + L_BP]
    p_tr = p[P_TRANSITION]
    g1, g2, g3, g4 = edge_gains(spool, p)
    g_in = g1 if j == 0 else g3
    g_out = g2 if j == 0 else g4
    if ln[j, LVC, 0] > 0.0:
        p0 = p[P_CAV]
    else:
        c_m = ln[j, LP, 0] - bp * ln[j, LQD, 0]
        p0 = port_solve(c_m, bp, p_sup, g_in, g_out, p_tr, ln[j, LP, 0], p[P_TANK], p)
        p0 = max(p0, p[P_CAV])
    q, _ = port_flow(p0, p_sup, g_in, g_out, p_tr, p[P_TANK], p)
    return p0, q


@njit(cache=True)
def outputs(s, ln, p, out):
    """Port flows (q_a into A, q_b out of B) [m^3/s], p_s [Pa], force [N], end stop, and the
    valve-port pressures [Pa] into out (with the spool at s[SPOOL])."""
    p_sup = p[P_SUPPLY] if p[MODE] == 0.0 else s[PSUP]
    if p[LINE_MODEL] == 0.0:
        q1, q2, q3, q4 = valve_flows(s[SPOOL], p_sup, s[PA], s[PB], p)
        out[OUT_QA] = q1 - q2
        out[OUT_QB] = q4 - q3
        out[OUT_PVA] = s[PA]
        out[OUT_PVB] = s[PB]
    else:
        pva, qa = _port_now(ln, 0, p, s[SPOOL], p_sup)
        pvb, qb = _port_now(ln, 1, p, s[SPOOL], p_sup)
        out[OUT_QA] = qa
        out[OUT_QB] = -qb
        out[OUT_PVA] = pva
        out[OUT_PVB] = pvb
    out[OUT_PS] = p_sup
    out[OUT_FORCE] = p[AREA] * (s[PA] - p[ALPHA] * s[PB])
    end = 0.0
    if s[STUCK] != 0.0:
        if s[X] <= 0.0:
            end = -1.0
        elif s[X] >= p[STROKE]:
            end = 1.0
    out[OUT_END] = end


@njit(cache=True)
def sample_row(s, ln, p, t, u, out, row):
    """outputs() into out, then the plant's Sample fields (order of plant.Sample) into row.

    row: t [s], u [-], spool, x, v, p_a, p_b, q_a, q_b, p_s, force, end stop, p_a_valve,
    p_b_valve, void_a, void_b, p_a_sensor, p_b_sensor (the transducer states, or without a
    transducer the pressures at sensor.location).
    """
    outputs(s, ln, p, out)
    row[R_T] = t
    row[R_U] = u
    row[R_SPOOL] = s[SPOOL]
    row[R_X] = s[X]
    row[R_V] = s[V]
    row[R_PA] = s[PA]
    row[R_PB] = s[PB]
    row[R_QA] = out[OUT_QA]
    row[R_QB] = out[OUT_QB]
    row[R_PS] = out[OUT_PS]
    row[R_FORCE] = out[OUT_FORCE]
    row[R_END] = out[OUT_END]
    row[R_PVA] = out[OUT_PVA]
    row[R_PVB] = out[OUT_PVB]
    row[R_VOID_A] = s[VOID_A]
    row[R_VOID_B] = s[VOID_B]
    if p[SEN_MODEL] != 0.0:
        row[R_SEN_A] = s[SEN_A]
        row[R_SEN_B] = s[SEN_B]
    elif p[SEN_LOCATION] != 0.0:
        row[R_SEN_A] = out[OUT_PVA]
        row[R_SEN_B] = out[OUT_PVB]
    else:
        row[R_SEN_A] = s[PA]
        row[R_SEN_B] = s[PB]


@njit(cache=True)
def plant_step(w, ln, y0, y1, t, u):
    """One plant step on the packed work array w (layout W_*): advance() over w[W_DT] with
    w[W_N] substeps, then sample_row() at the new time t [s] with command u [-]. The one
    compiled call of Plant.step (two arrays and four floats to unbox)."""
    s = w[W_S:W_P]
    p = w[W_P:W_OUT]
    advance(s, ln, y0, y1, p, w[W_DT], int(w[W_N]))
    sample_row(s, ln, p, t, u, w[W_OUT:W_ROW], w[W_ROW:W_DT])


@njit(cache=True)
def plant_sample(w, ln, t, u):
    """sample_row() on the packed work array w, no integration (Plant.sample)."""
    sample_row(w[W_S:W_P], ln, w[W_P:W_OUT], t, u, w[W_OUT:W_ROW], w[W_ROW:W_DT])


@njit(cache=True)
def _draw(s, ln, p, spool, p_sup):
    """P-edge flow of one axis at supply pressure p_sup [Pa] with the spool at ``spool`` and
    the valve-port pressures of now, and its slope d/dp_sup [m^3/s], [m^3/(s*Pa)]."""
    g1, g2, g3, g4 = edge_gains(spool, p)
    if p[LINE_MODEL] == 0.0:
        p_a, p_b = s[PA], s[PB]
    else:
        p_a, p_b = ln[0, LP, 0], ln[1, LP, 0]
    p_tr = p[P_TRANSITION]
    q = 0.0
    slope = 0.0
    if g1 > 0.0:
        q += g1 * orifice(p_sup - p_a, p_tr)
        slope += g1 * orifice_slope(p_sup - p_a, p_tr)
    if g3 > 0.0:
        q += g3 * orifice(p_sup - p_b, p_tr)
        slope += g3 * orifice_slope(p_sup - p_b, p_tr)
    return q, slope


@njit(cache=True)
def _axis_resting(s, ln, p, ctx, w, y0, y1):
    """True if the axis is an exact fixed point over the whole step whatever the supply
    pressure does: spool still with both P edges shut, and (lumped) at rest, or
    (transmission) the lines and the chambers at rest."""
    if y0 != y1 or s[STUCK] == 0.0:
        return False
    g1, g2, g3, g4 = edge_gains(y0, p)
    if g1 != 0.0 or g3 != 0.0:
        return False
    if p[LINE_MODEL] == 0.0:
        return _at_rest(s, ctx, p, w)
    if not _lines_at_rest(s, ln, p, y0):
        return False
    ctx[CX_CA0] = ctx[CX_CA1] = s[CEND_A]
    ctx[CX_CB0] = ctx[CX_CB1] = s[CEND_B]
    return _at_rest(s, ctx, p, w)


@njit(cache=True)
def axes_step(wk, lines, spools, commands, t, pu, su, kc, ks):
    """One plant step of several axes on one supply (pump + relief + volume + accumulator).

    wk (N, N_WORK): the axes' packed work arrays (layout W_*), their parameters in constant
    supply mode (P_SUPPLY is the shared supply pressure, set here); lines (N, 2, N_LFIELD,
    nodes): their lines, padded to the most nodes; spools (N, 2): each spool at the step's
    start and end; commands (N): the commands (for the sample rows); t [s] the time at the
    step's end; pu: the supply's parameter vector (pump mode: Q_PUMP, relief, V_SUPPLY,
    accumulator, fluid); su: the supply state (SU_*), advanced in place; kc: coupling
    intervals per step; ks (N): RK4 substeps per interval of each axis (a transmission-line
    axis has exactly kc line steps per step: one per interval).

    Coupling: over each interval dtc = dt/kc the axes advance with the supply pressure held
    at a predicted value p*, and the supply then advances with the oil they drew (SUP_DRAW):
        p* = p + dtc*G*(Q - R(p) - C(p) - D(p)) / (1 + dtc*G*(R' + C' + D'))
        p' = p + (dtc*G*(Q - R(p) - C(p)) - G*V_drawn) / (1 + dtc*G*(R' + C'))
    with G = dp/dV of the supply node, Q the pump flow, R the relief flow, C the tandem
    centres' P->T flows, D the axes' P-edge flows at the start of the interval (primes:
    d/dp). The prediction treats the draw implicitly (stable for any supply volume); the
    update uses the oil actually drawn, so the supply's balance (SU_*, linear in the step as
    the update) and the axes' balances close. An axis that is an exact fixed point with its
    P edges shut (:func:`_axis_resting`) is not integrated.
    """
    n_ax = wk.shape[0]
    dt = wk[0, W_DT]
    dtc = dt / kc
    nodes = lines.shape[3]
    new_a = np.empty((5, nodes))
    new_b = np.empty((5, nodes))
    save = np.empty(N_STATE)
    w = np.empty((6, N_ODE))
    ctxs = np.empty((n_ax, N_CTX))
    rest = np.zeros(n_ax, dtype=np.bool_)
    p_min = np.empty(n_ax)
    ps = su[SU_P]
    for a in range(n_ax):
        s = wk[a, W_S:W_P]
        p = wk[a, W_P:W_OUT]
        y0 = min(max(spools[a, 0], -1.0), 1.0)
        y1 = min(max(spools[a, 1], -1.0), 1.0)
        spools[a, 0] = y0
        spools[a, 1] = y1
        ctx = ctxs[a]
        ctx[CX_Y0] = y0
        ctx[CX_Y1] = y1
        ctx[CX_DT] = dt
        ctx[CX_T0] = 0.0
        ctx[CX_DTL] = dtc
        s[SPOOL] = y0
        p[P_SUPPLY] = ps
        s[PSUP] = ps
        p_min[a] = min(s[PA], s[PB])
        rest[a] = _axis_resting(s, lines[a], p, ctx, w, y0, y1)
    q_pump = pu[Q_PUMP]
    for c in range(kc):
        gain = supply_gain(ps, pu)
        relief = relief_flow(ps, pu)
        r_slope = relief_slope(ps, pu)
        centre = 0.0
        c_slope = 0.0
        draw = 0.0
        d_slope = 0.0
        f0 = (c * dtc) / dt
        for a in range(n_ax):
            p = wk[a, W_P:W_OUT]
            y0 = spools[a, 0]
            spool = y0 + (spools[a, 1] - y0) * f0
            centre += centre_flow(spool, ps, p)
            c_slope += centre_slope(spool, ps, p)
            if not rest[a]:
                q, q_slope = _draw(wk[a, W_S:W_P], lines[a], p, spool, ps)
                draw += q
                d_slope += q_slope
        den = 1.0 + dtc * gain * (r_slope + c_slope)
        p_star = ps + dtc * gain * (q_pump - relief - centre - draw) / (den + dtc * gain * d_slope)
        p_star = max(p_star, pu[P_CAV])
        drawn = 0.0
        f1 = ((c + 1) * dtc) / dt
        for a in range(n_ax):
            if rest[a]:
                continue
            s = wk[a, W_S:W_P]
            p = wk[a, W_P:W_OUT]
            p[P_SUPPLY] = p_star
            before = s[SUP_DRAW]
            k = ks[a]
            if p[LINE_MODEL] == 0.0:
                _substeps(s, c * k, k, dt / (kc * k), ctxs[a], p, save, p[SEN_MODEL] != 0.0)
            else:
                y0 = spools[a, 0]
                spool = y0 + (spools[a, 1] - y0) * f1
                q1, q3, low = _line_step(s, lines[a], p, spool, dtc, k, dtc / k, ctxs[a], save,
                                         new_a, new_b)
                if low < p_min[a]:
                    p_min[a] = low
            drawn += s[SUP_DRAW] - before
        p_new = ps + (dtc * gain * (q_pump - relief - centre) - gain * drawn) / den
        p_new = max(p_new, pu[P_CAV])
        dp = p_new - ps
        su[SU_PUMPED] += dtc * q_pump
        su[SU_RELIEVED] += dtc * (relief + r_slope * dp)
        su[SU_CENTRE] += dtc * (centre + c_slope * dp)
        su[SU_DRAWN] += drawn
        ps = p_new
    su[SU_P] = ps
    for a in range(n_ax):
        s = wk[a, W_S:W_P]
        p = wk[a, W_P:W_OUT]
        ln = lines[a]
        s[SPOOL] = spools[a, 1]
        p[P_SUPPLY] = ps
        s[PSUP] = ps
        if p[LINE_MODEL] == 0.0:
            s[PORT_A] = s[QIN_A]
            s[PORT_B] = s[QIN_B]
            s[LINE_PMIN] = min(s[PA], s[PB])
        else:
            s[LINE_PMIN] = p_min[a]
            dtl = dt / p[LINE_STEPS]
            s[LOIL_A], s[LCAV_A] = line_oil(ln, 0, p, dtl)
            s[LOIL_B], s[LCAV_B] = line_oil(ln, 1, p, dtl)
        sample_row(s, ln, p, t, commands[a], wk[a, W_OUT:W_ROW], wk[a, W_ROW:W_DT])


@njit(cache=True)
def run(s, ln, y_start, y_end, p, dt, n, states, outs):
    """Offline loop: row k holds the state at t_k = k*dt and the outputs with the spool at
    ``y_start[k]`` (right after a switch at t_k for an ideal valve); then the state is advanced
    over [t_k, t_k + dt] with the spool moving linearly to ``y_end[k]``. ``states`` is
    (len(y_start), N_STATE), ``outs`` (.., N_OUT).
    """
    m = y_start.shape[0]
    row = np.empty(N_OUT)
    for k in range(m):
        s[SPOOL] = min(max(y_start[k], -1.0), 1.0)
        for i in range(N_STATE):
            states[k, i] = s[i]
        outputs(s, ln, p, row)
        for i in range(N_OUT):
            outs[k, i] = row[i]
        advance(s, ln, y_start[k], y_end[k], p, dt, n)
