"""Compiled right-hand side and fixed-step integrator of the valve + cylinder model.

Equations (1)-(11) of Gregov & Siminiati (2010) in SI units, gauge pressures, tank at 0 Pa.

Why numba: one 1 ms plant step needs a few dozen RK4 substeps (the chamber capacitances against
the orifice conductances give time constants of some 10 us), i.e. some hundred evaluations of
the right-hand side. Pure Python spends about 10 us on one evaluation, so one step would cost
milliseconds; numpy vectorisation does not help a 5-state ODE. ``numba.njit(cache=True)``
compiles the scalar code to machine code once (the cache in ``__pycache__`` makes later starts
cheap) and brings one step to a few microseconds.

All compiled code lives in this one file on purpose: numba's on-disk cache is invalidated by
the modification time of the file that defines a function, not by the files of functions it
calls, so splitting the kernel over modules would let a stale cache survive an edit.

State vector ``s`` (float64[N_STATE]):
    x [m] piston position (0 retracted .. stroke), v [m/s], p_a [Pa], p_b [Pa],
    p_s [Pa] supply pressure (pump mode), spool [-] actual opening, stuck (1.0: piston at
    rest, held by static friction or an end stop), direction (+1/-1: sign of the sliding
    friction while sliding).

Parameter vector ``p`` (float64[N_PARAM]): built by ``params.Params.to_array``; indices below.
"""

import math

from numba import njit
import numpy as np

# state indices
X, V, PA, PB, PSUP, SPOOL, STUCK, DIRECTION = range(8)
N_STATE = 8
N_ODE = 5

# parameter indices
(MODE, P_SUPPLY, P_RELIEF, RELIEF_OVERRIDE, Q_PUMP, V_SUPPLY,
 CV_PA, CV_AT, CV_PB, CV_BT, P_TRANSITION, TAU_SPOOL,
 AREA, ALPHA, STROKE, V_A0, V_B0,
 BULK, P_CAV, C_LI, C_LEA, C_LEB,
 SIGMA, F_C, F_S, C_S, MASS, F_EXT, AIR) = range(29)
N_PARAM = 29
P_ATM = 1.0e5      # absolute pressure of gauge 0 [Pa]
KAPPA = 1.4        # polytropic exponent of entrained air (adiabatic)

# output indices of ``outputs``
OUT_QA, OUT_QB, OUT_PS, OUT_FORCE, OUT_END = range(5)
N_OUT = 5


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
def valve_flows(spool, p_sup, p_a, p_b, p):
    """Edge flows (q1 P->A, q2 A->T, q3 P->B, q4 B->T) [m^3/s], equations (2)-(3)."""
    p_tr = p[P_TRANSITION]
    q1 = q2 = q3 = q4 = 0.0
    if spool > 0.0:
        q1 = p[CV_PA] * spool * orifice(p_sup - p_a, p_tr)
        q4 = p[CV_BT] * spool * orifice(p_b, p_tr)
    elif spool < 0.0:
        q2 = p[CV_AT] * (-spool) * orifice(p_a, p_tr)
        q3 = p[CV_PB] * (-spool) * orifice(p_sup - p_b, p_tr)
    return q1, q2, q3, q4


@njit(cache=True)
def hydraulic_force(p_a, p_b, p):
    """Net driving force without friction [N]: (p_a - alpha*p_b)*A_p - F_ext."""
    return p[AREA] * (p_a - p[ALPHA] * p_b) - p[F_EXT]


@njit(cache=True)
def rhs(y, spool, stuck, direction, p, dy):
    """Time derivatives of y = (x, v, p_a, p_b, p_s) into dy; equations (2)-(11)."""
    x = y[0]
    v = y[1]
    p_a = y[2]
    p_b = y[3]
    p_s = y[4]
    p_sup = p[P_SUPPLY] if p[MODE] == 0.0 else p_s
    q1, q2, q3, q4 = valve_flows(spool, p_sup, p_a, p_b, p)
    if stuck != 0.0:
        vel = 0.0
        acc = 0.0
    else:
        vel = v
        r = abs(v) / p[C_S]
        stribeck = p[F_S] * math.exp(-r) if r < 40.0 else 0.0
        friction = p[SIGMA] * v + direction * (p[F_C] + stribeck)
        acc = (hydraulic_force(p_a, p_b, p) - friction) / p[MASS]
    area = p[AREA]
    alpha = p[ALPHA]
    x_c = min(max(x, 0.0), p[STROKE])
    vol_a = p[V_A0] + area * x_c
    vol_b = p[V_B0] + alpha * area * (p[STROKE] - x_c)
    q_li = p[C_LI] * (p_a - p_b)
    dpa = bulk_modulus(p_a, p) / vol_a * (q1 - q2 - area * vel - q_li - p[C_LEA] * p_a)
    dpb = bulk_modulus(p_b, p) / vol_b * (q3 - q4 + alpha * area * vel + q_li - p[C_LEB] * p_b)
    if p_a <= p[P_CAV] and dpa < 0.0:
        dpa = 0.0
    if p_b <= p[P_CAV] and dpb < 0.0:
        dpb = 0.0
    dps = 0.0
    if p[MODE] != 0.0:
        dps = bulk_modulus(p_s, p) / p[V_SUPPLY] * (p[Q_PUMP] - relief_flow(p_s, p) - q1 - q3)
        if p_s <= p[P_CAV] and dps < 0.0:
            dps = 0.0
    dy[0] = vel
    dy[1] = acc
    dy[2] = dpa
    dy[3] = dpb
    dy[4] = dps


@njit(cache=True)
def _spool_at(s0, u, tau, t):
    if tau <= 0.0:
        return u
    return u + (s0 - u) * math.exp(-t / tau)


@njit(cache=True)
def _rk4(s, u, p, h, w):
    """Classical RK4 over h [s] of the continuous states, mode (stuck, direction) frozen.

    The spool follows its first-order lag exactly (memoryless exponential). w is a (6, N_ODE)
    scratch array.
    """
    y, k1, k2, k3, k4, tmp = w[0], w[1], w[2], w[3], w[4], w[5]
    for i in range(N_ODE):
        y[i] = s[i]
    s0 = s[SPOOL]
    tau = p[TAU_SPOOL]
    stuck = s[STUCK]
    direction = s[DIRECTION]
    sp1 = _spool_at(s0, u, tau, 0.5 * h)
    sp2 = _spool_at(s0, u, tau, h)
    rhs(y, _spool_at(s0, u, tau, 0.0), stuck, direction, p, k1)
    for i in range(N_ODE):
        tmp[i] = y[i] + 0.5 * h * k1[i]
    rhs(tmp, sp1, stuck, direction, p, k2)
    for i in range(N_ODE):
        tmp[i] = y[i] + 0.5 * h * k2[i]
    rhs(tmp, sp1, stuck, direction, p, k3)
    for i in range(N_ODE):
        tmp[i] = y[i] + h * k3[i]
    rhs(tmp, sp2, stuck, direction, p, k4)
    for i in range(N_ODE):
        s[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    s[SPOOL] = sp2
    p_cav = p[P_CAV]
    # flush pressures decaying towards 0 Pa before they become subnormal (slow arithmetic)
    if abs(s[PA]) < 1e-9:
        s[PA] = 0.0
    if abs(s[PB]) < 1e-9:
        s[PB] = 0.0
    if s[PA] < p_cav:
        s[PA] = p_cav
    if s[PB] < p_cav:
        s[PB] = p_cav
    if p[MODE] == 0.0:
        s[PSUP] = p[P_SUPPLY]
    elif s[PSUP] < p_cav:
        s[PSUP] = p_cav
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
def substep(s, u, p, h, w, save):
    """One RK4 substep of h [s] with the hybrid events located inside it.

    Breakaway (|F| crosses F_c0 + F_s0 while stuck), end-stop impact (x crosses 0 or the
    stroke) and velocity reversal (stick if |F| <= breakaway, else slide on reversed) are
    located by linear interpolation within the substep; the substep is then redone in two
    pieces, before and after the event, with the new mode.
    """
    for i in range(N_STATE):
        save[i] = s[i]
    _rk4(s, u, p, h, w)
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
        length = theta * h if piece == 0 else (1.0 - theta) * h
        if length > 0.0:
            _rk4(s, u, p, length, w)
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
def advance(s, u, p, dt, n):
    """Advance state s in place by exactly dt [s] with command u, in n equal RK4 substeps."""
    u = min(max(u, -1.0), 1.0)
    h = dt / n
    w = np.empty((6, N_ODE))
    save = np.empty(N_STATE)
    if s[STUCK] != 0.0 and s[SPOOL] == u:
        # at rest with the spool settled: if every derivative is exactly zero and the force
        # cannot break the piston loose, the state is an exact equilibrium of the step
        y, d = w[0], w[1]
        for i in range(N_ODE):
            y[i] = s[i]
        rhs(y, u, 1.0, s[DIRECTION], p, d)
        force = hydraulic_force(s[PA], s[PB], p)
        breakaway = p[F_C] + p[F_S]
        held = not ((force > breakaway and s[X] < p[STROKE]) or
                    (force < -breakaway and s[X] > 0.0))
        if held and d[2] == 0.0 and d[3] == 0.0 and d[4] == 0.0:
            return
    for _ in range(n):
        substep(s, u, p, h, w, save)


@njit(cache=True)
def outputs(s, p, out):
    """Port flows (q_a into A, q_b out of B) [m^3/s], p_s [Pa], force [N], end stop into out."""
    p_sup = p[P_SUPPLY] if p[MODE] == 0.0 else s[PSUP]
    q1, q2, q3, q4 = valve_flows(s[SPOOL], p_sup, s[PA], s[PB], p)
    out[OUT_QA] = q1 - q2
    out[OUT_QB] = q4 - q3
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
def step_out(s, u, p, dt, n, out):
    """advance() then outputs(): one call per plant step (keeps the Python overhead to one)."""
    advance(s, u, p, dt, n)
    outputs(s, p, out)


@njit(cache=True)
def run(s, commands, p, dt, n, states, outs):
    """Offline loop: row k holds the state at t_k = k*dt and the outputs with command k applied.

    For row k the spool is first set to ``commands[k]`` when switching is ideal (time constant
    0), so the flows of the row are those right after the switch at t_k; then the state is
    advanced over [t_k, t_k + dt]. ``states`` is (len(commands), N_STATE), ``outs`` (.., N_OUT).
    """
    m = commands.shape[0]
    row = np.empty(N_OUT)
    for k in range(m):
        u = min(max(commands[k], -1.0), 1.0)
        if p[TAU_SPOOL] <= 0.0:
            s[SPOOL] = u
        for i in range(N_STATE):
            states[k, i] = s[i]
        outputs(s, p, row)
        for i in range(N_OUT):
            outs[k, i] = row[i]
        advance(s, u, p, dt, n)
