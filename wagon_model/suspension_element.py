"""The suspension as one compiled Exudyn generic element (exudyn-notes.md, pitfall 10).

Python ``springForceUserFunction`` connectors are differentiated one by one by Exudyn and are slow,
so all nonlinear suspension laws of :mod:`wagon_model.suspension` are evaluated in ONE numba call
per right-hand-side evaluation, in an ``ObjectGenericODE2`` over the car body, the two bogie
frames and the eight axleboxes:

* primary: per axlebox two Y25 spring sets (nested springs with late inner engagement and bump
  stops, load-dependent lateral stiffness, Lenoir pendulum + shear longitudinal stiffness, Lenoir
  dry friction), between an axlebox point and a frame point; deflections in the frame's axes,
  compression measured from the static deflection of the design load;
* secondary: per bogie two side bearers (preloaded spring pair with bump stop, friction plate) and
  the centre-pivot friction moment (the pivot's translations are an Exudyn spherical joint), plus
  the secondary damping of paper Table 2 at the side bearers;
* the traction/braking force that makes the car body follow the speed profile (a proportional
  speed controller along the track tangent; the locomotive's drawbar force).

Force-law sign (wagon_model.suspension): the law returns the force with the sign of its cause, so
the body whose motion makes the deflection positive receives ``-F``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from wagon_model.suspension import (centre_pivot_moment_nb, primary_spring_set_force_nb,
                                    side_bearer_force_nb)
from wagon_model.wheel_rail import N_TRACK_FIELDS, T_HEAD, project_on_track, rotation_matrix

# connection table columns: node a (moves to make deflection positive), node b (reference frame),
# kind, attachment a (3), attachment b (3), static deflection, index of parameter row
C_A, C_B, C_KIND, C_RA, C_RB, C_D0 = 0, 1, 2, 3, 6, 9
N_CONN_COLS = 10
KIND_PRIMARY, KIND_SIDE_BEARER, KIND_PIVOT = 0, 1, 2


@njit(cache=True)
def _node_state(q, qt, qref, i, p, R, v, w):
    o = 6 * i
    for j in range(3):
        p[j] = qref[o + j] + q[o + j]
        v[j] = qt[o + j]
    Rm = rotation_matrix(qref[o + 3] + q[o + 3], qref[o + 4] + q[o + 4], qref[o + 5] + q[o + 5])
    for r in range(3):
        for c in range(3):
            R[r, c] = Rm[r, c]
    wl = np.array([qt[o + 3], qt[o + 4], qt[o + 5]])
    wg = Rm @ wl
    for j in range(3):
        w[j] = wg[j]


@njit(cache=True)
def _apply(f, i, R, r_glob, F_glob):
    """Add global force F at the global lever r (from the node) to node i (torque body-local)."""
    o = 6 * i
    M = np.cross(r_glob, F_glob)
    Ml = R.T @ M
    for j in range(3):
        f[o + j] += F_glob[j]
        f[o + 3 + j] += Ml[j]


@njit(cache=True)
def suspension_forces(q, qt, qref, conn, p_prim, p_sb, p_cp, c_sec, pivot_load, drive, trk, s0, ds,
                      speed_s, speed_v, s_state, f, out):
    """Generalized forces of all suspension elements on the element's nodes (see module doc).

    ``conn`` (n_conn, N_CONN_COLS) connection table; ``drive`` = (node index, gain [1/s], mass
    [kg], force limit [N]); ``speed_s``, ``speed_v`` the speed profile (m, m/s); ``out`` receives
    per connection (deflection x, y, z, force x, y, z).
    """
    for j in range(f.size):
        f[j] = 0.0
    pa = np.empty(3)
    pb = np.empty(3)
    va = np.empty(3)
    vb = np.empty(3)
    wa = np.empty(3)
    wb = np.empty(3)
    Ra = np.empty((3, 3))
    Rb = np.empty((3, 3))
    for k in range(conn.shape[0]):
        ia = int(conn[k, C_A])
        ib = int(conn[k, C_B])
        kind = int(conn[k, C_KIND])
        _node_state(q, qt, qref, ia, pa, Ra, va, wa)
        _node_state(q, qt, qref, ib, pb, Rb, vb, wb)
        if kind == KIND_PIVOT:
            # friction moment against the relative rotation rate, in the frame's axes
            wr = Rb.T @ (wa - wb)
            mx, my, mz = centre_pivot_moment_nb(wr[0], wr[1], wr[2], pivot_load, p_cp)
            Mg = Rb @ np.array([mx, my, mz])
            oa, ob = 6 * ia, 6 * ib
            Mla = Ra.T @ Mg
            Mlb = Rb.T @ Mg
            for j in range(3):
                f[oa + 3 + j] -= Mla[j]
                f[ob + 3 + j] += Mlb[j]
            for j in range(3):
                out[k, j] = wr[j]
                out[k, 3 + j] = Mg[j]
            continue
        ra = Ra @ conn[k, C_RA:C_RA + 3]
        rb = Rb @ conn[k, C_RB:C_RB + 3]
        d = Rb.T @ ((pa + ra) - (pb + rb))          # displacement of point a in frame-b axes
        vrel = Rb.T @ ((va + np.cross(wa, ra)) - (vb + np.cross(wb, rb)))
        if kind == KIND_PRIMARY:
            # axlebox (a) moving up compresses the spring set
            fx, fy, fz = primary_spring_set_force_nb(d[0], d[1], conn[k, C_D0] + d[2],
                                                     vrel[0], vrel[1], vrel[2], p_prim)
        else:
            # car body (a) moving down compresses the side bearer
            n, fx, fy = side_bearer_force_nb(-d[2], vrel[0], vrel[1], p_sb)
            fz = -n - c_sec * vrel[2]
            fx += c_sec * vrel[0]
            fy += c_sec * vrel[1]
        Fb = np.array([fx, fy, fz])                 # force on b in b's axes; a gets -F
        Fg = Rb @ Fb
        _apply(f, ia, Ra, ra, -Fg)
        _apply(f, ib, Rb, rb, Fg)
        for j in range(3):
            out[k, j] = d[j]
            out[k, 3 + j] = Fb[j]
    # traction: proportional speed control on the driven node along the track tangent
    idn = int(drive[0])
    if idn >= 0:
        _node_state(q, qt, qref, idn, pa, Ra, va, wa)
        buf = np.empty(N_TRACK_FIELDS)
        s = project_on_track(trk, s0, ds, pa[0], pa[1], s_state[0], buf)
        s_state[0] = s
        ch, sh = math.cos(buf[T_HEAD]), math.sin(buf[T_HEAD])
        v_t = va[0] * ch + va[1] * sh
        v_target = np.interp(s, speed_s, speed_v)
        F = drive[1] * drive[2] * (v_target - v_t)
        F = max(-drive[3], min(drive[3], F))
        o = 6 * idn
        f[o] += F * ch
        f[o + 1] += F * sh
        s_state[1] = F
