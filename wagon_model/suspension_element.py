"""The suspension as one compiled Exudyn generic element (exudyn-notes.md, pitfall 10).

Python ``springForceUserFunction`` connectors are differentiated one by one by Exudyn and are slow,
so all nonlinear suspension laws of :mod:`wagon_model.suspension` are evaluated in ONE numba call
per right-hand-side evaluation, in an ``ObjectGenericODE2`` over the car body, the two bogie
frames, the four wheelsets and the eight axlebox pitch coordinates:

* primary: per axlebox two Y25 spring sets (nested springs with late inner engagement and bump
  stops, load-dependent lateral stiffness, Lenoir pendulum + shear longitudinal stiffness, Lenoir
  dry friction with stick), between an axlebox point and a frame point; deflections in the frame's axes,
  compression measured from the static deflection of the design load;
* secondary: per bogie two side bearers (preloaded spring pair with bump stop, friction plate
  with stick) and the centre-pivot friction moment with stick (the pivot's translations are an Exudyn spherical joint), plus
  the secondary damping of paper Table 2 at the side bearers;
* the traction/braking force that makes the car body follow the speed profile (a proportional
  speed controller along the track tangent; the locomotive's drawbar force).

Axleboxes in minimal coordinates. An axlebox sits on its axle journal and may only pitch about the
axle (the roller bearing), so it has ONE coordinate of its own, its pitch angle θ about the axle
measured from the horizontal. Its centre is the journal point ``p_ws + y_j·a`` (a: axle direction)
and its axes are the non-spinning axle frame ``e_x = a × e_z / |a × e_z|``, ``a``, ``e_x × a``
rotated by θ about ``a``; its angular velocity is ``ω_ws − (ω_ws·a)·a + θ̇·a``. The axlebox's
translational mass (and its roll/yaw inertia, made axisymmetric about the axle) is carried by the
wheelset body, its pitch inertia by this element's mass matrix. A spring force ``F`` at the
axlebox point ``r`` (from the journal) therefore acts on the wheelset as the force ``F`` and the
torque ``(y_j·a + r) × F`` minus its axial part, and on θ as the moment ``(r × F)·a``: the free
bearing passes no spin torque. Compared with 8 axlebox rigid bodies on ``ObjectJointGeneric``
bearings (40 constraint equations, the model's first form) this keeps the same 50 degrees of
freedom and removes every bearing constraint, which made the solver 2–3× slower.

Coordinate layout of the element: rigid nodes 0…6 (car body, frame 1, frame 2, wheelsets 1–4)
with 6 coordinates each ([displacement, rotation vector], q̇ = [velocity, local ω]), then the 8
pitch coordinates (axlebox 2 i + j: wheelset i, side j = 0 left, 1 right).

Friction with stick: each friction element (Lenoir shoe of a spring set, side-bearer plate,
pivot) is a spring in series with a slider (:func:`wagon_model.suspension.elastoplastic_2d_nb`);
the committed slider positions ``slider`` (n_conn, 3) are an input of every call, the returned
ones are written to ``out[:, O_SLIDER:O_SLIDER + 3]`` and committed by the model after each
converged step (:func:`commit_sliders`).

Force-law sign (wagon_model.suspension): the law returns the force with the sign of its cause, so
the body whose motion makes the deflection positive receives ``-F``.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from railwear.contact._kernel import kernel

from railwear.wagon_model.suspension import (centre_pivot_moment_nb, primary_spring_set_force_nb,
                                    side_bearer_force_nb)
from railwear.wagon_model.vec3 import cross, dot, mtv, mtvi, mv, mvi
from railwear.wagon_model.rotations import local_rotation_into, rotation_into
from railwear.wagon_model.track_arrays import N_TRACK_FIELDS, T_HEAD, project_on_track
from railwear.wagon_model.wheel_rail import FD_EPS, all_wheelsets

# connection table columns: node a (moves to make deflection positive; for a primary spring set
# the axlebox number 0…7), node b (reference frame), kind, attachment a (3; for a primary in the
# axlebox axes from the journal centre), attachment b (3), static deflection, wheelset node of the
# axlebox, lateral journal position in the wheelset axes [m]
C_A, C_B, C_KIND, C_RA, C_RB, C_D0, C_WS, C_JY = 0, 1, 2, 3, 6, 9, 10, 11
N_CONN_COLS = 12
#: per-connection output columns: deflection (3: for the pivot the relative rotation), force (3:
#: for the pivot the moment, global axes), the returned friction slider (3) and the friction
#: element's displacement (3) (primary: compression, lateral; side bearer: x, y; pivot: rotation)
O_DEFL, O_FORCE, O_SLIDER, O_FRICTION_X = 0, 3, 6, 9
N_OUT_COLS = 12
KIND_PRIMARY, KIND_SIDE_BEARER, KIND_PIVOT = 0, 1, 2
#: rigid nodes of the element (car body, 2 frames, 4 wheelsets) and axlebox pitch coordinates
N_RIGID, N_AXLEBOX = 7, 8
N_COORD = 6 * N_RIGID + N_AXLEBOX


@kernel
def _states(q, qt, qref, P, RR, V, W, TH, THD):
    """Positions, rotation matrices, velocities, global angular velocities of the rigid nodes;
    axlebox pitch angles and rates."""
    for i in range(P.shape[0]):
        o = 6 * i
        for j in range(3):
            P[i, j] = qref[o + j] + q[o + j]
            V[i, j] = qt[o + j]
        rotation_into(RR[i], qref[o + 3] + q[o + 3], qref[o + 4] + q[o + 4], qref[o + 5] + q[o + 5])
        W[i, 0], W[i, 1], W[i, 2] = mvi(RR, i, qt[o + 3], qt[o + 4], qt[o + 5])
    o = 6 * P.shape[0]
    for j in range(TH.size):
        TH[j] = qref[o + j] + q[o + j]
        THD[j] = qt[o + j]


@kernel
def _rel(RR, ib, ia, i, j):
    """Entry (i, j) of ``R_b^T R_a`` (a's axes in b's axes)."""
    return RR[ib, 0, i] * RR[ia, 0, j] + RR[ib, 1, i] * RR[ia, 1, j] + RR[ib, 2, i] * RR[ia, 2, j]


@kernel
def _generalized(RR, i, r0, r1, r2, F0, F1, F2, out):
    """Global force F and body-local torque (axes of node i) of F at lever r (global) into out[0:6]."""
    m0, m1, m2 = cross(r0, r1, r2, F0, F1, F2)
    l0, l1, l2 = mtvi(RR, i, m0, m1, m2)
    out[0], out[1], out[2] = F0, F1, F2
    out[3], out[4], out[5] = l0, l1, l2


@kernel
def axlebox_point(RR, P, V, W, iw, yj, theta, theta_d, r0, r1, r2):
    """Global position, velocity and lever from the journal of the axlebox point with local
    coordinates r (axlebox axes, from the journal centre) on wheelset node ``iw`` — see the
    module docstring. Returns (px, py, pz, vx, vy, vz, lx, ly, lz, ax, ay, az)."""
    a0, a1, a2 = RR[iw, 0, 1], RR[iw, 1, 1], RR[iw, 2, 1]
    # non-spinning axle frame: e_x = a × e_z (horizontal), e_z' = e_x × a
    x0, x1 = a1, -a0
    nx = math.sqrt(x0 * x0 + x1 * x1)
    x0, x1 = x0 / nx, x1 / nx
    z0, z1, z2 = cross(x0, x1, 0.0, a0, a1, a2)
    c, s = math.cos(theta), math.sin(theta)
    # pitch θ about a: e_x_ab = c·e_x − s·e_z', e_z_ab = s·e_x + c·e_z'
    l0 = r0 * (c * x0 - s * z0) + r1 * a0 + r2 * (s * x0 + c * z0)
    l1 = r0 * (c * x1 - s * z1) + r1 * a1 + r2 * (s * x1 + c * z1)
    l2 = r0 * (-s * z2) + r1 * a2 + r2 * (c * z2)
    # journal centre and its velocity
    j0, j1, j2 = yj * a0, yj * a1, yj * a2
    w0, w1, w2 = W[iw, 0], W[iw, 1], W[iw, 2]
    cj0, cj1, cj2 = cross(w0, w1, w2, j0, j1, j2)
    wa = dot(w0, w1, w2, a0, a1, a2)
    o0, o1, o2 = w0 + (theta_d - wa) * a0, w1 + (theta_d - wa) * a1, w2 + (theta_d - wa) * a2
    cl0, cl1, cl2 = cross(o0, o1, o2, l0, l1, l2)
    return (P[iw, 0] + j0 + l0, P[iw, 1] + j1 + l1, P[iw, 2] + j2 + l2,
            V[iw, 0] + cj0 + cl0, V[iw, 1] + cj1 + cl1, V[iw, 2] + cj2 + cl2, l0, l1, l2, a0, a1, a2)


@kernel
def _connection(k, conn, P, RR, V, W, TH, THD, p_prim, p_sb, p_cp, c_sec, pivot_load, slider, fa, fb, out, ko):
    """Generalized forces of connection k: on body a (fa[0:6], a wheelset for a primary spring
    set, whose axlebox pitch moment goes to fa[6]) and on frame b (fb); deflections, forces, the
    returned friction slider and the friction displacement into ``out[ko]`` (columns ``O_*``);
    ``slider[k]`` is the committed slider of its friction element. (Index-based access
    throughout: no array views in this hot path.)"""
    ib = int(conn[k, C_B])
    kind = int(conn[k, C_KIND])
    fa[6] = 0.0
    if kind == KIND_PIVOT:
        ia = int(conn[k, C_A])
        # relative rotation of a vs b in b's axes: axial vector of skew(R_b^T R_a) (= sin θ·n)
        r0 = 0.5 * (_rel(RR, ib, ia, 2, 1) - _rel(RR, ib, ia, 1, 2))
        r1 = 0.5 * (_rel(RR, ib, ia, 0, 2) - _rel(RR, ib, ia, 2, 0))
        r2 = 0.5 * (_rel(RR, ib, ia, 1, 0) - _rel(RR, ib, ia, 0, 1))
        mx, my, mz, z0, z1, z2 = centre_pivot_moment_nb(r0, r1, r2, slider[k, 0], slider[k, 1], slider[k, 2],
                                                        pivot_load, p_cp)
        g0, g1, g2 = mvi(RR, ib, mx, my, mz)
        a0, a1, a2 = mtvi(RR, ia, g0, g1, g2)
        b0, b1, b2 = mtvi(RR, ib, g0, g1, g2)
        fa[0] = fa[1] = fa[2] = 0.0
        fb[0] = fb[1] = fb[2] = 0.0
        fa[3], fa[4], fa[5] = -a0, -a1, -a2
        fb[3], fb[4], fb[5] = b0, b1, b2
        out[ko, 0], out[ko, 1], out[ko, 2] = r0, r1, r2
        out[ko, 3], out[ko, 4], out[ko, 5] = g0, g1, g2
        out[ko, 6], out[ko, 7], out[ko, 8] = z0, z1, z2
        out[ko, 9], out[ko, 10], out[ko, 11] = r0, r1, r2
        return
    rb0, rb1, rb2 = mvi(RR, ib, conn[k, C_RB], conn[k, C_RB + 1], conn[k, C_RB + 2])
    cb0, cb1, cb2 = cross(W[ib, 0], W[ib, 1], W[ib, 2], rb0, rb1, rb2)
    pb0, pb1, pb2 = P[ib, 0] + rb0, P[ib, 1] + rb1, P[ib, 2] + rb2
    vb0, vb1, vb2 = V[ib, 0] + cb0, V[ib, 1] + cb1, V[ib, 2] + cb2
    if kind == KIND_PRIMARY:
        iw = int(conn[k, C_WS])
        j = int(conn[k, C_A])
        yj = conn[k, C_JY]
        (pa0, pa1, pa2, va0, va1, va2, ra0, ra1, ra2,
         ax0, ax1, ax2) = axlebox_point(RR, P, V, W, iw, yj, TH[j], THD[j],
                                        conn[k, C_RA], conn[k, C_RA + 1], conn[k, C_RA + 2])
        ia = iw
    else:
        ia = int(conn[k, C_A])
        ra0, ra1, ra2 = mvi(RR, ia, conn[k, C_RA], conn[k, C_RA + 1], conn[k, C_RA + 2])
        ca0, ca1, ca2 = cross(W[ia, 0], W[ia, 1], W[ia, 2], ra0, ra1, ra2)
        pa0, pa1, pa2 = P[ia, 0] + ra0, P[ia, 1] + ra1, P[ia, 2] + ra2
        va0, va1, va2 = V[ia, 0] + ca0, V[ia, 1] + ca1, V[ia, 2] + ca2
    # displacement and velocity of point a relative to point b, in frame-b axes
    d0, d1, d2 = mtvi(RR, ib, pa0 - pb0, pa1 - pb1, pa2 - pb2)
    v0, v1, v2 = mtvi(RR, ib, va0 - vb0, va1 - vb1, va2 - vb2)
    if kind == KIND_PRIMARY:
        # axlebox (a) moving up compresses the spring set; Lenoir slider on (compression, lateral)
        dz = conn[k, C_D0] + d2
        fx, fy, fz, z0, z1 = primary_spring_set_force_nb(d0, d1, dz, v1, v2, slider[k, 0], slider[k, 1], p_prim)
        out[ko, 9], out[ko, 10] = dz, d1
    else:
        # car body (a) moving down compresses the side bearer; plate slider on (x, y);
        # secondary damping [P Table 2]
        n, fx, fy, z0, z1 = side_bearer_force_nb(-d2, d0, d1, slider[k, 0], slider[k, 1], p_sb)
        fz = -n + c_sec * v2
        fx += c_sec * v0
        fy += c_sec * v1
        out[ko, 9], out[ko, 10] = d0, d1
    out[ko, 6], out[ko, 7], out[ko, 8] = z0, z1, 0.0
    out[ko, 11] = 0.0
    # force on b in b's axes is (fx, fy, fz); a gets the opposite
    g0, g1, g2 = mvi(RR, ib, fx, fy, fz)
    _generalized(RR, ib, rb0, rb1, rb2, g0, g1, g2, fb)
    if kind == KIND_PRIMARY:
        # on the wheelset: -g at the journal + lever, torque without its axial part (free bearing);
        # the axial part pitches the axlebox
        yj = conn[k, C_JY]
        m0, m1, m2 = cross(ra0, ra1, ra2, -g0, -g1, -g2)
        m_ax = dot(m0, m1, m2, ax0, ax1, ax2)
        t0, t1, t2 = cross(yj * ax0, yj * ax1, yj * ax2, -g0, -g1, -g2)
        t0, t1, t2 = t0 + m0 - m_ax * ax0, t1 + m1 - m_ax * ax1, t2 + m2 - m_ax * ax2
        l0, l1, l2 = mtvi(RR, ia, t0, t1, t2)
        fa[0], fa[1], fa[2] = -g0, -g1, -g2
        fa[3], fa[4], fa[5] = l0, l1, l2
        fa[6] = m_ax
    else:
        _generalized(RR, ia, ra0, ra1, ra2, -g0, -g1, -g2, fa)
    out[ko, 0], out[ko, 1], out[ko, 2] = d0, d1, d2
    out[ko, 3], out[ko, 4], out[ko, 5] = fx, fy, fz


@kernel
def _offsets(k, conn):
    """Offsets in the element's coordinates of body a, of the pitch coordinate (−1: none) and
    of frame b of connection k."""
    ob = 6 * int(conn[k, C_B])
    if int(conn[k, C_KIND]) == KIND_PRIMARY:
        return 6 * int(conn[k, C_WS]), 6 * N_RIGID + int(conn[k, C_A]), ob
    return 6 * int(conn[k, C_A]), -1, ob


@kernel
def _interp(x, xp, fp):
    """``np.interp`` for a scalar x (clamped at the ends; xp increasing), allocation-free."""
    n = xp.size
    if x <= xp[0]:
        return fp[0]
    if x >= xp[n - 1]:
        return fp[n - 1]
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    return fp[lo] + (fp[hi] - fp[lo]) / (xp[hi] - xp[lo]) * (x - xp[lo])


@kernel
def _drive_force(idn, P, V, drive, trk, s0, ds, speed_s, speed_v, s_guess, fd, buf):
    """Traction force on node idn along the track tangent (proportional speed control); ``buf``
    (N_TRACK_FIELDS,) scratch."""
    s = project_on_track(trk, s0, ds, P[idn, 0], P[idn, 1], s_guess, buf)
    ch, sh = math.cos(buf[T_HEAD]), math.sin(buf[T_HEAD])
    v_t = V[idn, 0] * ch + V[idn, 1] * sh
    v_target = _interp(s, speed_s, speed_v)
    F = drive[1] * drive[2] * (v_target - v_t)
    F = max(-drive[3], min(drive[3], F))
    for j in range(6):
        fd[j] = 0.0
    fd[0] = F * ch
    fd[1] = F * sh
    return s, F


@njit(cache=True)
def _alloc(qref):
    nn = N_RIGID
    return (np.empty((nn, 3)), np.empty((nn, 3, 3)), np.empty((nn, 3)), np.empty((nn, 3)),
            np.empty(N_AXLEBOX), np.empty(N_AXLEBOX))


class SuspensionData(NamedTuple):
    """What the suspension kernels read and never write (SI; module doc for the tables)."""

    qref: np.ndarray        #: reference coordinates of the element's nodes
    conn: np.ndarray        #: (n_conn, N_CONN_COLS) connection table
    p_prim: np.ndarray      #: primary spring-set parameters (``P_*``)
    p_sb: np.ndarray        #: side-bearer parameters
    p_cp: np.ndarray        #: centre-pivot parameters
    c_sec: float            #: secondary lateral damping [N·s/m]
    pivot_load: np.ndarray  #: static centre-pivot loads [N]
    drive: np.ndarray       #: (node index, gain [1/s], mass [kg], force limit [N]); node −1: no drive
    speed_s: np.ndarray     #: speed profile: arc lengths [m] ...
    speed_v: np.ndarray     #: ... and speeds [m/s]
    node_ptr: np.ndarray    #: CSR: per element node (rigid 0…6, pitch 7…14) ...
    node_conn: np.ndarray   #: ... the connections that involve it (:func:`connection_nodes`)
    #: (n_sleeper_coords, 2) the sleepers' ballast stiffness [N/m, N m/rad] and damping [N s/m,
    #: N m s/rad] per coordinate of a discrete track (lateral, vertical, roll of each); (0, 2) on
    #: a rigid track
    ballast: np.ndarray


class SuspensionBuffers(NamedTuple):
    """The committed state a suspension call reads, and what it writes."""

    s_state: np.ndarray     #: (3,) s of the driven node [m], drive force [N] (written), s of the last converged step [m] (read)
    slider: np.ndarray      #: (n_conn, 3) committed friction sliders (read; the model commits ``out``'s)
    f: np.ndarray           #: generalized forces on the element's coordinates (written)
    out: np.ndarray         #: (n_conn, N_OUT_COLS) per connection the columns ``O_*`` (written)


@njit(cache=True)
def suspension_forces(q, qt, sus, trk, s0, ds, buf_io):
    """Generalized forces of all suspension elements on the element's coordinates (module doc)
    into ``buf_io.f``: ``sus`` a :class:`SuspensionData`, ``trk``, ``s0`` [m], ``ds`` [m] the
    packed track (for the drive), ``buf_io`` a :class:`SuspensionBuffers` (the returned sliders
    in ``out`` are committed by the model after a converged step, as is ``s_state[2]``, the
    drive's projection start)."""
    qref, conn, p_prim, p_sb, p_cp, c_sec, pivot_load, drive, speed_s, speed_v, _, _, _ = sus
    s_state, slider, f, out = buf_io
    P, RR, V, W, TH, THD = _alloc(qref)
    _states(q, qt, qref, P, RR, V, W, TH, THD)
    for j in range(f.size):
        f[j] = 0.0
    fa = np.empty(7)
    fb = np.empty(6)
    buf = np.empty(N_TRACK_FIELDS)
    for k in range(conn.shape[0]):
        _connection(k, conn, P, RR, V, W, TH, THD, p_prim, p_sb, p_cp, c_sec, pivot_load, slider, fa, fb, out, k)
        oa, op, ob = _offsets(k, conn)
        for j in range(6):
            f[oa + j] += fa[j]
            f[ob + j] += fb[j]
        if op >= 0:
            f[op] += fa[6]
    idn = int(drive[0])
    if idn >= 0:
        s, F = _drive_force(idn, P, V, drive, trk, s0, ds, speed_s, speed_v, s_state[2], fa, buf)
        s_state[0] = s
        s_state[1] = F
        for j in range(6):
            f[6 * idn + j] += fa[j]


@njit(cache=True)
def suspension_jacobian(q, qt, sus, trk, s0, ds, s_state, slider, f_ode2, f_ode2_t, J):
    """``J = −fODE2·∂f/∂q − fODE2_t·∂f/∂q̇`` of :func:`suspension_forces` by finite differences,
    re-evaluating only the connections of the perturbed node (CSR lists ``node_ptr``,
    ``node_conn`` over the rigid nodes 0…6 and the pitch coordinates 7…14); rotation columns by
    local rotation increments (exudyn-notes.md pitfall 3); the friction sliders stay at their
    committed values, so a sticking element contributes its stick stiffness. Arguments as
    :func:`suspension_forces`; ``s_state``, ``slider`` the committed state (read only)."""
    qref, conn, p_prim, p_sb, p_cp, c_sec, pivot_load, drive, speed_s, speed_v, node_ptr, node_conn, _ = sus
    P, RR, V, W, TH, THD = _alloc(qref)
    _states(q, qt, qref, P, RR, V, W, TH, THD)
    for a in range(J.shape[0]):
        for b in range(J.shape[1]):
            J[a, b] = 0.0
    nc = conn.shape[0]
    FA = np.empty((nc, 7))
    FB = np.empty((nc, 6))
    outk = np.empty((1, N_OUT_COLS))
    for k in range(nc):
        _connection(k, conn, P, RR, V, W, TH, THD, p_prim, p_sb, p_cp, c_sec, pivot_load, slider, FA[k], FB[k], outk, 0)
    fa = np.empty(7)
    fb = np.empty(6)
    fd0 = np.empty(6)
    fd1 = np.empty(6)
    buf = np.empty(N_TRACK_FIELDS)
    idn = int(drive[0])
    if idn >= 0:
        _drive_force(idn, P, V, drive, trk, s0, ds, speed_s, speed_v, s_state[2], fd0, buf)
    p0 = np.empty(3)
    v0 = np.empty(3)
    w0 = np.empty(3)
    R0 = np.empty((3, 3))
    for n in range(N_RIGID + N_AXLEBOX):
        rigid = n < N_RIGID
        nd = 12 if rigid else 2
        if rigid:
            for j in range(3):
                p0[j], v0[j], w0[j] = P[n, j], V[n, j], W[n, j]
                for c in range(3):
                    R0[j, c] = RR[n, j, c]
            wl0 = mtv(R0, w0[0], w0[1], w0[2])
        else:
            jb = n - N_RIGID
            th0, thd0 = TH[jb], THD[jb]
        for d in range(nd):
            if rigid:
                if d < 3:
                    eps = FD_EPS[0]
                    P[n, d] += eps
                elif d < 6:
                    eps = FD_EPS[1]
                    local_rotation_into(R0, d - 3, eps, RR[n])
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
            else:
                if d == 0:
                    eps = FD_EPS[1]
                    TH[jb] = th0 + eps
                    fac = f_ode2
                else:
                    eps = FD_EPS[3]
                    THD[jb] = thd0 + eps
                    fac = f_ode2_t
                col = 6 * N_RIGID + jb
            for m in range(node_ptr[n], node_ptr[n + 1]):
                k = node_conn[m]
                _connection(k, conn, P, RR, V, W, TH, THD, p_prim, p_sb, p_cp, c_sec, pivot_load, slider, fa, fb, outk, 0)
                oa, op, ob = _offsets(k, conn)
                for r in range(6):
                    J[oa + r, col] -= fac * (fa[r] - FA[k, r]) / eps
                    J[ob + r, col] -= fac * (fb[r] - FB[k, r]) / eps
                if op >= 0:
                    J[op, col] -= fac * (fa[6] - FA[k, 6]) / eps
            if n == idn:
                _drive_force(idn, P, V, drive, trk, s0, ds, speed_s, speed_v, s_state[2], fd1, buf)
                for r in range(6):
                    J[6 * n + r, col] -= fac * (fd1[r] - fd0[r]) / eps
            if rigid:
                for j in range(3):
                    P[n, j], V[n, j], W[n, j] = p0[j], v0[j], w0[j]
                    for c in range(3):
                        RR[n, j, c] = R0[j, c]
            else:
                TH[jb] = th0
                THD[jb] = thd0


@njit(cache=True)
def commit_sliders(out, slider):
    """Commit the friction sliders returned by the last force evaluation (the converged state of
    the step): ``slider ← out[:, O_SLIDER:O_SLIDER + 3]``."""
    for k in range(slider.shape[0]):
        for j in range(3):
            slider[k, j] = out[k, O_SLIDER + j]


def connection_nodes(conn: np.ndarray) -> list[list[int]]:
    """Per element node (rigid 0…6, then pitch 7…14) the connections that involve it."""
    lists = [[] for _ in range(N_RIGID + N_AXLEBOX)]
    for k in range(conn.shape[0]):
        nodes = {int(conn[k, C_B])}
        if int(conn[k, C_KIND]) == KIND_PRIMARY:
            nodes |= {int(conn[k, C_WS]), N_RIGID + int(conn[k, C_A])}
        else:
            nodes.add(int(conn[k, C_A]))
        for n in nodes:
            lists[n].append(k)
    return lists


@njit(cache=True)
def element_forces(q, qt, sus, sus_io, contact, contact_io):
    """The whole generic element of the wagon model in one compiled call: the suspension
    (:func:`suspension_forces`; ``sus`` a :class:`SuspensionData`, ``sus_io`` a
    :class:`SuspensionBuffers`, whose ``f`` receives the element's forces) plus the eight
    wheel–rail contacts (:func:`wagon_model.wheel_rail.all_wheelsets`; ``contact`` a
    :class:`~wagon_model.wheel_rail.ContactData`, ``contact_io`` its
    :class:`~wagon_model.wheel_rail.ContactBuffers`) on the wheelset coordinates 18…41; on a
    discrete track (``q.size > N_COORD``) the sleeper coordinates follow from N_COORD on and get
    the rails' reactions and their ballast springs and dampers, ``−k·q − d·q̇`` (``sus.ballast``)."""
    suspension_forces(q, qt, sus, contact.trk, contact.s0, contact.ds, sus_io)
    f, f_ws, ft = sus_io.f, contact_io.f, contact_io.ft
    a, b = 6 * 3, 6 * N_RIGID
    if q.size > N_COORD:
        all_wheelsets(q[a:b], qt[a:b], contact, contact_io, q[N_COORD:], qt[N_COORD:])
        ballast = sus.ballast
        for j in range(ft.size):
            f[N_COORD + j] += ft[j] - ballast[j, 0] * q[N_COORD + j] - ballast[j, 1] * qt[N_COORD + j]
    else:
        rigid_track = np.zeros(ft.size)
        all_wheelsets(q[a:b], qt[a:b], contact, contact_io, rigid_track, rigid_track)
    for j in range(b - a):
        f[a + j] += f_ws[j]
