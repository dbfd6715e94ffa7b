"""The wheel–rail force element: all wheels of all wheelsets in one compiled call.

For every wheelset the kernel (numba) does, per right-hand-side evaluation:

1. projects the wheelset centre onto the track centre line (Newton on the arc length ``s``) and
   builds the track frame ``(t, n', u')`` there: tangent, lateral (left) and up, rotated by the
   track cant angle (superelevation, right rail higher for ``cant > 0``);
2. expresses the wheelset pose in that frame: lateral ``y``, height ``z``, roll (about ``t``) and
   yaw;
3. per wheel looks up its side of the rigid contact table (:class:`contact.geometry.ContactTable`,
   built at zero roll: :func:`wagon_model.contact_tables.pack_table`) at the wheel's own lateral
   position relative to its rail (lateral rail irregularity subtracted, plus r₀·roll), and for
   every tabulated contact point (tread, flange root, flange) computes the elastic normal
   penetration from the wheelset's height above the wheel's touching height, the point's gap
   and roll coefficient, and the vertical rail irregularity;
4. normal force: Hertz ``N = (δ/δ₁)^{3/2}`` with the table's curvatures (δ₁ = approach at 1 N,
   semi-axes ``a = a₁N^{1/3}``, ``b = b₁N^{1/3}``) plus the contact damping ``c_n·δ̇`` (paper
   Table 2: 10 kNs/m), never negative;
5. creepages from the rigid-body velocity of the wheel material point at the contact
   (ξ, η along the rolling and lateral contact-plane directions, spin ω·n, all divided by the
   forward speed), and the creep forces of :func:`contact.creep_law.creep_forces_nb` (a FaStrip
   table);
6. sums forces and moments per wheelset: global force and body-local torque, the generalized
   forces of an Exudyn ``NodeRigidBodyRotVecLG`` node (``exudyn-notes.md``).

The per-wheel results of the last call (normal force, creepages, semi-axes, contact positions,
contact angle, forces) are written to a record buffer for the wear model's contact samples.

The inputs come packed by :mod:`wagon_model.contact_tables` (the contact tables and their lookup)
and :mod:`wagon_model.track_arrays` (the track, uniform in ``s``); the node rotations are
:mod:`wagon_model.rotations`.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from railwear.contact._kernel import kernel
from railwear.contact.creep_law import creep_forces_nb
from railwear.contact.geometry import MAX_CONTACTS
from railwear.wagon_model.contact_tables import (F_A1, F_B1, F_D1, F_DELTA, F_GAP, F_LEVER, F_RADIUS, F_RAIL_Y,
                                                F_VALID, F_WEIGHT, F_WHEEL_Y, N_TAB_FIELDS, _table_lookup)
from railwear.wagon_model.rotations import local_rotation_into, node_pose, rotation_into, rotation_vector
from railwear.wagon_model.track_arrays import (N_TRACK_FIELDS, T_CANT, T_HEAD, T_INCL, T_X, T_Y, T_YL, T_YR, T_ZL,
                                              T_ZR, project_on_track)
from railwear.wagon_model.vec3 import cross, dot, mtv, mv

# -- parameter vector ----------------------------------------------------------------------------
P_MU, P_G, P_NU, P_DAMP, P_R0, P_B0, P_VMIN = range(7)
N_PAR = 7
# -- record per wheel and contact slot ------------------------------------------------------------
(R_VALID, R_N, R_XI, R_ETA, R_SPIN, R_A, R_B, R_WHEEL_Y, R_RAIL_Y, R_DELTA, R_FX, R_FY, R_SPEED,
 R_PEN, R_S, R_YREL, R_YAW, R_FLAT, R_FVERT, R_CLEAR) = range(20)
N_REC = 20
REC_NAMES = ("valid", "normal_force", "creepage_x", "creepage_y", "spin", "semi_axis_a",
             "semi_axis_b", "wheel_y", "rail_y", "contact_angle", "fx", "fy", "speed",
             "penetration", "s", "y_rel", "yaw_rel", "force_lateral_track", "force_vertical_track",
             "wheel_clearance")
#: ``wheel_clearance`` is per wheel (the same in its three slots): the smallest vertical clearance
#: [m] between the wheel and its rail over the tabulated contact points, negative while loaded (the
#: Hertz approach); max(0, clearance) is the wheel lift ΔZ of EN 14363

#: a loaded contact point this far towards the flange tip [m] (S1002 tip at -55 mm) means the wheel
#: is climbing the rail: the run stops with a DerailmentError [A]
FLANGE_CLIMB_Y = -50e-3


def parameters(mu=0.35, shear_modulus=82e9, poisson=0.28, contact_damping=10e3, nominal_radius=0.46,
               datum_offset=0.75, v_min=0.5) -> np.ndarray:
    """Parameter vector of the kernel (SI): μ, G, ν, contact damping, r0, datum offset, v_min."""
    p = np.zeros(N_PAR)
    p[P_MU], p[P_G], p[P_NU], p[P_DAMP] = mu, shear_modulus, poisson, contact_damping
    p[P_R0], p[P_B0], p[P_VMIN] = nominal_radius, datum_offset, v_min
    return p



class ContactData(NamedTuple):
    """What the wheel–rail kernels read and never write (SI): built once per model, the arrays
    updated in place when the profiles wear (:meth:`WheelRailElement.update_tables`)."""

    qref: np.ndarray      #: (6 n_ws,) reference coordinates of the wheelset nodes
    trk: np.ndarray       #: packed track (:func:`wagon_model.track_arrays.pack_track`)
    s0: float             #: its first arc length [m]
    ds: float             #: its spacing [m]
    fields: np.ndarray    #: (n_ws, n_incl, n_y, 2, MAX_CONTACTS, N_TAB_FIELDS) packed contact tables
    rigid: np.ndarray     #: (n_ws, n_incl, n_y, 2) their rigid-contact columns
    ty0: float            #: the tables' first lateral position [m]
    tdy: float            #: their spacing [m]
    par: np.ndarray       #: kernel parameters (:func:`parameters`)
    ct: np.ndarray        #: creep table (:func:`contact.creep_law.creep_table`)


class ContactBuffers(NamedTuple):
    """What a force call of :func:`all_wheelsets` reads of the committed state and writes."""

    s_guess: np.ndarray   #: (n_ws,) arc lengths of the last converged step [m], the projection's start (read)
    s_state: np.ndarray   #: (n_ws,) this call's arc lengths [m] (written)
    f: np.ndarray         #: (6 n_ws,) forces: global force and body-local torque per node [N, N·m] (written)
    rec: np.ndarray       #: (n_ws, 2, MAX_CONTACTS, N_REC) the record (written)
    status: np.ndarray    #: (n_ws,) int64, 0 or the wheelset's table-range code (written)
    ft: np.ndarray        #: (3 n_ws,) forces on the sleepers (written; zeros on a rigid track)


#: rows of the ``vals`` and length of the ``zr`` scratch of :func:`wheelset_forces`
SCRATCH_ROWS, SCRATCH_Z = 2 * MAX_CONTACTS, 2


@kernel
def wheelset_forces(p, R, v, w_loc, s_guess, trk, s0, ds, fields, rigid, ty0, tdy, par, ct, f_out, rec,
                    buf, vals, zr, ts):
    """Contact forces of one wheelset (both wheels), see the module docstring.

    ``p`` (3,) position, ``R`` (3, 3) rotation matrix, ``v`` (3,) velocity, ``w_loc`` (3,) local
    angular velocity. Writes the global force (3,) and the body-local torque (3,) into
    ``f_out[0:6]`` and per wheel and slot the record ``rec[2, MAX_CONTACTS, N_REC]``. The table
    is the wheelset's own (its left and right wheel profiles may differ, e.g. worn). ``buf``,
    ``vals``, ``zr`` are scratch arrays (N_TRACK_FIELDS,), (SCRATCH_ROWS, N_TAB_FIELDS), (SCRATCH_Z,).
    ``fields``/``rigid`` hold one table per rail inclination (K, …), chosen by ``T_INCL``.
    ``ts`` (6,): the state of the sleeper under the wheelset (discrete track: lateral and
    vertical displacement [m] and roll [rad] in the canted track frame, then their rates; zeros
    for a rigid track); the rails move with it, and the force and roll moment on it (the rails'
    reaction, about the track centre line at rail level) go to ``f_out[6:9]``.
    Returns the arc length ``s`` and a status (0 ok, 1 outside the table range).
    """
    s = project_on_track(trk, s0, ds, p[0], p[1], s_guess, buf)
    ch, sh = math.cos(buf[T_HEAD]), math.sin(buf[T_HEAD])
    # cant > 0: right rail higher, i.e. a right-handed roll of -cant about the tangent
    th = -buf[T_CANT]
    ct_, st_ = math.cos(th), math.sin(th)
    t0, t1, t2 = ch, sh, 0.0
    nl0, nl1, nl2 = -ct_ * sh, ct_ * ch, st_             # lateral (left), canted
    up0, up1, up2 = st_ * sh, -st_ * ch, ct_             # up, canted
    d0, d1, d2 = p[0] - buf[T_X], p[1] - buf[T_Y], p[2]
    # position relative to the rails, which move with the sleeper
    y_rel = dot(d0, d1, d2, nl0, nl1, nl2) - ts[0]
    z_rel = dot(d0, d1, d2, up0, up1, up2) - ts[1]
    ax0, ax1, ax2 = R[0, 1], R[1, 1], R[2, 1]           # axle direction (local y)
    a_t = dot(ax0, ax1, ax2, t0, t1, t2)
    a_n = dot(ax0, ax1, ax2, nl0, nl1, nl2)
    a_u = dot(ax0, ax1, ax2, up0, up1, up2)
    roll = math.asin(max(-1.0, min(1.0, a_u))) - ts[2]
    yaw = math.atan2(-a_t, a_n)
    tan_yaw = math.tan(yaw)
    # wheel "up" perpendicular to the axle (no spin)
    uw0, uw1, uw2 = up0 - a_u * ax0, up1 - a_u * ax1, up2 - a_u * ax2
    nrm = math.sqrt(uw0 * uw0 + uw1 * uw1 + uw2 * uw2)
    uw0, uw1, uw2 = uw0 / nrm, uw1 / nrm, uw2 / nrm
    w0, w1, w2 = mv(R, w_loc[0], w_loc[1], w_loc[2])
    V = dot(v[0], v[1], v[2], t0, t1, t2)
    Vn = max(abs(V), par[P_VMIN])
    mu, G, nu, cdamp, b0, r0 = par[P_MU], par[P_G], par[P_NU], par[P_DAMP], par[P_B0], par[P_R0]
    F0 = F1 = F2 = 0.0
    M0 = M1 = M2 = 0.0
    T0 = T1 = T2 = 0.0     # on the sleeper: lateral, vertical force, roll moment
    status = 0
    vt, zt = vals, zr            # the looked-up slot values
    # rail inclination: table k, or on a ramp between two inclinations the forces of tables k
    # and k+1 blended with weights 1 - w, w (the points of the nearer one are recorded)
    n_tab = fields.shape[0]
    u_incl = buf[T_INCL]
    k_tab = min(max(int(math.floor(u_incl)), 0), n_tab - 1)
    w_tab = u_incl - k_tab if k_tab + 1 < n_tab else 0.0
    n_blend = 2 if w_tab > 1e-12 else 1
    # the roll's shift of a wheel's reading point and lift, once per wheelset (below)
    c_roll = 1.0 - math.cos(roll)
    y_roll, z_roll = r0 * math.sin(roll), r0 * c_roll
    for side in range(2):
        sgn = 1.0 if side == 0 else -1.0
        y_irr = buf[T_YL] if side == 0 else buf[T_YR]
        z_irr = buf[T_ZL] if side == 0 else buf[T_ZR]
        # the table is at zero roll: a roll φ has moved the wheel's nominal rolling-circle point
        # (b₀ from the centre, r₀ below it) sideways by r₀·sin φ − s·b₀·(1 − cos φ) and up by
        # s·b₀·sin φ + r₀·(1 − cos φ); the lift enters through each point's roll coefficient
        # (contact_tables.pack_table), the second-order terms as they are (13 µm sideways, 8 µm
        # up at 6 mrad: 37 µm of clearance at the flange) [A]
        yw = y_rel - y_irr + y_roll - sgn * b0 * c_roll
        clearance = np.inf
        for q in range(MAX_CONTACTS):
            for j in range(N_REC):
                rec[side, q, j] = 0.0
        for it in range(n_blend):
            kt = k_tab + it
            wt = 1.0 if n_blend == 1 else (1.0 - w_tab if it == 0 else w_tab)
            dominant = n_blend == 1 or (it == 0) == (w_tab < 0.5)     # its points are recorded
            if not _table_lookup(fields[kt], rigid[kt], ty0, tdy, side, yw, vt, zt):
                status = 1
            for e in range(vt.shape[0]):
                if vt[e, F_VALID] < 0.5 or vt[e, F_WEIGHT] <= 0.0:
                    continue
                # entry e belongs to slot q; of a slot shared by two points the heavier is recorded
                q = e % MAX_CONTACTS
                o = e + MAX_CONTACTS if e < MAX_CONTACTS else e - MAX_CONTACTS
                own = vt[o, F_VALID] < 0.5 or (vt[e, F_WEIGHT] > vt[o, F_WEIGHT] if e < MAX_CONTACTS
                                                else vt[e, F_WEIGHT] >= vt[o, F_WEIGHT])
                roll_coef = vt[e, F_LEVER]
                delta_t = vt[e, F_DELTA] + sgn * roll
                cd, sd = math.cos(delta_t), math.sin(delta_t)
                dz = (z_rel - zt[0]) + roll * roll_coef + z_roll
                if dominant:
                    clearance = min(clearance, dz + vt[e, F_GAP] - z_irr)
                pen = (-dz - vt[e, F_GAP] + z_irr) * cd
                if pen <= 0.0:
                    continue
                # contact frame: normal into the wheel, lateral in the contact plane
                nc0, nc1, nc2 = cd * up0 - sgn * sd * nl0, cd * up1 - sgn * sd * nl1, cd * up2 - sgn * sd * nl2
                lc0, lc1, lc2 = cd * nl0 + sgn * sd * up0, cd * nl1 + sgn * sd * up1, cd * nl2 + sgn * sd * up2
                r_c = vt[e, F_RADIUS]
                # a yawed wheel touches its rail where the wheel's outward normal (cos δ along
                # the radius at wheel angle θ, sin δ along the axle) has no component along the
                # track tangent: sin θ = ±tan δ·tan ψ, so the point lies x = ±r·tan δ·tan ψ ahead
                # of the axle (left wheel +): the flange of a wheel with a positive angle of
                # attack touches ahead (test_contact_point_lead_of_a_yawed_wheel)
                x_sh = sgn * r_c * math.tan(delta_t) * tan_yaw
                Yw = sgn * (b0 + vt[e, F_WHEEL_Y])
                rr0 = Yw * ax0 - r_c * uw0 + x_sh * t0
                rr1 = Yw * ax1 - r_c * uw1 + x_sh * t1
                rr2 = Yw * ax2 - r_c * uw2 + x_sh * t2
                c0, c1, c2 = cross(w0, w1, w2, rr0, rr1, rr2)
                # slip velocity: wheel point minus rail point (sleeper translation and roll)
                vr_n, vr_u = ts[3], ts[4] + ts[5] * Yw
                vp0 = v[0] + c0 - vr_n * nl0 - vr_u * up0
                vp1 = v[1] + c1 - vr_n * nl1 - vr_u * up1
                vp2 = v[2] + c2 - vr_n * nl2 - vr_u * up2
                pen_dot = -dot(vp0, vp1, vp2, nc0, nc1, nc2)
                n_el = (pen / vt[e, F_D1]) ** 1.5
                N = vt[e, F_WEIGHT] * (n_el + cdamp * pen_dot)
                if N <= 0.0:
                    continue
                scale = n_el ** (1.0 / 3.0)
                a = max(vt[e, F_A1] * scale, 1e-6)
                b = max(vt[e, F_B1] * scale, 1e-6)
                xi = dot(vp0, vp1, vp2, t0, t1, t2) / Vn
                eta = dot(vp0, vp1, vp2, lc0, lc1, lc2) / Vn
                phi = dot(w0, w1, w2, nc0, nc1, nc2) / Vn
                fx, fy, mz = creep_forces_nb(ct, a, b, N, xi, eta, phi, mu, G, nu)
                Fc0 = fx * t0 + fy * lc0 + N * nc0
                Fc1 = fx * t1 + fy * lc1 + N * nc1
                Fc2 = fx * t2 + fy * lc2 + N * nc2
                f_lat = dot(Fc0, Fc1, Fc2, nl0, nl1, nl2)
                f_up = dot(Fc0, Fc1, Fc2, up0, up1, up2)
                F0 += wt * Fc0
                F1 += wt * Fc1
                F2 += wt * Fc2
                T0 -= wt * f_lat
                T1 -= wt * f_up
                T2 -= wt * Yw * f_up
                m0, m1, m2 = cross(rr0, rr1, rr2, Fc0, Fc1, Fc2)
                M0 += wt * (m0 + mz * nc0)
                M1 += wt * (m1 + mz * nc1)
                M2 += wt * (m2 + mz * nc2)
                if not (dominant and own):
                    continue
                rec[side, q, R_VALID] = 1.0
                rec[side, q, R_N] = N
                rec[side, q, R_XI] = xi
                rec[side, q, R_ETA] = eta
                rec[side, q, R_SPIN] = phi
                rec[side, q, R_A] = a
                rec[side, q, R_B] = b
                rec[side, q, R_WHEEL_Y] = vt[e, F_WHEEL_Y]
                rec[side, q, R_RAIL_Y] = vt[e, F_RAIL_Y]
                rec[side, q, R_DELTA] = vt[e, F_DELTA]
                rec[side, q, R_FX] = fx
                rec[side, q, R_FY] = fy
                rec[side, q, R_SPEED] = V
                rec[side, q, R_PEN] = pen
                rec[side, q, R_S] = s
                rec[side, q, R_YREL] = y_rel
                rec[side, q, R_YAW] = yaw
                rec[side, q, R_FLAT] = f_lat
                rec[side, q, R_FVERT] = f_up
        for q in range(MAX_CONTACTS):
            rec[side, q, R_CLEAR] = clearance
    Ml0, Ml1, Ml2 = mtv(R, M0, M1, M2)
    f_out[0], f_out[1], f_out[2] = F0, F1, F2
    f_out[3], f_out[4], f_out[5] = Ml0, Ml1, Ml2
    f_out[6], f_out[7], f_out[8] = T0, T1, T2
    return s, status



@njit(cache=True)
def all_wheelsets(q, qt, data, io, tq, tqt):
    """Forces on ``n_ws`` wheelset nodes into ``io.f``; ``q``/``qt`` are the concatenated
    6-coordinate blocks of the nodes (``data.qref`` their reference coordinates), ``data`` a
    :class:`ContactData`, ``io`` a :class:`ContactBuffers`. The projection onto the track starts
    from ``io.s_guess``, the arc lengths of the last converged step, and ``io.s_state`` receives
    this call's. The guess is read only, so that a force evaluation depends on the state alone: a
    diverged Newton iterate (positions of 1e16 m) must not leave its arc length behind as the
    start of the retried, smaller step (the model commits ``s_state`` into ``s_guess`` after each
    converged step). ``tq``/``tqt`` (3 n_ws): the sleepers' (lateral, vertical, roll) coordinates
    and rates (zeros for a rigid track); ``io.ft`` receives the forces on them."""
    qref, trk, s0, ds, fields, rigid, ty0, tdy, par, ct = data
    s_guess, s_state, f, rec, status, ft = io
    n_ws = s_guess.size
    p = np.empty(3)
    v = np.empty(3)
    wl = np.empty(3)
    fo = np.empty(9)
    ts = np.empty(6)
    buf = np.empty(N_TRACK_FIELDS)
    vals = np.empty((SCRATCH_ROWS, N_TAB_FIELDS))
    zr = np.empty(SCRATCH_Z)
    R = np.empty((3, 3))
    for i in range(n_ws):
        o = 6 * i
        node_pose(q, qt, qref, i, p, v, wl, R)
        for j in range(3):
            ts[j] = tq[3 * i + j]
            ts[3 + j] = tqt[3 * i + j]
        s, st = wheelset_forces(p, R, v, wl, s_guess[i], trk, s0, ds, fields[i], rigid[i], ty0, tdy,
                                par, ct, fo, rec[i], buf, vals, zr, ts)
        s_state[i] = s
        status[i] = st
        for j in range(6):
            f[o + j] = fo[j]
        for j in range(3):
            ft[3 * i + j] = fo[6 + j]



@njit(cache=True)
def remove_spin(q, qt, offsets, qref):
    """Turn each wheelset back about its axle by its spin angle, in place.

    The wheelset and its contact are axisymmetric, so the spin angle is not physics; but the
    Jacobian of a ``NodeRigidBodyRotVecLG`` node is taken in its body axes, which turn by V/r0·h
    (0.15 rad at 50 km/h, h = 5 ms) per step with the spin. A Jacobian that the modified Newton
    method reuses over later steps is then wrong by that angle and Newton converges linearly.
    With R = Rz(ψ)·Rx(φ)·Ry(θ) (yaw, roll, spin), the node's rotation becomes Rz(ψ)·Rx(φ) and its
    local angular velocity ω' = Ry(θ)·ω (the same global angular velocity). ``offsets``: index of
    each wheelset node's first coordinate in q, q̇; ``qref``: the nodes' reference coordinates
    (6 per node, in the order of ``offsets``). Returns the largest spin angle removed [rad]."""
    big = 0.0
    R = np.empty((3, 3))
    Rn = np.empty((3, 3))
    for i in range(offsets.size):
        o = offsets[i]
        r0, r1, r2 = qref[6 * i + 3], qref[6 * i + 4], qref[6 * i + 5]
        rotation_into(R, r0 + q[o + 3], r1 + q[o + 4], r2 + q[o + 5])
        th = math.atan2(-R[2, 0], R[2, 2])
        big = max(big, abs(th))
        c, s = math.cos(th), math.sin(th)
        for a in range(3):
            # R·Ry(−θ): columns x' = c·x + s·z, y' = y, z' = −s·x + c·z
            Rn[a, 0] = c * R[a, 0] + s * R[a, 2]
            Rn[a, 1] = R[a, 1]
            Rn[a, 2] = -s * R[a, 0] + c * R[a, 2]
        v0, v1, v2 = rotation_vector(Rn)
        q[o + 3], q[o + 4], q[o + 5] = v0 - r0, v1 - r1, v2 - r2
        w0, w2 = qt[o + 3], qt[o + 5]
        qt[o + 3] = c * w0 + s * w2
        qt[o + 5] = -s * w0 + c * w2
    return big


#: :func:`step_check` results
STEP_OK, STEP_NONFINITE, STEP_OUT_OF_TABLE, STEP_CLIMBING, STEP_LIFT = range(5)


@njit(cache=True)
def step_check(f, status, rec, lift_limit):
    """Checks of the converged step, in order: non-finite contact forces, a wheelset outside its
    contact table (``status``), a loaded contact (N > 1 kN) nearer the flange tip than
    ``FLANGE_CLIMB_Y`` (climbing), a wheel lifted more than ``lift_limit`` [m]. Returns
    (code, wheelset, side) with the codes ``STEP_*``."""
    for j in range(f.size):
        if not math.isfinite(f[j]):
            return STEP_NONFINITE, j // 6, 0
    for i in range(status.size):
        if status[i] != 0:
            return STEP_OUT_OF_TABLE, i, 0
    for i in range(rec.shape[0]):
        for side in range(2):
            for q in range(rec.shape[2]):
                if rec[i, side, q, R_VALID] > 0 and rec[i, side, q, R_WHEEL_Y] < FLANGE_CLIMB_Y \
                        and rec[i, side, q, R_N] > 1e3:
                    return STEP_CLIMBING, i, side
    for i in range(rec.shape[0]):
        for side in range(2):
            if rec[i, side, 0, R_CLEAR] > lift_limit:
                return STEP_LIFT, i, side
    return STEP_OK, 0, 0


#: finite-difference steps: position [m], rotation [rad], velocity [m/s], angular velocity [rad/s]
FD_EPS = (1e-8, 1e-8, 1e-6, 1e-6)


@njit(cache=True)
def all_wheelsets_jacobian(q, qt, data, s_guess, f_ode2, f_ode2_t, J, tq, tqt):
    """Exudyn's ``jacobianUserFunction`` of :func:`all_wheelsets` by finite differences:
    ``J = −fODE2·∂f/∂q − fODE2_t·∂f/∂q̇``, 6×6 blocks per wheelset (the forces of a wheelset depend
    on its own node only). Rotation columns are derivatives with respect to *local* rotation
    increments, as Exudyn's Lie-group nodes expect (exudyn-notes.md pitfall 3). If J is
    (9 n_ws)², the coordinates are [wheelsets (6 each), sleepers (3 each)] and the sleeper rows
    and columns are filled too (discrete track); a (6 n_ws)² J is the rigid track. ``data`` a
    :class:`ContactData`, ``s_guess`` (n_ws) the committed arc lengths [m]."""
    qref, trk, s0, ds, fields, rigid, ty0, tdy, par, ct = data
    n_ws = s_guess.size
    discrete = J.shape[0] == 9 * n_ws
    for a in range(J.shape[0]):
        for b in range(J.shape[1]):
            J[a, b] = 0.0
    p = np.empty(3)
    v = np.empty(3)
    wl = np.empty(3)
    f0 = np.empty(9)
    f1 = np.empty(9)
    ts = np.empty(6)
    tt = np.empty(6)
    rec = np.empty((2, MAX_CONTACTS, N_REC))
    buf = np.empty(N_TRACK_FIELDS)
    vals = np.empty((SCRATCH_ROWS, N_TAB_FIELDS))
    zr = np.empty(SCRATCH_Z)
    pp = np.empty(3)
    vv = np.empty(3)
    ww = np.empty(3)
    R = np.empty((3, 3))
    Rd = np.empty((3, 3))
    ot = 6 * n_ws
    nd = 18 if discrete else 12
    nr = 9 if discrete else 6
    for i in range(n_ws):
        o = 6 * i
        node_pose(q, qt, qref, i, p, v, wl, R)
        for j in range(3):
            ts[j] = tq[3 * i + j]
            ts[3 + j] = tqt[3 * i + j]
        sg = s_guess[i]
        wheelset_forces(p, R, v, wl, sg, trk, s0, ds, fields[i], rigid[i], ty0, tdy, par, ct, f0, rec,
                        buf, vals, zr, ts)
        for d in range(nd):
            for j in range(3):
                pp[j], vv[j], ww[j] = p[j], v[j], wl[j]
            for j in range(6):
                tt[j] = ts[j]
            RR = R
            if d < 3:
                eps = FD_EPS[0]
                pp[d] += eps
            elif d < 6:
                eps = FD_EPS[1]
                local_rotation_into(R, d - 3, eps, Rd)
                RR = Rd
            elif d < 9:
                eps = FD_EPS[2]
                vv[d - 6] += eps
            elif d < 12:
                eps = FD_EPS[3]
                ww[d - 9] += eps
            elif d < 15:
                eps = FD_EPS[0] if d < 14 else FD_EPS[1]     # sleeper y, z [m], roll [rad]
                tt[d - 12] += eps
            else:
                eps = FD_EPS[2] if d < 17 else FD_EPS[3]     # their rates
                tt[d - 12] += eps
            wheelset_forces(pp, RR, vv, ww, sg, trk, s0, ds, fields[i], rigid[i], ty0, tdy, par, ct, f1, rec,
                            buf, vals, zr, tt)
            if d < 12:
                fac = f_ode2 if d < 6 else f_ode2_t
                col = o + (d % 6)
            else:
                fac = f_ode2 if d < 15 else f_ode2_t
                col = ot + 3 * i + (d - 12) % 3
            for r in range(nr):
                row = o + r if r < 6 else ot + 3 * i + r - 6
                J[row, col] -= fac * (f1[r] - f0[r]) / eps
