"""The Sgnss wagon on two Y25 bogies as an Exudyn multibody model, and running it along a track.

Bodies (``NodeRigidBodyRotVecLG`` + ``ObjectRigidBody``, x forward, y left, z up): car body,
2 bogie frames, 4 wheelsets, and 8 axleboxes (paper §2.2), 50 degrees of freedom. An axlebox sits
on its axle journal and only pitches about the axle, so it is one coordinate
(``NodeGenericODE2``) of the suspension element, its translational mass carried by the wheelset
(:mod:`wagon_model.suspension_element` explains the kinematics); this needs no bearing
constraints. Joints: each bogie carries the car body on a spherical centre pivot
(``ObjectJointSpherical``). After every step the wheelsets are turned back about their axles by
their spin angle (:func:`wagon_model.wheel_rail.remove_spin`; wheelset and contact are
axisymmetric), which keeps the Jacobians that the modified Newton method reuses valid: 0.21
instead of 0.53 Jacobian updates per step. The integrator's stored accelerations cannot be
turned with them, which costs some accuracy (longitudinal creepage vs a 0.5 ms run: rms 1.5 %
instead of 0.6 % of its range) but not in the wear (demo case: total wear area within 0.01 %,
each wheel within 0.8 % of a run without it); ``despin=False`` switches it off.

Force elements: ONE ``ObjectGenericODE2`` over all nodes whose force user function makes one
compiled call (:func:`wagon_model.suspension_element.element_forces`) per right-hand side: all
Y25 spring sets, side bearers, pivot friction, the traction controller, the eight wheel–rail
contacts (the kernel and tables of :mod:`wagon_model.exudyn_contact`, which here adds no object
of its own) and, on a discrete track, the sleepers' rail reactions; the sleepers' ballast
springs and dampers and gravity are its constant matrices and force vector. Options: the discrete
track (``wagon.track``), rail inclinations varying along the track (``inclinations``), restart
(:meth:`WagonModel.state`, :meth:`WagonModel.restore_state`). Solver: implicit generalized-α,
h = 5 ms (exudyn-notes.md). Speed (benchmarks/bench_wagon.py, laden, 50 km/h, 2 km curvy track):
≈ 0.048 wall-s per simulated s (rigid track; 2026-12-18); the innermost compiled functions are ``@kernel``s
(:mod:`contact._kernel`), without numba's reference counting, which made them 3.4× slower.

Geometry values that the paper does not give are named assumptions of :class:`WagonLayout`.
"""
from __future__ import annotations

import math
import struct
import time as _time
from dataclasses import dataclass, field as dataclass_field

import numpy as np
from numba import njit

from railwear._interrupt import deferred_interrupt
from railwear.contact.geometry import ContactTable
from railwear.wagon_model.errors import DerailmentError, SimulationError
from railwear.wagon_model.parameters import LoadState, RigidBody, SgnssWagon
from railwear.wagon_model.suspension import static_deflection
from railwear.wagon_model.suspension_element import (C_D0, KIND_PIVOT, KIND_PRIMARY, KIND_SIDE_BEARER, N_CONN_COLS,
                                            N_COORD, N_OUT_COLS, N_RIGID, SuspensionBuffers, SuspensionData,
                                            commit_sliders, connection_nodes, element_forces,
                                            suspension_jacobian)
from railwear.contact._kernel import typed_entry
from railwear.wagon_model.contact_tables import pack_table
from railwear.wagon_model.rotations import rotation_matrix, rotation_vector
from railwear.wagon_model.wheel_rail import (N_REC, R_A, R_B, R_DELTA, R_ETA, R_CLEAR, R_FLAT, R_FVERT, R_N, R_RAIL_Y,
                                             R_SPIN, R_VALID, R_WHEEL_Y, R_XI, R_YAW, R_YREL, STEP_CLIMBING,
                                             STEP_NONFINITE, STEP_OK, STEP_OUT_OF_TABLE, remove_spin, step_check,
                                             parameters)

WHEEL_NAMES = ("1L", "1R", "2L", "2R", "3L", "3R", "4L", "4R")
#: fields R_VALID … R_DELTA of the record: what the contact samples take from it
N_SAMPLE_FIELDS = R_DELTA + 1


@njit(cache=True)
def _store_sample(rec, out, wf, k):
    """``out[j, k] = rec[..., j]`` for j < N_SAMPLE_FIELDS, NaN where the slot is not valid
    (j = 0, the validity flag, as it is); ``rec`` (4, 2, 3, N_REC), ``out`` (10, n, 8, 3); and
    per wheel ``wf[k, w]`` = (Y [N], Q [N], lift [m]) (``wf`` (n, 8, 3)): what a failed run's
    history needs besides the samples."""
    for i in range(rec.shape[0]):
        for side in range(2):
            w = 2 * i + side
            y = 0.0
            q = 0.0
            for p in range(rec.shape[2]):
                y += rec[i, side, p, R_FLAT]
                q += rec[i, side, p, R_FVERT]
            wf[k, w, 0] = y
            wf[k, w, 1] = q
            wf[k, w, 2] = max(rec[i, side, 0, R_CLEAR], 0.0)
            for p in range(rec.shape[2]):
                ok = rec[i, side, p, R_VALID] > 0.5
                out[0, k, w, p] = rec[i, side, p, R_VALID]
                for j in range(1, out.shape[0]):
                    out[j, k, w, p] = rec[i, side, p, j] if ok else np.nan


@njit(cache=True)
def _store_wheelset_motion(rec, wy, wyaw, k):
    """``wy[k, i]``, ``wyaw[k, i]``: wheelset i's lateral displacement [m] and yaw [rad]
    relative to the track, from its first valid contact slot (left wheel first); unchanged
    (zero) when no slot is valid. ``rec`` (4, 2, 3, N_REC)."""
    for i in range(rec.shape[0]):
        found = False
        for side in range(2):
            for p in range(rec.shape[2]):
                if not found and rec[i, side, p, R_VALID] > 0:
                    wy[k, i] = rec[i, side, p, R_YREL]
                    wyaw[k, i] = rec[i, side, p, R_YAW]
                    found = True


@dataclass(frozen=True)
class WagonLayout:
    """Positions of bodies and attachment points [m]; all values not in the paper are [A]."""

    car_body_cg_height_laden: float = 1.90   #: [A] loaded container flat
    car_body_cg_height_tare: float = 1.15    #: [A] empty deck
    frame_cg_height: float = 0.60            #: [A]
    pivot_height: float = 0.80               #: [A] centre-pivot plane above top of rail
    axlebox_half_spacing: float = 1.00       #: [A] lateral position of the journals/spring sets
    spring_set_half_offset: float = 0.15     #: [A] the two spring sets of an axlebox at ±x
    side_bearer_half_spacing: float = 0.85   #: [P] b* (paper §5.1)
    drive_gain: float = 2.0                  #: [A] speed controller gain [1/s]
    drive_force_limit: float = 150e3         #: [A] drawbar force limit [N]


#: the sample buffers of a run (:meth:`WagonModel._sample_buffers`), in the order ``run`` unpacks them
_BUFFER_NAMES = ("T", "S", "V", "REC", "SF", "WF", "WY", "WYAW", "FD", "SL")


@dataclass
class RunResult:
    """Recorded output of a run: per sample time, the 8 wheels × 3 contact slots."""

    time: np.ndarray                 #: (n,) s
    s: np.ndarray                    #: (n,) arc length of the car body centre [m]
    speed: np.ndarray                #: (n,) m/s
    record: np.ndarray               #: (n, 8, 3, N_REC) wheel–rail records (wagon_model.wheel_rail.REC_NAMES)
    wheelset_y: np.ndarray           #: (n, 4) lateral displacement relative to the track [m]
    wheelset_yaw: np.ndarray         #: (n, 4) yaw relative to the track [rad]
    drive_force: np.ndarray          #: (n,) N
    wall_time: float = 0.0
    status: str = "complete"
    message: str = ""
    mu: float = 0.35
    #: (n, 4, 3) sleeper displacements (lateral, vertical [m], roll [rad]) on a discrete track
    sleeper: np.ndarray | None = None
    #: a run with ``record="samples"``: (10, n, 8, 3) the fields R_VALID … R_DELTA of the record,
    #: NaN where a slot is not valid (``record`` is then None: only :meth:`contact_samples`)
    sample_fields: np.ndarray | None = None
    #: a run with ``record="samples"``: (n, 8, 3) per wheel Y [N], Q [N], wheel lift [m]
    wheel_forces: np.ndarray | None = None
    #: a run with ``checkpoint_every`` that failed: (state, samples before it) of the older of
    #: the last two checkpoints (:meth:`WagonModel.state` of a converged step), else None
    checkpoint: tuple | None = None
    #: the whole sample buffers the arrays above are the first n rows of (the capacity a
    #: continuing run writes into: :meth:`WagonModel.run` ``continue_from``)
    buffers: dict | None = dataclass_field(default=None, repr=False, compare=False)

    def angle_of_attack(self, curvature_sign: float) -> np.ndarray:
        """Angle of attack per wheelset (n, 4) [rad]: positive when the wheelset points towards
        the outer rail of a curve with curvature of sign ``curvature_sign`` (> 0 left-hand)."""
        return -np.sign(curvature_sign) * self.wheelset_yaw

    def contact_samples(self) -> dict:
        """The hand-over to the wear model (docs/architecture.md "Contact samples"): per sample,
        wheel (8) and patch (3) arrays in SI — normal_force, creepage_x/y, spin, a, b, wheel_y,
        rail_y, contact_angle, mu, valid — and per sample speed, dt, time, s."""
        r = self.record
        dt = np.diff(self.time, prepend=self.time[0] - (self.time[1] - self.time[0] if self.time.size > 1 else 0.0))
        if r is None:      # record="samples": the fields are stored NaN-masked already (views)
            sf = self.sample_fields
            valid = sf[R_VALID] > 0.5

            def field(j):
                return sf[j]
        else:
            valid = r[..., R_VALID] > 0.5

            def field(j):
                return np.where(valid, r[..., j], np.nan)

        return {"normal_force": field(R_N), "creepage_x": field(R_XI), "creepage_y": field(R_ETA),
                "spin": field(R_SPIN), "a": field(R_A), "b": field(R_B), "wheel_y": field(R_WHEEL_Y),
                "rail_y": field(R_RAIL_Y), "contact_angle": field(R_DELTA),
                "mu": np.where(valid, self.mu, np.nan), "valid": valid, "speed": self.speed.copy(),
                "dt": dt, "time": self.time.copy(), "s": self.s.copy()}

    @property
    def wheel_lift(self) -> np.ndarray:
        """Wheel lift ΔZ per wheel (n, 8) [m]: the smallest vertical clearance between wheel and
        rail over the tabulated contact points, 0 while the wheel is loaded (EN 14363 §6.1)."""
        if self.record is None and self.wheel_forces is not None:
            return self.wheel_forces[..., 2]
        return np.maximum(self._full()[..., 0, R_CLEAR], 0.0)

    @property
    def Q(self) -> np.ndarray:
        """Vertical wheel force in the track frame per wheel (n, 8) [N]."""
        if self.record is None and self.wheel_forces is not None:
            return self.wheel_forces[..., 1]
        return self._full()[..., R_FVERT].sum(axis=2)

    @property
    def Y(self) -> np.ndarray:
        """Lateral wheel force in the track frame per wheel (n, 8) [N] (on the wheel, left +)."""
        if self.record is None and self.wheel_forces is not None:
            return self.wheel_forces[..., 0]
        return self._full()[..., R_FLAT].sum(axis=2)

    def _full(self) -> np.ndarray:
        if self.record is None:
            raise SimulationError("this run recorded the contact samples only (record='samples'); "
                                  "run with record='all' for the wheel forces and lift", "record")
        return self.record


@dataclass(frozen=True)
class _StartPose:
    """Where the wagon's bodies start (:meth:`WagonModel._start_pose`), SI."""

    x0: float          #: arc length of the car body centre [m]
    y0: float          #: lateral offset of the whole vehicle [m]
    zc: float          #: car body centre of gravity height [m]
    zw: float          #: wheelset centre height, loaded [m]
    roll0: float       #: wheelset roll on its table at y0 [rad]
    z_sleeper: float   #: static sleeper deflection (discrete track; 0 on a rigid one) [m]
    bx: tuple          #: bogie centres relative to the car body centre [m]
    ws_x: tuple        #: wheelset positions relative to the car body centre [m]
    xs: float          #: track position at x0 [m] ...
    ys: float
    heading: float     #: ... and its heading [rad]
    v0: float          #: speed at x0 [m/s]


def _speed_nodes(speed, track_sample: dict) -> tuple[np.ndarray, np.ndarray]:
    """The speed profile as (s nodes [m], speeds [m/s]) from a constant speed [m/s] or
    ``(s_nodes, v_nodes)``; raises :class:`SimulationError` for a bad one."""
    if np.isscalar(speed):
        sp_s = np.array([track_sample["s"][0], track_sample["s"][-1]])
        sp_v = np.array([float(speed)] * 2)
    else:
        sp_s, sp_v = (np.asarray(a, float) for a in speed)
    if np.any(sp_v <= 0) or np.any(~np.isfinite(sp_v)):
        raise SimulationError("speed must be positive and finite", "speed")
    if sp_s.ndim != 1 or sp_s.size < 2 or sp_v.shape != sp_s.shape or not np.all(np.diff(sp_s) > 0):
        raise SimulationError("speed profile: s nodes must be ≥ 2, strictly increasing and as many "
                              "as the speeds", "speed")
    return np.ascontiguousarray(sp_s), np.ascontiguousarray(sp_v)


#: a wheel lifting more than this off the rail stops a run as a derailment [m]: the S1002
#: flange height (28 mm), past which the flange no longer holds the wheel on the rail
LIFT_LIMIT = 28e-3


class WagonModel:
    """Build the Exudyn model of the wagon on a track (see the module docstring).

    ``tables``: one :class:`ContactTable` per wheelset (or one for all), built for the current
    wheel profiles; where the rail inclination varies along the track, per wheelset a list of
    tables at the increasing rail ``inclinations`` (tan δ) that the track's ``inclination``
    picks and blends between; ``track_sample`` from :meth:`wagon_model.track.Track.sample`; ``speed``:
    constant speed [m/s] or ``(s_nodes, v_nodes)``; ``s_start`` the arc length of the car body
    centre at t = 0 (the track must be straight under the wagon there).
    """

    def __init__(self, wagon: SgnssWagon, tables, track_sample: dict, speed, *, irregularities=None,
                 s_start: float = 20.0, layout: WagonLayout = WagonLayout(), y0: float = 0.0,
                 mu: float | None = None, creep=None, step: float = 5e-3, spectral_radius: float = 0.7,
                 jacobian: bool = True, lift_limit: float = LIFT_LIMIT, despin: bool = True,
                 inclinations=None):
        import exudyn as exu
        from exudyn import itemInterface as ei

        from railwear.contact.creep_law import creep_table
        from railwear.wagon_model.exudyn_contact import WheelRailElement

        self.exu, self.ei = exu, ei
        self.wagon, self.layout, self.step = wagon, layout, float(step)
        if not 0.0 <= spectral_radius <= 1.0:
            raise SimulationError(f"spectral radius must be in [0, 1], got {spectral_radius}", "spectral_radius")
        #: generalized-alpha spectral radius at infinity ρ∞ [-] (1: no numerical damping)
        self.spectral_radius = float(spectral_radius)
        #: wheel lift beyond which the run stops as derailed [m] — [A: the S1002 flange height]
        self.lift_limit = float(lift_limit)
        #: model time [s]; a further :meth:`run` continues from here
        self.time = 0.0
        self._pack_tables(tables, track_sample, s_start, inclinations)
        self.speed_s, self.speed_v = _speed_nodes(speed, track_sample)
        #: the sleeper track (:class:`~wagon_model.parameters.DiscreteTrack`) or None (rigid)
        self.discrete_track = wagon.track
        self.SC = exu.SystemContainer()
        self.mbs = self.SC.AddSystem()
        start = self._start_pose(track_sample, s_start, y0)
        weights = self._add_bodies(start)
        self._connections(start)
        # contact element (also gives the packed track used by the drive)
        r0 = wagon.wheel_radius
        par = parameters(mu=wagon.wheel_rail_friction if mu is None else mu, poisson=wagon.poisson_ratio,
                         contact_damping=wagon.wheel_rail_damping, nominal_radius=r0,
                         datum_offset=wagon.back_to_back / 2 + 0.070)
        ct = creep if creep is not None else creep_table(wagon.poisson_ratio)
        x0 = start.x0
        self.contact = WheelRailElement(self.mbs, ei, [w[0] for w in self.wheelsets], self.packed, track_sample, ct,
                                        irregularities=irregularities, params=par,
                                        s_initial=[x0 + xw for xw in start.ws_x], jacobian=jacobian,
                                        table_gauge=self.tables[0].gauge,
                                        fade_start=x0 + max(start.ws_x) + 1.0, add_object=False,
                                        inclinations=inclinations)
        #: the driven car body: s [m] and drive force [N] of the last force call, and s of the
        #: last converged step [m] (the track projection's start, committed after each step)
        self.s_drive = np.array([x0, 0.0, x0])
        self._add_element(weights, jacobian)
        self.mbs.Assemble()
        mbs = self.mbs
        self.despin = despin
        self.ws_offsets = np.array([mbs.systemData.GetNodeLTGODE2(w[0])[0] for w in self.wheelsets], dtype=np.int64)
        self.sleeper_index = np.array([i for n in self.sleepers for i in mbs.systemData.GetNodeLTGODE2(n)], dtype=np.int64)
        self.ws_qref = np.concatenate([np.asarray(mbs.GetNodeParameter(w[0], "referenceCoordinates"), float)
                                       for w in self.wheelsets])
        self.track_end = float(track_sample["s"][-1])
        self.table_range = (float(self.tables[0].y[0]), float(self.tables[0].y[-1]))

    # -- build steps (in the order __init__ calls them) ----------------------------------------
    def _pack_tables(self, tables, track_sample: dict, s_start: float, inclinations) -> None:
        """``self.tables`` (per wheelset the table at the start's rail inclination) and
        ``self.packed`` (per wheelset its packed tables at every inclination, aligned at the
        loaded height of the centred wheelset)."""
        wagon = self.wagon
        if isinstance(tables, ContactTable):
            tables = [tables] * 4
        if len(tables) != 4:
            raise SimulationError(f"{len(tables)} contact tables given, one per wheelset (4) needed", "tables")
        n_incl = 1 if inclinations is None else len(inclinations)
        sets = [list(t) if isinstance(t, (list, tuple)) else [t] for t in tables]
        if any(len(t) != n_incl for t in sets):
            raise SimulationError(f"each wheelset needs {n_incl} contact table(s), one per rail inclination",
                                  "tables")
        # the start (and table range, gauge) uses the tables of the inclination at s_start
        k0 = 0 if n_incl == 1 else int(np.argmin(np.abs(np.asarray(inclinations) - np.interp(
            s_start, track_sample["s"], np.asarray(track_sample["inclination"]) * np.ones_like(track_sample["s"])))))
        self.tables = [t[k0] for t in sets]
        E = self._youngs_modulus()
        self.packed = [[pack_table(t, E, wagon.poisson_ratio) for t in ts] for ts in sets]
        # tables at several inclinations: each has its vertical datum at its own inclined rail's
        # highest point, which moves along the R300 crown with the inclination; the rail seat is
        # the same, so the tables are aligned at the centred wheelset under the static wheel load
        # (equal loaded heights at y = 0: rigid height minus the Hertz approach) [A]
        Q0 = wagon.static_wheel_load
        for ts, pk in zip(sets, self.packed):
            loaded = []
            for t in ts:
                j = int(np.argmin(np.abs(t.y)))
                loaded.append(float(t.z[j]) - self._static_approach(t, j, Q0, E, wagon.poisson_ratio))
            for p, h in zip(pk[1:], loaded[1:]):
                p.rigid[...] -= h - loaded[0]       # both wheels' touching heights

    def _youngs_modulus(self) -> float:
        """E [Pa] of wheel and rail steel from the kernel's G = 82 GPa and the wagon's ν."""
        return 2.0 * 82e9 * (1 + self.wagon.poisson_ratio)

    def _start_pose(self, track_sample: dict, s_start: float, y0: float) -> "_StartPose":
        """Where the bodies start: the track's pose at ``s_start``, the body heights, the
        wheelsets' height and roll on their tables under the static wheel load, and the
        sleepers' static deflection on a discrete track."""
        wagon, layout = self.wagon, self.layout
        laden = wagon.load_state is LoadState.LADEN
        zc = layout.car_body_cg_height_laden if laden else layout.car_body_cg_height_tare
        a_star, a_plus = wagon.pivot_distance / 2, wagon.wheelbase / 2
        bx = (a_star, -a_star)
        # wheelset height: rigid contact minus the Hertz approach under the static wheel load
        Q0 = wagon.static_wheel_load
        k_mid = int(np.argmin(np.abs(self.tables[0].y - y0)))
        zw = float(self.tables[0].z[k_mid]) - self._static_approach(self.tables[0], k_mid, Q0, self._youngs_modulus(),
                                                                    wagon.poisson_ratio)
        # discrete track (wagon.track): the sleepers start at their static deflection and the
        # vehicle with them
        z_sleeper = 0.0
        if wagon.track is not None:
            z_sleeper = -(2.0 * Q0 + wagon.track.sleeper_mass * wagon.gravity) / wagon.track.k_vertical
        # the vehicle starts on the track's pose at s_start (a stretch from mid-line starts
        # wherever the line is there)
        ts_s = np.asarray(track_sample["s"], float)
        return _StartPose(
            x0=float(s_start), y0=float(y0), zc=zc, zw=zw, roll0=float(self.tables[0].roll[k_mid]), z_sleeper=z_sleeper,
            bx=bx, ws_x=(bx[0] + a_plus, bx[0] - a_plus, bx[1] + a_plus, bx[1] - a_plus),
            xs=float(np.interp(s_start, ts_s, track_sample["x"])), ys=float(np.interp(s_start, ts_s, track_sample["y"])),
            heading=float(np.interp(s_start, ts_s, track_sample["heading"])),
            v0=float(np.interp(s_start, self.speed_s, self.speed_v)))

    def _add_bodies(self, start: "_StartPose") -> list:
        """Car body, two bogie frames, four wheelsets (each with its axleboxes' mass), eight
        axlebox pitch coordinates, the centre pivots, and the sleepers of a discrete track.
        Returns the weights [N] of the seven rigid bodies (gravity goes into the element)."""
        wagon, layout, mbs, ei = self.wagon, self.layout, self.mbs, self.ei
        g, r0 = wagon.gravity, wagon.wheel_radius
        ch0, sh0 = math.cos(start.heading), math.sin(start.heading)
        weights = []

        def body(mass_body, pos, vel, omega=(0.0, 0.0, 0.0), rot=(0.0, 0.0, 0.0)):
            # body positions (longitudinal, lateral, height) along the track tangent, orientations
            # turned by the heading
            dx, dy, z = pos[0] - start.x0, pos[1], pos[2]
            gpos = [start.xs + ch0 * dx - sh0 * dy, start.ys + sh0 * dx + ch0 * dy, z]
            gvel = [ch0 * vel[0] - sh0 * vel[1], sh0 * vel[0] + ch0 * vel[1], vel[2]]
            Rz = np.array([[ch0, -sh0, 0.0], [sh0, ch0, 0.0], [0.0, 0.0, 1.0]])
            grot = list(rotation_vector(Rz @ rotation_matrix(*rot)))
            nd = mbs.AddNode(ei.NodeRigidBodyRotVecLG(referenceCoordinates=gpos + grot,
                                                      initialVelocities=gvel + list(omega)))
            ob = mbs.AddObject(ei.ObjectRigidBody(nodeNumber=nd, mass=mass_body.mass,
                                                  inertia=list(mass_body.inertia()) + [0.0, 0.0, 0.0]))
            weights.append(mass_body.mass * g)   # gravity: a constant force of the suspension element
            return nd, ob

        x0, y0, zs, V0 = start.x0, start.y0, start.z_sleeper, start.v0
        v = (V0, 0.0, 0.0)
        # y0: the whole vehicle starts laterally offset by y0 (suspension unstressed)
        self.car = body(wagon.car_body, (x0, y0, start.zc + zs), v)
        self.frames = [body(wagon.bogie_frame, (x0 + b, y0, layout.frame_cg_height + zs), v) for b in start.bx]
        # each wheelset carries its two axleboxes' translational mass and (axisymmetric) roll/yaw
        # inertia; the axleboxes' pitch about the axle is a coordinate of the suspension element
        ab, ws, yj = wagon.axlebox, wagon.wheelset, layout.axlebox_half_spacing
        i_add = 2.0 * (ab.mass * yj**2 + 0.5 * (ab.Ixx + ab.Izz))
        ws_body = RigidBody(ws.mass + 2.0 * ab.mass, ws.Ixx + i_add, ws.Iyy, ws.Izz + i_add)
        self.wheelsets = [body(ws_body, (x0 + xw, y0, start.zw + zs), v, (0.0, V0 / r0, 0.0), (start.roll0, 0.0, 0.0))
                          for xw in start.ws_x]
        self.axleboxes = [mbs.AddNode(ei.NodeGenericODE2(referenceCoordinates=[0.0], initialCoordinates=[0.0],
                                                         initialCoordinates_t=[0.0], numberOfODE2Coordinates=1))
                          for _ in range(8)]
        # centre pivots (spherical)
        for b, (nd_f, ob_f) in zip(start.bx, self.frames):
            m0 = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=self.car[1],
                                                     localPosition=[b, 0.0, layout.pivot_height - start.zc]))
            m1 = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=ob_f,
                                                     localPosition=[0.0, 0.0, layout.pivot_height - layout.frame_cg_height]))
            mbs.AddObject(ei.ObjectJointSpherical(markerNumbers=[m0, m1], constrainedAxes=[1, 1, 1]))
        # sleepers (discrete track): 3 coordinates each, in the canted track frame
        self.sleepers = [] if self.discrete_track is None else [
            mbs.AddNode(ei.NodeGenericODE2(referenceCoordinates=[0.0] * 3, initialCoordinates=[0.0, zs, 0.0],
                                           initialCoordinates_t=[0.0] * 3, numberOfODE2Coordinates=3))
            for _ in range(4)]
        # the suspension element's nodes: [car, frame 1, frame 2, wheelsets 1-4, axlebox pitch 1-8, sleepers]
        self.susp_nodes = ([self.car[0]] + [f[0] for f in self.frames] + [w[0] for w in self.wheelsets]
                           + self.axleboxes + self.sleepers)
        return weights

    def _connections(self, start: "_StartPose") -> None:
        """The suspension's connection table (16 primary spring sets, 4 side bearers, 2 centre
        pivots), its parameter arrays, the drive, and the friction sliders at the start."""
        wagon, layout = self.wagon, self.layout
        yj = layout.axlebox_half_spacing
        d0 = static_deflection(wagon.spring_set_static_load, wagon.primary)
        self.static_spring_deflection = d0
        conn = []
        for i, xw in enumerate(start.ws_x):
            fi = 1 if i < 2 else 2
            fx = start.bx[fi - 1]
            for j, side in enumerate((1.0, -1.0)):
                for sx in (layout.spring_set_half_offset, -layout.spring_set_half_offset):
                    ra = [sx, 0.0, 0.0]
                    rb = [xw - fx + sx, side * yj, start.zw - layout.frame_cg_height]
                    conn.append([2 * i + j, fi, KIND_PRIMARY, *ra, *rb, d0, 3 + i, side * yj])
        for fi, b in ((1, start.bx[0]), (2, start.bx[1])):
            for side in (1.0, -1.0):
                ra = [b, side * layout.side_bearer_half_spacing, layout.pivot_height - start.zc]
                rb = [0.0, side * layout.side_bearer_half_spacing, layout.pivot_height - layout.frame_cg_height]
                conn.append([0, fi, KIND_SIDE_BEARER, *ra, *rb, 0.0, -1, 0.0])
            conn.append([0, fi, KIND_PIVOT, 0, 0, 0, 0, 0, 0, 0.0, -1, 0.0])
        self.conn = np.ascontiguousarray(np.array(conn, dtype=float).reshape(-1, N_CONN_COLS))
        arrays = wagon.to_arrays()
        self.p_prim, self.p_sb, self.p_cp = arrays["primary"], arrays["side_bearer"], arrays["centre_pivot"]
        self.pivot_load = wagon.car_body.mass * wagon.gravity / 2 - 2 * wagon.side_bearer.preload
        self.drive = np.array([0.0, layout.drive_gain, wagon.total_mass, layout.drive_force_limit])
        self.q_ref_susp = np.concatenate([np.asarray(self.mbs.GetNodeParameter(n, "referenceCoordinates"), float)
                                          for n in self.susp_nodes])
        self.susp_f = np.zeros(N_COORD + 3 * len(self.sleepers))
        self.susp_out = np.zeros((self.conn.shape[0], N_OUT_COLS))
        #: committed friction sliders (n_conn, 3): Lenoir (compression, lateral) [m], side-bearer
        #: plate (x, y) [m], pivot rotation [rad]; start without friction force (the springs
        #: start at their static deflection)
        self.slider = np.zeros((self.conn.shape[0], 3))
        prim = self.conn[:, 2] == KIND_PRIMARY
        self.slider[prim, 0] = self.conn[prim, C_D0]

    def _add_element(self, weights: list, jacobian: bool) -> None:
        """The one generic ODE2 object over all element nodes: the force user function (suspension,
        drive and the eight contacts in one compiled call), its Jacobian, the axlebox pitch
        inertias, gravity, and the sleepers' ballast springs on a discrete track."""
        mbs, ei, el = self.mbs, self.ei, self.contact
        n6 = self.susp_f.size
        ws = slice(6 * 3, 6 * N_RIGID)   # the wheelset nodes' coordinates in the element: 18 … 41
        ts = slice(N_COORD, n6)          # the sleepers' (discrete track): 50 … 61
        discrete = self.discrete_track is not None
        idx_c = np.r_[6 * 3:6 * N_RIGID, N_COORD:n6]
        mass = np.zeros((n6, n6))
        for j in range(8):
            mass[6 * N_RIGID + j, 6 * N_RIGID + j] = self.wagon.axlebox.Iyy
        # gravity on the 7 bodies as the element's constant force vector (cheaper than 7 loads)
        gravity = np.zeros(n6)
        gravity[2:6 * N_RIGID:6] = -np.asarray(weights)
        ballast = np.zeros((n6 - N_COORD, 2))       # (stiffness, damping) per sleeper coordinate
        if discrete:   # sleepers on the ballast: linear springs and dampers to the ground
            dt = self.discrete_track
            for i in range(4):     # (lateral, vertical, roll) of sleeper i
                o = N_COORD + 3 * i
                mass[o:o + 3, o:o + 3] = np.diag([dt.sleeper_mass, dt.sleeper_mass, dt.roll_inertia])
                ballast[3 * i:3 * i + 3, 0] = (dt.k_lateral, dt.k_vertical, dt.roll_stiffness)
                ballast[3 * i:3 * i + 3, 1] = (dt.damping, dt.damping, dt.roll_damping)
                gravity[o + 1] = -dt.sleeper_mass * self.wagon.gravity
        sleeper_diag = np.arange(N_COORD, n6)
        lists = connection_nodes(self.conn)
        node_ptr = np.cumsum([0] + [len(l) for l in lists]).astype(np.int64)
        node_conn = np.array([k for l in lists for k in l], dtype=np.int64)
        self.susp_data = SuspensionData(self.q_ref_susp, self.conn, self.p_prim, self.p_sb, self.p_cp,
                                        float(self.wagon.secondary_damping), self.pivot_load, self.drive,
                                        self.speed_s, self.speed_v, node_ptr, node_conn, ballast)
        self.susp_buffers = SuspensionBuffers(self.s_drive, self.slider, self.susp_f, self.susp_out)
        bundles = (self.susp_data, self.susp_buffers, el.data, el.buffers)
        entry = []
        # Exudyn hands q and q_t over as Python lists of floats: struct packs them into two fixed
        # buffers in half the time np.asarray takes to build arrays (it discovers the dtype of
        # every element), and the forces go back as a list, which pybind11 reads faster than
        # the elements of a numpy array (one numpy scalar each). Same numbers, bit for bit.
        # Measured 2026-12-24: 2.9 against 6.2 µs per 62-float vector; the 700 m bench_wagon
        # track, 20 s simulated, 6 alternating pairs: 0.86x the wall time (rigid track) and
        # 0.99x (discrete; these runs scattered by ±25 %)
        pack = struct.Struct(f"{n6}d").pack_into
        q_in, qt_in = np.empty(n6), np.empty(n6)

        def susp_uf(mbs_, t, item, q, q_t):
            # ONE Python call per right-hand side, ONE compiled call inside it: suspension, drive
            # and all eight wheel-rail contacts (and the sleepers on a discrete track); from the
            # second call on through the typed entry point (the argument types never change)
            pack(q_in, 0, *q)
            pack(qt_in, 0, *q_t)
            if entry:
                entry[0](q_in, qt_in, *bundles)
            else:
                entry.append(typed_entry(element_forces, q_in, qt_in, *bundles))
            el.calls += 1
            return self.susp_f.tolist()

        self.susp_J = np.zeros((n6, n6))

        def susp_ufj(mbs_, t, item, q, q_t, f_ode2, f_ode2_t):
            q, q_t = np.asarray(q, dtype=np.float64), np.asarray(q_t, dtype=np.float64)
            suspension_jacobian(q, q_t, self.susp_data, el.trk, el.s0, el.ds, self.s_drive, self.slider,
                                f_ode2, f_ode2_t, self.susp_J)
            if discrete:
                self.susp_J[np.ix_(idx_c, idx_c)] += el.jacobian_into(q[ws], q_t[ws], f_ode2, f_ode2_t, q[ts], q_t[ts])
                self.susp_J[sleeper_diag, sleeper_diag] += f_ode2 * ballast[:, 0] + f_ode2_t * ballast[:, 1]
            else:
                self.susp_J[ws, ws] += el.jacobian_into(q[ws], q_t[ws], f_ode2, f_ode2_t)
            return self.susp_J

        self._susp_uf, self._susp_ufj = susp_uf, susp_ufj
        kwargs = dict(jacobianUserFunction=susp_ufj) if jacobian else {}
        # no stiffness or damping matrices: the sleepers' ballast springs and dampers are in the
        # compiled call (SuspensionData.ballast) and its Jacobian, so Exudyn skips two dense
        # products per residual (bench_wagon: 0.89× the wall time on rigid track, same numbers)
        self.force_object = mbs.AddObject(ei.ObjectGenericODE2(
            nodeNumbers=self.susp_nodes, massMatrix=mass, forceVector=gravity, forceUserFunction=susp_uf,
            **kwargs))

    @staticmethod
    def _static_approach(table: ContactTable, k: int, load: float, E: float, nu: float) -> float:
        """Vertical elastic approach [m] of the wheel at table node k under ``load`` [N], shared
        by its contact points in proportion to their Hertz stiffness (points within the gap of
        the first one), so the wagon starts near its static equilibrium."""
        from railwear.contact.hertz import hertz_patch_array

        ok = np.isfinite(table.gap[k, 0])
        gap = table.gap[k, 0, ok]
        gap = gap - gap.min()       # above the left wheel's own touching point (a fixed-roll table)
        A = table.curvature_A[k, 0, ok]
        B = np.maximum(table.curvature_B[k, 0, ok], 0.5)
        cd = np.cos(table.contact_angle[k, 0, ok])
        d1 = hertz_patch_array(A, B, 1.0, E, nu)[3]             # approach at 1 N
        # vertical force of the points at a common vertical approach dz: Σ ((dz - gap)·cd / d1)^1.5·cd
        lo, hi = 0.0, 2e-3
        for _ in range(60):
            dz = 0.5 * (lo + hi)
            pen = np.maximum((dz - gap) * cd, 0.0)
            F = np.sum((pen / d1) ** 1.5 * cd)
            lo, hi = (dz, hi) if F < load else (lo, dz)
        return 0.5 * (lo + hi)

    # ------------------------------------------------------------------------------------------
    def _settings(self, end_time: float, start_time: float = 0.0):
        exu = self.exu
        ss = exu.SimulationSettings()
        ss.timeIntegration.startTime = start_time
        ss.timeIntegration.endTime = end_time
        ss.timeIntegration.numberOfSteps = max(1, int(round((end_time - start_time) / self.step)))
        ss.timeIntegration.generalizedAlpha.spectralRadius = self.spectral_radius
        ss.timeIntegration.newton.useModifiedNewton = True
        ss.timeIntegration.newton.modifiedNewtonJacUpdatePerStep = False  # Jacobian refreshed when Newton slows
        # 1e-5: Q within 0.13 % of a 1e-7 run. 1e-4 is 15-20 % faster (bench_wagon) and the demo's
        # wear moves by 0.02 %, but on Rübeland km 2-7 (2 wear iterations) the total wear moved by
        # +6.1 % and wheels 2L/2R by +28/+41 %, with two retried derailments that 1e-5 does not
        # have; the tare twist check's min Q moves from 14.36 to 14.75 kN
        ss.timeIntegration.newton.relativeTolerance = 1e-5
        ss.timeIntegration.newton.absoluteTolerance = 1e-3
        ss.timeIntegration.newton.numericalDifferentiation.jacobianConnectorDerivative = False
        ss.linearSolver.solverType = exu.LinearSolverType.EigenDense
        ss.solution.file.write = False
        ss.timeIntegration.verboseMode = 0
        return ss

    def run(self, duration: float, sample_every: int = 1, progress=None, stop_at_s: float | None = None,
            record: str = "all", checkpoint_every: float | None = None,
            continue_from: tuple | None = None) -> RunResult:
        """Simulate ``duration`` [s] or until the car body passes ``stop_at_s`` [m]; record every
        ``sample_every``-th step: ``record="all"`` the full wheel–rail record (n, 8, 3, N_REC),
        ``"samples"`` only the 10 fields of the contact samples, NaN-masked, as
        ``RunResult.sample_fields`` (half the memory, and :meth:`RunResult.contact_samples`
        returns views instead of copies: the wear loop's memory per km). Raises
        :class:`DerailmentError` / :class:`SimulationError` (with s, t, wheel) on failure; the
        samples up to that point are attached to the exception as ``.result``. With
        ``checkpoint_every`` [m] the state of a converged step is kept every that many metres
        (the start counts as one), and a failed run's ``result.checkpoint`` is the older of the
        last two: where a retry can start (:func:`wagon_model.simulate.simulate_stretch`).
        ``continue_from = (result, k)``: write this run's samples into ``result``'s buffers from
        its sample k on (a restart from ``result.checkpoint``), and return all samples from the
        first: a retried pass then holds its samples once, not once per part and once more joined."""
        exu = self.exu
        n_steps = max(1, int(round(duration / self.step)))
        dt_sample = sample_every * self.step
        if record not in ("all", "samples"):
            raise SimulationError(f"record must be 'all' or 'samples', got {record!r}", "record")
        full = record == "all"
        k_start = 0 if continue_from is None else int(continue_from[1])
        buf = self._sample_buffers(n_steps // sample_every + 2, full, continue_from)
        T, S, V, REC, SF, WF, WY, WYAW, FD, SL = (buf[n] for n in _BUFFER_NAMES)
        n_rec = T.size
        t_start = self.time
        state = {"k": k_start, "step": 0, "error": None, "t_next": t_start + dt_sample, "done": False,
                 "t_last": t_start}
        if checkpoint_every is not None:
            # the start is a checkpoint with the samples before it: k_start of a continuing run
            # (0 would let a retry from it overwrite the samples of every earlier part)
            state["checkpoints"] = [(self.state(initial=True), k_start)]
            state["cp_next"] = self.s_drive[0] + checkpoint_every
        car_node = self.car[0]
        OV = exu.OutputVariableType

        sd = self.mbs.systemData
        cur = exu.ConfigurationType.Current

        def post_step(mbs, t):
            if intr.requested:      # Ctrl-C: stop the solver; KeyboardInterrupt after it returned
                return False
            state["step"] += 1
            state["t_last"] = t
            # friction with stick: commit the sliders of the converged step (the last residual
            # call is at the converged state, exudyn-notes §16)
            commit_sliders(self.susp_out, self.slider)
            # and the arc lengths where the next step's track projections start
            self.contact.commit()
            self.s_drive[2] = self.s_drive[0]
            if self.despin:   # in place, on views of Exudyn's current coordinates
                remove_spin(sd.GetODE2Coordinates(configuration=cur, copy=False),
                            sd.GetODE2Coordinates_t(configuration=cur, copy=False), self.ws_offsets, self.ws_qref)
            rec = self.contact.record
            code, i, side = step_check(self.contact.f, self.contact.status, rec, self.lift_limit)
            # sample by time (steps may be refined), and always the step that fails: a failed
            # run's samples end at its failure
            due = t >= state["t_next"] - 1e-9 * self.step
            if due or code != STEP_OK:
                if due:
                    state["t_next"] += dt_sample
                k = state["k"]
                if k < n_rec:
                    T[k] = t
                    S[k] = self.s_drive[0]
                    vel = mbs.GetNodeOutput(car_node, OV.Velocity)
                    V[k] = math.hypot(vel[0], vel[1])
                    if full:
                        REC[k] = rec.reshape(8, 3, N_REC)
                    else:
                        _store_sample(rec, SF, WF, k)
                    _store_wheelset_motion(rec, WY, WYAW, k)
                    FD[k] = self.s_drive[1]
                    if SL is not None:
                        SL[k] = sd.GetODE2Coordinates(configuration=cur, copy=False)[self.sleeper_index].reshape(4, 3)
                    state["k"] = k + 1
            if code != STEP_OK:
                state["error"] = self._step_error(code, i, side, t)
                return False
            if checkpoint_every is not None and self.s_drive[0] >= state["cp_next"]:
                cp = self.state()
                cp["time"] = np.array(t)
                state["checkpoints"] = [state["checkpoints"][-1], (cp, state["k"])]
                state["cp_next"] = self.s_drive[0] + checkpoint_every
            if stop_at_s is not None and self.s_drive[0] >= stop_at_s:
                state["done"] = True
                return False
            if self.s_drive[0] > self.track_end - 9.0:
                state["error"] = SimulationError(f"the car body reached the end of the track at "
                                                 f"s = {self.s_drive[0]:.1f} m", "track")
                return False
            if progress is not None:
                progress(t, self.s_drive[0])
            return True

        self.mbs.SetPostStepUserFunction(post_step)
        ss = self._settings(t_start + n_steps * self.step, t_start)
        t0 = _time.perf_counter()
        ok = True
        # Exudyn warns "implicit second order time integration detected large amount (…) of memory
        # allocations … solver may be slow" when its C++ new-counter (exudyn.special.InfoStat)
        # grows by more than solverCheckMemoryAllocationsThreshold per run. Those allocations are
        # Exudyn's own: its Python-user-function wrapper of ObjectGenericODE2 allocates 2 Vectors
        # per force call whatever the function returns (measured: 8014 vector news for 4001
        # calls, the same for a returned list and for a preallocated numpy array), and a run
        # makes ~10^5 force calls. Nothing in our user functions can remove them, and the speed
        # is measured (benchmarks/bench_wagon.py), so the warning is switched off for this solve
        # only (this Exudyn has no simulationSettings flag for it; the module threshold is it).
        import exudyn.solver as _exsolver

        threshold = getattr(_exsolver, "solverCheckMemoryAllocationsThreshold", None)
        if threshold is not None:
            _exsolver.solverCheckMemoryAllocationsThreshold = math.inf
        # a KeyboardInterrupt inside a user function would come back from Exudyn as a solver
        # failure: Ctrl-C only sets a flag here, the post-step hook stops the solver, and the
        # block raises KeyboardInterrupt when it is left (the run is interrupted, not failed)
        with deferred_interrupt() as intr:
            try:
                ok = exu.SolveDynamic(self.mbs, ss, solverType=exu.DynamicSolverType.GeneralizedAlpha,
                                      showHints=False, showCausingItems=False)
            except Exception as exc:  # Exudyn raises on Newton failure (and when a post-step stop is requested)
                if not state["done"]:
                    state["error"] = state["error"] or SimulationError(f"solver failure: {exc}".splitlines()[0],
                                                                       "solver")
            finally:
                if threshold is not None:
                    _exsolver.solverCheckMemoryAllocationsThreshold = threshold
                # the post-step function holds this run's sample buffers; Exudyn keeps a reference
                # to it that Python's garbage collector cannot see, so leaving it set would keep the
                # buffers (and through them every past run's samples) alive for good
                self.mbs.SetPostStepUserFunction(0)
        wall = _time.perf_counter() - t0
        if state["error"] is None and (ok or state["done"]):
            # the next run continues from the reached state
            self.time = state["t_last"]
            self.restore_state(self.state())
        k = state["k"]
        res = RunResult(T[:k], S[:k], V[:k], REC[:k] if full else None, WY[:k], WYAW[:k], FD[:k], wall,
                        mu=float(self.contact.par[0]), sleeper=None if SL is None else SL[:k],
                        sample_fields=None if full else SF[:, :k], wheel_forces=None if full else WF[:k],
                        buffers=buf)
        err = state["error"]
        if err is None and not ok and not state["done"]:
            err = SimulationError("solver did not finish (Newton failure)", "solver")
        if err is not None:
            res.status, res.message = "failed", str(err)
            if checkpoint_every is not None:
                res.checkpoint = state["checkpoints"][0]
            err.result = res
            raise err
        return res

    def _sample_buffers(self, n_rec: int, full: bool, continue_from) -> dict:
        """The sample buffers of a run of ``n_rec`` samples (zeros: pages are committed only as
        samples are written), or those of ``continue_from = (result, k)`` with room for ``n_rec``
        more from k (grown by a copy if they are too short: rare, when a retry at half the step
        samples more often than the full step did)."""
        if continue_from is None:
            def new(shape):
                return np.zeros(shape)
            return {"T": new(n_rec), "S": new(n_rec), "V": new(n_rec),
                    "REC": new((n_rec, 8, 3, N_REC)) if full else None,
                    "SF": None if full else new((N_SAMPLE_FIELDS, n_rec, 8, 3)),
                    "WF": None if full else new((n_rec, 8, 3)),
                    "WY": new((n_rec, 4)), "WYAW": new((n_rec, 4)), "FD": new(n_rec),
                    "SL": new((n_rec, 4, 3)) if self.sleepers else None}
        res, k = continue_from
        buf = res.buffers
        if buf is None or (buf["REC"] is not None) != full or not 0 <= k <= res.time.size:
            raise SimulationError("continue_from: a result of this model's run with the same record kind, "
                                  f"and a sample index within it (got {k})", "continue_from")
        if k + n_rec > buf["T"].size:
            grown = self._sample_buffers(k + n_rec, full, None)
            for name, a in buf.items():
                if a is not None:
                    if name == "SF":
                        grown[name][:, :k] = a[:, :k]
                    else:
                        grown[name][:k] = a[:k]
            buf = grown
        return buf

    def close(self) -> None:
        """Release the model's memory: its user functions reference the model (a cycle through
        Exudyn's C++ objects that Python's garbage collector cannot see), so a model that is not
        closed is never freed — with its contact tables and track arrays, once per wear
        iteration. After ``close`` the model cannot run again (``state()`` still works)."""
        self.mbs.SetPostStepUserFunction(0)
        self.mbs.SetObjectParameter(self.force_object, "forceUserFunction", 0)
        if self.mbs.GetObjectParameter(self.force_object, "jacobianUserFunction") != 0:
            self.mbs.SetObjectParameter(self.force_object, "jacobianUserFunction", 0)

    def _step_error(self, code: int, i: int, side: int, t: float):
        """The exception for a failed :func:`step_check` of wheelset i, wheel side."""
        rec, wheel = self.contact.record, WHEEL_NAMES[2 * i + side]
        where = f"at t = {t:.3f} s, s = {self.contact.s_state[i]:.1f} m"
        if code == STEP_NONFINITE:
            return SimulationError(f"non-finite contact force on wheelset {i + 1} {where}", "state")
        if code == STEP_OUT_OF_TABLE:
            lo, hi = self.table_range
            return DerailmentError(f"wheelset {i + 1} left the contact-table range [{lo * 1e3:.0f}, "
                                   f"{hi * 1e3:.0f}] mm {where}", f"wheelset {i + 1}")
        if code == STEP_CLIMBING:
            return DerailmentError(f"wheel {wheel} climbs the rail (loaded contact at "
                                   f"{rec[i, side, :, R_WHEEL_Y].min() * 1e3:.1f} mm on the flange) {where}",
                                   f"wheel {wheel}")
        return DerailmentError(f"wheel {wheel} lifted {rec[i, side, 0, R_CLEAR] * 1e3:.1f} mm off the rail "
                               f"(limit {self.lift_limit * 1e3:.1f} mm) {where}", f"wheel {wheel}")

    # ------------------------------------------------------------------------------------------
    def state(self, initial: bool = False) -> dict:
        """The model's current state: time [s], ODE2 coordinates and velocities, algebraic
        coordinates, the friction sliders and the track-projection states (arc lengths [m]) — everything a restart
        needs (:meth:`restore_state`); the contact tables are not part of it (a worn profile is
        given by :meth:`WheelRailElement.update_tables`). ``initial``: the coordinates the next
        :meth:`run` starts from (Exudyn's initial configuration) instead of the current ones."""
        ct = self.exu.ConfigurationType
        sd, cur = self.mbs.systemData, ct.Initial if initial else ct.Current
        return {"time": np.array(self.time), "ode2": np.array(sd.GetODE2Coordinates(configuration=cur)),
                "ode2_t": np.array(sd.GetODE2Coordinates_t(configuration=cur)),
                "ae": np.array(sd.GetAECoordinates(configuration=cur)),
                "slider": self.slider.copy(),
                "s_contact": self.contact.s_state.copy(), "s_drive": self.s_drive.copy()}

    def restore_state(self, state: dict) -> None:
        """Make ``state`` (from :meth:`state` or :func:`load_state`, possibly of another model of
        the same wagon) the start of the next :meth:`run`."""
        sd, ini = self.mbs.systemData, self.exu.ConfigurationType.Initial
        n2, nae = sd.GetODE2Coordinates().size, sd.GetAECoordinates().size
        q, qt, ae = (np.asarray(state[k], float) for k in ("ode2", "ode2_t", "ae"))
        if q.size != n2 or qt.size != n2 or ae.size != nae:
            raise SimulationError(f"saved state has {q.size} coordinates and {ae.size} algebraic ones; "
                                  f"this model has {n2} and {nae}", "state")
        slider = np.asarray(state["slider"], float)
        if slider.shape != self.slider.shape:
            raise SimulationError(f"saved state has friction sliders of shape {slider.shape}; this model has "
                                  f"{self.slider.shape}", "state")
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qt)) and np.all(np.isfinite(slider))):
            raise SimulationError("saved state is not finite", "state")
        sd.SetODE2Coordinates(q.tolist(), configuration=ini)
        sd.SetODE2Coordinates_t(qt.tolist(), configuration=ini)
        sd.SetAECoordinates(ae.tolist(), configuration=ini)
        self.slider[:] = slider
        self.contact.s_state[:] = np.asarray(state["s_contact"], float)
        self.contact.commit()
        s_drive = np.asarray(state["s_drive"], float)
        self.s_drive[:2] = s_drive[:2]
        self.s_drive[2] = s_drive[0]
        self.time = float(state["time"])


def save_state(state: dict, path) -> None:
    """Write a model state (:meth:`WagonModel.state`) to ``path`` (.npz), atomically."""
    from railwear._atomic import atomic_write

    with atomic_write(path, "wb", suffix=".part") as fh:
        np.savez(fh, **state)


def load_state(path) -> dict:
    """Read a state written by :func:`save_state`; a missing or foreign file raises
    :class:`SimulationError` naming it."""
    keys = ("time", "ode2", "ode2_t", "ae", "slider", "s_contact", "s_drive")
    try:
        with np.load(path) as z:
            state = {k: z[k] for k in keys if k in z}
    except (OSError, ValueError) as exc:
        raise SimulationError(f"{path}: cannot read the saved state ({exc})", "state") from exc
    missing = [k for k in keys if k not in state]
    if missing:
        raise SimulationError(f"{path}: not a wagon state (missing {', '.join(missing)})", "state")
    return state
