"""Slip of one wheel and its slip reaction force (Table 1, Eqs. 2-7), with exact partials.

Frame: a wheel's contact-point velocity V = (u_f, u_r) is written in the wheel's
(forward, right) frame; v_R = r phi_dot is the wheel's rolling speed.  The slip
velocity sigma = (v_R - u_f, -u_r) is the rolling velocity minus the contact
velocity; in the paper's notation sigma = -(A_L w_dot, A_S w_dot) (Eq. 48 rows).

Table 1 in one formula.  With cos(alpha) = u_f / v_W, the braking (v_R cos alpha
<= v_W) and driving ratios share the denominator d = max(v_W, v_R cos alpha):

    s_L = sigma . V / (v_W d),   s_S = v_R u_r / (v_W d),   s_Res = |sigma| / d  (Eq. 2)

so s_L, s_S are continuous across the switch (d is).  Eqs. 3, 6, 7 rotate
(F_L, F_S) = F_Z mu_Res (s_L, k_s s_S) / s_Res from the contact-velocity frame
into the wheel frame; that is F = F_Z mu_Res/s_Res (k_s I + (1 - k_s) P_V) sigma/d with
P_V the projector onto V.  This reconstruction is the one for which the forces
never do positive work (Fs^T w_dot <= 0): see tests/test_slip_physics.py.

Regularisation at v_W = 0 (docs/model.md): v_W is replaced by
v_We = sqrt(v_W^2 + eps^2) and P_V by (V V^T + eps^2 e_f e_f^T) / v_We^2, so at
rest the longitudinal direction is the wheel's own and the force still opposes
the slip velocity; for v_W >> eps both are the paper's formulas.
"""

from __future__ import annotations

import math

from numba import njit

from slipplan.model.params import (
    FRICTION_TAILS,
    P_C1,
    P_C2,
    P_C3,
    P_C4,
    P_C5,
    P_EPS,
    P_LATERAL_ATTENUATION,
    P_LOAD_SPLIT,
    P_PEAK_FRICTION,
    P_PEAK_SLIP,
    P_TAIL,
    P_WHEEL_LOAD,
)

TAIL_SATURATE = FRICTION_TAILS.index("saturate")  # the packed P_TAIL of each friction tail
TAIL_ZERO = FRICTION_TAILS.index("zero")  # (the third, "literal", is Eq. 4 as printed)
SERIES_SWITCH = 1e-4  # below c2*s, (1 - exp(-x))/x by its Taylor series (error < 1e-17)


@njit(cache=True)
def wheel_load(p, wheel):
    """F_Z of wheel 0 (right) or 1 (left): 2 F_Z split, 2 F_Z (1 - split)."""
    share = p[P_LOAD_SPLIT] if wheel == 0 else 1.0 - p[P_LOAD_SPLIT]
    return 2.0 * p[P_WHEEL_LOAD] * share


@njit(cache=True)
def friction_over_slip(s, v_cog, p, wheel=0):
    """h = mu_Res(s)/s and its partials (dh/ds, dh/dv_CoG), Eqs. 4-5.

    h is smooth at s = 0, where it equals the curve's slope c1 c2 - c3.
    """
    c1, c2, c3 = p[P_C1], p[P_C2], p[P_C3]
    if p[P_TAIL] == TAIL_SATURATE and s > p[P_PEAK_SLIP]:
        mu_star = p[P_PEAK_FRICTION]
        h = mu_star / s
        dh = -mu_star / (s * s)
    else:
        x = c2 * s
        if x < SERIES_SWITCH:
            g = 1.0 - x / 2.0 + x * x / 6.0 - x * x * x / 24.0
            dg = -0.5 + x / 3.0 - x * x / 8.0
        else:
            one_minus_exp = -math.expm1(-x)
            inv_x = 1.0 / x
            g = one_minus_exp * inv_x
            dg = ((1.0 - one_minus_exp) * x - one_minus_exp) * inv_x * inv_x  # 1 - (1 - e^-x): one exp
        h = c1 * c2 * g - c3
        dh = c1 * c2 * c2 * dg
        if p[P_TAIL] == TAIL_ZERO and h < 0.0:
            h = 0.0
            dh = 0.0
    dh_dv = 0.0
    c4 = p[P_C4]
    if c4 != 0.0:  # Eq. 5: exp(-c4 s v_CoG)
        e = math.exp(-c4 * s * v_cog)
        dh_dv = -h * c4 * s * e
        dh = (dh - h * c4 * v_cog) * e
        h = h * e
    c5 = p[P_C5]
    if c5 != 0.0:  # Eq. 5: (1 - c5 F_Z^2)
        load = 1.0 - c5 * wheel_load(p, wheel) ** 2
        h *= load
        dh *= load
        dh_dv *= load
    return h, dh, dh_dv


@njit(cache=True)
def wheel_slip(a_long, a_lat, v_roll, p):
    """Slips of one wheel (Table 1, Eq. 2): (s_L, s_S, s_Res, driving).

    a_long = A_iL w_dot, a_lat = A_S w_dot (rows of Eq. 48), v_roll = w_dot_{3+i}.
    """
    eps = p[P_EPS]
    u_f = a_long + v_roll
    u_r = a_lat
    q = u_f * u_f + u_r * u_r + eps * eps
    v_we = math.sqrt(q)
    prod = v_roll * u_f
    driving = prod > q
    d = prod / v_we if driving else v_we
    sigma_dot_v = u_f * (-a_long) + u_r * (-a_lat)
    s_long = sigma_dot_v / (v_we * d)
    s_lat = v_roll * u_r / (v_we * d)
    s_res = math.sqrt(a_long * a_long + a_lat * a_lat) / d
    return s_long, s_lat, s_res, driving


@njit(cache=True)
def wheel_force(a_long, a_lat, v_roll, v_cog, p, wheel=0):
    """Slip reaction force of one wheel in its (forward, right) frame (Eqs. 3, 6, 7).

    Returns (F_f, F_r, dF_f, dF_r) where dF_* are the partials with respect to
    (a_long, a_lat, v_roll, v_cog), computed by forward-mode differentiation.  Kept whole: each
    intermediate carries its gradient alongside (a chain of a dozen value-gradient pairs, read in
    the order of Eqs. 2-7), and this runs at every right-hand side.
    """
    eps = p[P_EPS]
    k = p[P_LATERAL_ATTENUATION]
    load = wheel_load(p, wheel)
    e2 = eps * eps
    u_f = a_long + v_roll  # grad (1, 0, 1)
    u_r = a_lat  # grad (0, 1, 0)
    s_f = -a_long  # grad (-1, 0, 0)
    s_r = -a_lat  # grad (0, -1, 0)

    # reciprocals once: this runs at every right-hand side, and a division costs several products
    q = u_f * u_f + u_r * u_r + e2
    inv_q = 1.0 / q
    q0, q1, q2 = 2.0 * u_f, 2.0 * u_r, 2.0 * u_f
    v_we = math.sqrt(q)
    inv_v = 1.0 / v_we
    w0, w1, w2 = u_f * inv_v, u_r * inv_v, u_f * inv_v  # q_i / (2 v_We)

    prod = v_roll * u_f  # grad (v_roll, 0, u_f + v_roll)
    if prod > q:  # driving: d = v_R cos(alpha)
        d = prod * inv_v
        r = prod * inv_q
        d0 = v_roll * inv_v - r * w0
        d1 = -r * w1
        d2 = (u_f + v_roll) * inv_v - r * w2
    else:  # braking: d = v_W
        d = v_we
        d0, d1, d2 = w0, w1, w2
    inv_d = 1.0 / d

    n = math.sqrt(s_f * s_f + s_r * s_r)
    if n > 0.0:
        n0, n1 = -s_f / n, -s_r / n
    else:
        n0, n1 = 0.0, 0.0
    s = n * inv_d
    sd = s * inv_d
    s0, s1, s2 = n0 * inv_d - sd * d0, n1 * inv_d - sd * d1, -sd * d2

    h, hs, hv = friction_over_slip(s, v_cog, p, wheel)
    h0, h1, h2, h3 = hs * s0, hs * s1, hs * s2, hv

    c = u_f * s_f + u_r * s_r
    c0, c1, c2 = s_f - u_f, s_r - u_r, s_f
    pf = (u_f * c + e2 * s_f) * inv_q
    pf0 = (c + u_f * c0 - e2 - pf * q0) * inv_q
    pf1 = (u_f * c1 - pf * q1) * inv_q
    pf2 = (c + u_f * c2 - pf * q2) * inv_q
    pr = u_r * c * inv_q
    pr0 = (u_r * c0 - pr * q0) * inv_q
    pr1 = (c + u_r * c1 - pr * q1) * inv_q
    pr2 = (u_r * c2 - pr * q2) * inv_q

    kk = 1.0 - k
    mf = k * s_f + kk * pf
    mf0, mf1, mf2 = -k + kk * pf0, kk * pf1, kk * pf2
    mr = k * s_r + kk * pr
    mr0, mr1, mr2 = kk * pr0, -k + kk * pr1, kk * pr2

    a = load * inv_d
    fac = a * h
    f_f = fac * mf
    f_r = fac * mr
    # d(load h m / d) = load (h' m / d + h m' / d - h m d' / d^2)
    hf, hr = h * mf * inv_d, h * mr * inv_d
    dff = (
        a * (h0 * mf + h * mf0 - hf * d0),
        a * (h1 * mf + h * mf1 - hf * d1),
        a * (h2 * mf + h * mf2 - hf * d2),
        a * h3 * mf,
    )
    dfr = (
        a * (h0 * mr + h * mr0 - hr * d0),
        a * (h1 * mr + h * mr1 - hr * d1),
        a * (h2 * mr + h * mr2 - hr * d2),
        a * h3 * mr,
    )
    return f_f, f_r, dff, dfr
