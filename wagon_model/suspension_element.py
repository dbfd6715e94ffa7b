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
from wagon_model.vec3 import cross, mtv, mv
from wagon_model.wheel_rail import (FD_EPS, N_TRACK_FIELDS, T_HEAD, local_rotation, project_on_track,
                                    rotation_matrix)

# connection table columns: node a (moves to make deflection positive), node b (reference frame),
# kind, attachment a (3), attachment b (3), static deflection, index of parameter row
C_A, C_B, C_KIND, C_RA, C_RB, C_D0 = 0, 1, 2, 3, 6, 9
N_CONN_COLS = 10
KIND_PRIMARY, KIND_SIDE_BEARER, KIND_PIVOT = 0, 1, 2


@njit(cache=True)
def _states(q, qt, qref, P, RR, V, W):
    """Positions, rotation matrices, velocities and global angular velocities of all nodes."""
    for i in range(P.shape[0]):
        o = 6 * i
        for j in range(3):
            P[i, j] = qref[o + j] + q[o + j]
            V[i, j] = qt[o + j]
        Rm = rotation_matrix(qref[o + 3] + q[o + 3], qref[o + 4] + q[o + 4], qref[o + 5] + q[o + 5])
        RR[i] = Rm
        W[i, 0], W[i, 1], W[i, 2] = mv(Rm, qt[o + 3], qt[o + 4], qt[o + 5])


@njit(cache=True)
def _generalized(R, r0, r1, r2, F0, F1, F2, out):
    """Global force F and body-local torque of F at lever r (global) into out[0:6]."""
    m0, m1, m2 = cross(r0, r1, r2, F0, F1, F2)
    l0, l1, l2 = mtv(R, m0, m1, m2)
    out[0], out[1], out[2] = F0, F1, F2
    out[3], out[4], out[5] = l0, l1, l2


@njit(cache=True)
def _connection(k, conn, P, RR, V, W, p_prim, p_sb, p_cp, c_sec, pivot_load, fa, fb, outk):
    """Generalized forces of connection k on its nodes a (fa) and b (fb), 6 each."""
    ia = int(conn[k, C_A])
    ib = int(conn[k, C_B])
    kind = int(conn[k, C_KIND])
    Ra, Rb = RR[ia], RR[ib]
    if kind == KIND_PIVOT:
        wr0, wr1, wr2 = mtv(Rb, W[ia, 0] - W[ib, 0], W[ia, 1] - W[ib, 1], W[ia, 2] - W[ib, 2])
        mx, my, mz = centre_pivot_moment_nb(wr0, wr1, wr2, pivot_load, p_cp)
        g0, g1, g2 = mv(Rb, mx, my, mz)
        a0, a1, a2 = mtv(Ra, g0, g1, g2)
        b0, b1, b2 = mtv(Rb, g0, g1, g2)
        fa[0] = fa[1] = fa[2] = 0.0
        fb[0] = fb[1] = fb[2] = 0.0
        fa[3], fa[4], fa[5] = -a0, -a1, -a2
        fb[3], fb[4], fb[5] = b0, b1, b2
        outk[0], outk[1], outk[2] = wr0, wr1, wr2
        outk[3], outk[4], outk[5] = g0, g1, g2
        return
    ra0, ra1, ra2 = mv(Ra, conn[k, C_RA], conn[k, C_RA + 1], conn[k, C_RA + 2])
    rb0, rb1, rb2 = mv(Rb, conn[k, C_RB], conn[k, C_RB + 1], conn[k, C_RB + 2])
    # displacement and velocity of point a relative to point b, in frame-b axes
    d0, d1, d2 = mtv(Rb, P[ia, 0] + ra0 - P[ib, 0] - rb0, P[ia, 1] + ra1 - P[ib, 1] - rb1,
                     P[ia, 2] + ra2 - P[ib, 2] - rb2)
    ca0, ca1, ca2 = cross(W[ia, 0], W[ia, 1], W[ia, 2], ra0, ra1, ra2)
    cb0, cb1, cb2 = cross(W[ib, 0], W[ib, 1], W[ib, 2], rb0, rb1, rb2)
    v0, v1, v2 = mtv(Rb, V[ia, 0] + ca0 - V[ib, 0] - cb0, V[ia, 1] + ca1 - V[ib, 1] - cb1,
                     V[ia, 2] + ca2 - V[ib, 2] - cb2)
    if kind == KIND_PRIMARY:
        # axlebox (a) moving up compresses the spring set
        fx, fy, fz = primary_spring_set_force_nb(d0, d1, conn[k, C_D0] + d2, v0, v1, v2, p_prim)
    else:
        # car body (a) moving down compresses the side bearer; secondary damping [P Table 2]
        n, fx, fy = side_bearer_force_nb(-d2, v0, v1, p_sb)
        fz = -n + c_sec * v2
        fx += c_sec * v0
        fy += c_sec * v1
    # force on b in b's axes is (fx, fy, fz); a gets the opposite
    g0, g1, g2 = mv(Rb, fx, fy, fz)
    _generalized(Ra, ra0, ra1, ra2, -g0, -g1, -g2, fa)
    _generalized(Rb, rb0, rb1, rb2, g0, g1, g2, fb)
    outk[0], outk[1], outk[2] = d0, d1, d2
    outk[3], outk[4], outk[5] = fx, fy, fz


@njit(cache=True)
def _drive_force(idn, P, V, drive, trk, s0, ds, speed_s, speed_v, s_guess, fd):
    """Traction force on node idn along the track tangent (proportional speed control)."""
    buf = np.empty(N_TRACK_FIELDS)
    s = project_on_track(trk, s0, ds, P[idn, 0], P[idn, 1], s_guess, buf)
    ch, sh = math.cos(buf[T_HEAD]), math.sin(buf[T_HEAD])
    v_t = V[idn, 0] * ch + V[idn, 1] * sh
    v_target = np.interp(s, speed_s, speed_v)
    F = drive[1] * drive[2] * (v_target - v_t)
    F = max(-drive[3], min(drive[3], F))
    for j in range(6):
        fd[j] = 0.0
    fd[0] = F * ch
    fd[1] = F * sh
    return s, F


@njit(cache=True)
def suspension_forces(q, qt, qref, conn, p_prim, p_sb, p_cp, c_sec, pivot_load, drive, trk, s0, ds,
                      speed_s, speed_v, s_state, f, out):
    """Generalized forces of all suspension elements on the element's nodes (see module doc).

    ``conn`` (n_conn, N_CONN_COLS) connection table; ``drive`` = (node index, gain [1/s], mass
    [kg], force limit [N]); ``speed_s``, ``speed_v`` the speed profile (m, m/s); ``out`` receives
    per connection (deflection x, y, z, force x, y, z); ``s_state`` = (s of the driven node,
    drive force).
    """
    nn = qref.size // 6
    P = np.empty((nn, 3))
    RR = np.empty((nn, 3, 3))
    V = np.empty((nn, 3))
    W = np.empty((nn, 3))
    _states(q, qt, qref, P, RR, V, W)
    for j in range(f.size):
        f[j] = 0.0
    fa = np.empty(6)
    fb = np.empty(6)
    for k in range(conn.shape[0]):
        _connection(k, conn, P, RR, V, W, p_prim, p_sb, p_cp, c_sec, pivot_load, fa, fb, out[k])
        oa, ob = 6 * int(conn[k, C_A]), 6 * int(conn[k, C_B])
        for j in range(6):
            f[oa + j] += fa[j]
            f[ob + j] += fb[j]
    idn = int(drive[0])
    if idn >= 0:
        s, F = _drive_force(idn, P, V, drive, trk, s0, ds, speed_s, speed_v, s_state[0], fa)
        s_state[0] = s
        s_state[1] = F
        for j in range(6):
            f[6 * idn + j] += fa[j]


@njit(cache=True)
def suspension_jacobian(q, qt, qref, conn, node_ptr, node_conn, p_prim, p_sb, p_cp, c_sec, pivot_load,
                        drive, trk, s0, ds, speed_s, speed_v, s_state, f_ode2, f_ode2_t, J):
    """``J = −fODE2·∂f/∂q − fODE2_t·∂f/∂q̇`` of :func:`suspension_forces` by finite differences,
    re-evaluating only the connections of the perturbed node (CSR lists ``node_ptr``,
    ``node_conn``); rotation columns by local rotation increments (exudyn-notes.md pitfall 3)."""
    nn = qref.size // 6
    P = np.empty((nn, 3))
    RR = np.empty((nn, 3, 3))
    V = np.empty((nn, 3))
    W = np.empty((nn, 3))
    _states(q, qt, qref, P, RR, V, W)
    for a in range(J.shape[0]):
        for b in range(J.shape[1]):
            J[a, b] = 0.0
    nc = conn.shape[0]
    FA = np.empty((nc, 6))
    FB = np.empty((nc, 6))
    outk = np.empty(6)
    for k in range(nc):
        _connection(k, conn, P, RR, V, W, p_prim, p_sb, p_cp, c_sec, pivot_load, FA[k], FB[k], outk)
    fa = np.empty(6)
    fb = np.empty(6)
    fd0 = np.empty(6)
    fd1 = np.empty(6)
    idn = int(drive[0])
    if idn >= 0:
        _drive_force(idn, P, V, drive, trk, s0, ds, speed_s, speed_v, s_state[0], fd0)
    p0 = np.empty(3)
    v0 = np.empty(3)
    w0 = np.empty(3)
    R0 = np.empty((3, 3))
    for n in range(nn):
        p0[:] = P[n]
        R0[:, :] = RR[n]
        v0[:] = V[n]
        w0[:] = W[n]
        wl0 = mtv(R0, w0[0], w0[1], w0[2])
        for d in range(12):
            if d < 3:
                eps = FD_EPS[0]
                P[n, d] += eps
            elif d < 6:
                eps = FD_EPS[1]
                RR[n] = local_rotation(R0, d - 3, eps)
                W[n, 0], W[n, 1], W[n, 2] = mv(RR[n], wl0[0], wl0[1], wl0[2])
            elif d < 9:
                eps = FD_EPS[2]
                V[n, d - 6] += eps
            else:
                eps = FD_EPS[3]
                e0 = eps if d == 9 else 0.0
                e1 = eps if d == 10 else 0.0
                e2 = eps if d == 11 else 0.0
                W[n, 0], W[n, 1], W[n, 2] = mv(R0, wl0[0] + e0, wl0[1] + e1, wl0[2] + e2)
            fac = f_ode2 if d < 6 else f_ode2_t
            col = 6 * n + (d % 6)
            for m in range(node_ptr[n], node_ptr[n + 1]):
                k = node_conn[m]
                _connection(k, conn, P, RR, V, W, p_prim, p_sb, p_cp, c_sec, pivot_load, fa, fb, outk)
                oa, ob = 6 * int(conn[k, C_A]), 6 * int(conn[k, C_B])
                for r in range(6):
                    J[oa + r, col] -= fac * (fa[r] - FA[k, r]) / eps
                    J[ob + r, col] -= fac * (fb[r] - FB[k, r]) / eps
            if n == idn:
                _drive_force(idn, P, V, drive, trk, s0, ds, speed_s, speed_v, s_state[0], fd1)
                for r in range(6):
                    J[6 * n + r, col] -= fac * (fd1[r] - fd0[r]) / eps
            P[n] = p0
            RR[n] = R0
            V[n] = v0
            W[n] = w0
