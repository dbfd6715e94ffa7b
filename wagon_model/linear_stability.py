"""Linear stability (hunting) of the wagon on straight track: eigenvalues of the Exudyn model
linearised about centred running (issue 13).

Method
------
1. **Equilibrium.** The :class:`~wagon_model.model.WagonModel` on straight track without
   irregularities, y0 = 0, runs ``settle_time`` s at ``settle_speed`` (vertical transients die;
   every friction element is left in the state the model's own step commits). Centred running
   on straight track is the same state at every speed except for the velocities, so the state
   at speed V is the settled one with all velocities scaled by V/settle_speed (creepages, the
   ratio of wheel spin to speed, unchanged) and the speed controller's target set to V.
2. **Linearisation.** ``exudyn.solver.ComputeLinearizedSystem`` gives M, K = −∂f/∂q,
   D = −∂f/∂q̇ of the ODE2 equations — the suspension/contact element enters through its
   ``jacobianUserFunction``, so whatever force law the model has (regularised friction: a viscous
   damping F_max/ε; stick elements: their stick stiffness) is what is linearised — and the
   constraint Jacobian C of the two spherical centre pivots. Rotation columns are local rotation
   increments (exudyn-notes.md pitfall 3; C too, checked). The pivot reactions λ (global forces,
   Exudyn's g = p_m1 − p_m0, force on the marker-0 body +λ) are frozen: their moment
   r × (Rᵀ F) on a rotating body adds the geometric stiffness K_λ = −r̃·(RᵀF)~ (the
   car body's pendulum/inverted-pendulum roll term), :func:`joint_geometric_stiffness`.
3. **Spin.** A wheelset's local axes turn with its spin Ω = ω_y. The equations are written in
   the non-spinning axle frame (which coincides with the body axes at the despun equilibrium,
   :func:`wagon_model.wheel_rail.remove_spin`): ω̇_ns = ω̇_b + Ω·ŷ × ω, i.e. the damping matrix
   gets −M_rot·Ω·Y (Y v = ŷ × v) on the wheelset rotations (with Exudyn's gyroscopic term
   (I_y − I_x)Ω this is the classical I_y·Ω·ψ̇ roll moment); δθ̇_ns = δω. The spin angle is
   cyclic (no force depends on it) and is dropped from the positions; the spin rate stays a
   velocity state (longitudinal creep).
4. **Constraints.** Null-space projection: velocities δv = T_v z_v with C T_v = 0, positions
   (without the spin angles) δp = T_p z_p; first-order system
   ż_p = T_pᵀ S T_v z_v,  (T_vᵀ M T_v) ż_v = −T_vᵀ (K + K_λ)_{:,p} T_p z_p − T_vᵀ D' T_v z_v
   (:func:`constrained_state_matrix`).
5. **Drive.** The proportional speed controller (drawbar force on the car body) is kept: with
   the vehicle's longitudinal position cyclic it contributes one zero and one real eigenvalue
   ≈ −gain·(controller mass / vehicle mass); both are non-oscillatory and never selected as
   hunting.
6. **Hunting mode.** Among oscillatory eigenvalues (Im λ > 0, ζ < 0.9), the modes with at
   least ``hunting_share`` (0.3) of their kinetic energy in wheelset lateral and yaw motion; per
   speed the one with the largest real part. Linear critical speed: the lowest speed where its real part crosses 0 (grid, then
   bisection); frequency f = Im λ/2π, wavelength V/f, damping ratio ζ = −Re λ/|λ|.

Units: SI (m, s, m/s, Hz, rad/s).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from railwear._interrupt import deferred_interrupt
from railwear.wagon_model.errors import SimulationError

#: default share of wheelset lateral + yaw kinetic energy that makes a mode "hunting-type" [-]
HUNTING_SHARE = 0.3
#: modes damped more than this are not oscillations and never the hunting mode [-]
MAX_HUNTING_DAMPING = 0.9


def friction_free(wagon):
    """The wagon without dry friction: Lenoir μ, side-bearer μ and centre-pivot μ = 0."""
    return replace(wagon, primary=replace(wagon.primary, lenoir_mu=0.0),
                   side_bearer=replace(wagon.side_bearer, mu=0.0),
                   centre_pivot=replace(wagon.centre_pivot, mu=0.0))


def _skew(r) -> np.ndarray:
    """r̃ with r̃ v = r × v."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def geometric_stiffness_block(r_local, R, force) -> np.ndarray:
    """K_λ = −r̃·f̃ (3×3, local rotation increments) of a fixed global ``force`` [N] acting at
    the body-local point ``r_local`` [m] of a body with rotation matrix R: the moment
    τ = r × (Rᵀ F) changes by r̃ (RᵀF)~ δθ when the body turns by δθ (local increment)."""
    f = np.asarray(R, float).T @ np.asarray(force, float)
    return -_skew(r_local) @ _skew(f)


def joint_geometric_stiffness(mbs, ae: np.ndarray, n_ode2: int) -> np.ndarray:
    """Geometric stiffness (n_ode2 × n_ode2) of the frozen reactions λ = ``ae`` of all
    ``ObjectJointSpherical`` in ``mbs`` (Exudyn: g = p_m1 − p_m0, the marker-0 body gets +λ,
    the marker-1 body −λ), at the current (initial) configuration."""
    import exudyn as exu

    K = np.zeros((n_ode2, n_ode2))
    OV, ini = exu.OutputVariableType, exu.ConfigurationType.Initial
    for i in range(mbs.systemData.NumberOfObjects()):
        ob = mbs.GetObject(i)
        if ob["objectType"] != "JointSpherical":
            continue
        lam = np.asarray(ae[mbs.systemData.GetObjectLTGAE(i)], float)
        for m, sign in zip(ob["markerNumbers"], (1.0, -1.0)):
            mk = mbs.GetMarker(m)
            body = mk.get("bodyNumber")
            if body is None or "nodeNumber" not in mbs.GetObject(body):
                continue                                    # ground
            nd = mbs.GetObject(body)["nodeNumber"]
            ltg = mbs.systemData.GetNodeLTGODE2(nd)
            if len(ltg) != 6:
                continue
            R = np.asarray(mbs.GetNodeOutput(nd, OV.RotationMatrix, configuration=ini)).reshape(3, 3)
            rot = np.asarray(ltg[3:6])
            K[np.ix_(rot, rot)] += geometric_stiffness_block(mk["localPosition"], R, sign * lam)
    return K


def spin_correction(M: np.ndarray, rot_index, omega: float) -> np.ndarray:
    """Term −M_rot·Ω·Y added to the damping matrix of a body whose local axes spin at Ω [rad/s]
    about local y, to write its rotational equations in the non-spinning frame:
    ω̇_ns = ω̇_b + Ω ŷ × ω  (Y v = ŷ × v = (v_z, 0, −v_x)). ``rot_index``: its 3 rotation rows."""
    Y = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    Dc = np.zeros_like(M)
    r = np.asarray(rot_index)
    Dc[np.ix_(r, r)] = -M[np.ix_(r, r)] @ (omega * Y)
    return Dc


def _null_space(G: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Orthonormal basis of the null space of G (columns)."""
    n = G.shape[1]
    if G.size == 0:
        return np.eye(n)
    u, s, vt = np.linalg.svd(G)
    rank = int(np.sum(s > tol * max(1.0, s.max())))
    return vt[rank:].T.copy()


def constrained_state_matrix(M, K, D, G, positions):
    """First-order system matrix A (ż = A z) of M δv̇ + D δv + K δq = −Gᵀ λ, G δv = 0, with
    position coordinates ``positions`` (indices into q; the others are cyclic: no force depends
    on them, their K columns are dropped) and δq̇_p = δv_p. Returns (A, T_p, T_v): z =
    (z_p, z_v), δq_p = T_p z_p, δv = T_v z_v (null-space bases of G)."""
    M, K, D = (np.asarray(a, float) for a in (M, K, D))
    n = M.shape[0]
    p = np.asarray(positions, dtype=int)
    G = np.zeros((0, n)) if G is None else np.asarray(G, float)
    Tv = _null_space(G)
    Tp = _null_space(G[:, p])
    Mr = Tv.T @ M @ Tv
    Kr = Tv.T @ K[:, p] @ Tp
    Dr = Tv.T @ D @ Tv
    Sr = Tp.T @ Tv[p, :]
    np_, nv = Tp.shape[1], Tv.shape[1]
    A = np.zeros((np_ + nv, np_ + nv))
    A[:np_, np_:] = Sr
    A[np_:, :np_] = -np.linalg.solve(Mr, Kr)
    A[np_:, np_:] = -np.linalg.solve(Mr, Dr)
    return A, Tp, Tv


def linear_response(A, Tp, Tv, positions, n: int, dv0, times) -> np.ndarray:
    """Displacements δq(t) (len(times) × n; cyclic coordinates 0) of the linear system
    ż = A z (:func:`constrained_state_matrix`) released from the equilibrium with the velocity
    perturbation ``dv0`` (n,; projected on the constraints, δv = T_v T_vᵀ dv0):
    z(t) = X e^{Λt} X⁻¹ z0."""
    npos = Tp.shape[1]
    z0 = np.concatenate([np.zeros(npos), Tv.T @ np.asarray(dv0, float)])
    lam, X = np.linalg.eig(A)
    c = np.linalg.solve(X, z0)
    Z = (X[:npos] @ (c[:, None] * np.exp(np.outer(lam, np.asarray(times, float))))).real
    out = np.zeros((len(times), n))
    out[:, np.asarray(positions, int)] = (Tp @ Z).T
    return out


def energy_share(M: np.ndarray, dv: np.ndarray, index) -> float:
    """Share of the kinetic energy δvᴴ M δv of the complex mode velocity ``dv`` in the
    coordinates ``index`` (diagonal part of M) [-]."""
    idx = np.asarray(index, dtype=int)
    total = float(np.real(np.conj(dv) @ M @ dv))
    part = float(np.sum(np.diag(M)[idx] * np.abs(dv[idx]) ** 2))
    return part / total if total > 0 else 0.0


def damping_ratio(lam) -> np.ndarray:
    """ζ = −Re λ / |λ| [-]."""
    lam = np.asarray(lam)
    return -lam.real / np.abs(lam)


@dataclass
class Modes:
    """Eigen-analysis at one speed: all eigenvalues [1/s] and, for the oscillatory ones
    (Im λ > 0), the wheelset lateral + yaw kinetic-energy share; the least-damped (largest
    Re λ) hunting-type mode (NaN if none)."""

    speed: float
    eigenvalues: np.ndarray
    oscillatory: np.ndarray           #: eigenvalues with Im > 0
    wheelset_share: np.ndarray        #: per oscillatory eigenvalue [-]
    hunting: complex                  #: least-damped hunting-type eigenvalue (nan if none)
    hunting_share: float
    #: least-damped oscillatory eigenvalue of any kind (e.g. car-body lateral/yaw "body hunting")
    least_damped: complex = complex(math.nan, math.nan)

    @property
    def frequency(self) -> float:
        """Hunting frequency f = Im λ / 2π [Hz]."""
        return self.hunting.imag / (2 * math.pi)

    @property
    def damping_ratio(self) -> float:
        return float(damping_ratio(self.hunting)) if np.isfinite(self.hunting) else math.nan

    @property
    def wavelength(self) -> float:
        """V / f [m]."""
        return self.speed / self.frequency if self.frequency > 0 else math.nan


class LinearisedWagon:
    """A settled :class:`~wagon_model.model.WagonModel` on straight track and its
    linearisation at any speed (module doc). ``model`` must run on straight track without
    irregularities; :meth:`settle` first."""

    def __init__(self, model):
        self.model = model
        mbs = model.mbs
        sd = mbs.systemData
        self.n = len(sd.GetODE2Coordinates())
        self.ws_nodes = [np.asarray(sd.GetNodeLTGODE2(w[0])) for w in model.wheelsets]
        spin = [int(o[4]) for o in self.ws_nodes]
        self.positions = np.array([i for i in range(self.n) if i not in spin])
        #: wheelset lateral (y) and yaw (local z) coordinates
        self.ws_lat_yaw = np.array([o[k] for o in self.ws_nodes for k in (1, 5)])
        self.base = None
        self.base_speed = math.nan

    def settle(self, speed: float, duration: float) -> dict:
        """Run ``duration`` s at the constant ``speed`` [m/s]; the reached state becomes the
        equilibrium (returned)."""
        m = self.model
        m.speed_v[:] = speed
        m.run(duration)
        st = m.state()
        self.base, self.base_speed = st, float(speed)
        return st

    def state_at(self, speed: float) -> dict:
        """The equilibrium at ``speed`` [m/s]: the settled state with velocities scaled."""
        if self.base is None:
            raise SimulationError("settle() the model first", "LinearisedWagon")
        st = {k: np.array(v, copy=True) for k, v in self.base.items()}
        st["ode2_t"] = st["ode2_t"] * (speed / self.base_speed)
        return st

    def matrices(self, speed: float):
        """(M, K, D, G, ae) at ``speed`` [m/s]: Exudyn's linearised ODE2 system with the
        frozen pivot reactions' geometric stiffness added to K and the spin correction to D;
        G (n_ae × n) the constraint Jacobian."""
        import exudyn as exu

        m = self.model
        st = self.state_at(speed)
        m.speed_v[:] = speed
        m.restore_state(st)
        ss = exu.SimulationSettings()
        ss.solution.file.write = False
        ss.linearSolver.solverType = exu.LinearSolverType.EigenDense
        with deferred_interrupt():     # Ctrl-C in a user function: KeyboardInterrupt, not an Exudyn error
            out = exu.solver.ComputeLinearizedSystem(m.mbs, ss, returnConstraintJacobian=True)
        M, K, D = (np.array(a, float) for a in out[:3])
        C = out[3] if len(out) > 3 else []
        G = np.asarray(C, float).T if np.size(C) else np.zeros((0, self.n))
        ae = np.asarray(st["ae"], float)
        K = K + joint_geometric_stiffness(m.mbs, ae, self.n)
        qt = st["ode2_t"]
        for o in self.ws_nodes:
            D = D + spin_correction(M, o[3:6], float(qt[o[4]]))
        return M, K, D, G, ae

    def system(self, speed: float):
        """(A, T_p, T_v, M) of :func:`constrained_state_matrix` at ``speed`` [m/s]."""
        M, K, D, G, _ = self.matrices(speed)
        A, Tp, Tv = constrained_state_matrix(M, K, D, G, self.positions)
        return A, Tp, Tv, M

    def modes(self, speed: float, hunting_share: float = HUNTING_SHARE) -> Modes:
        """Eigenvalues at ``speed`` [m/s] and the least-damped hunting-type mode."""
        A, Tp, Tv, M = self.system(speed)
        lam, vec = np.linalg.eig(A)
        npos = Tp.shape[1]
        osc = lam.imag > 1e-6 * np.maximum(1.0, np.abs(lam))
        shares = np.array([energy_share(M, Tv @ vec[npos:, k], self.ws_lat_yaw) for k in np.nonzero(osc)[0]])
        lo = lam[osc]
        hunt = (shares >= hunting_share) & (damping_ratio(lo) < MAX_HUNTING_DAMPING)
        best = complex(math.nan, math.nan)
        share = math.nan
        if hunt.any():
            k = int(np.argmax(np.where(hunt, lo.real, -np.inf)))
            best, share = complex(lo[k]), float(shares[k])
        # undamped modes (the axlebox pitch on its springs, Re = ±1e-14) are left out
        lo_any = lo[np.abs(lo.real) > 1e-9 * np.abs(lo)] if lo.size else lo
        least = complex(lo_any[np.argmax(lo_any.real)]) if lo_any.size else complex(math.nan, math.nan)
        return Modes(float(speed), lam, lo, shares, best, share, least)


def _lowest_crossing(fn, speeds, tol):
    """Lowest speed where fn (max Re λ of the hunting modes) crosses 0 from below, on the grid
    then by bisection to ``tol`` [m/s]; (speed, status) with status 'found', 'stable' (no
    crossing) or 'unstable' (fn ≥ 0 at the first speed)."""
    vals = [fn(v) for v in speeds]
    if vals[0] >= 0:
        return float(speeds[0]), "unstable"
    for a, b, fa, fb in zip(speeds[:-1], speeds[1:], vals[:-1], vals[1:]):
        if fa < 0 <= fb:
            lo, hi = float(a), float(b)
            while hi - lo > tol:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if fn(mid) < 0 else (lo, mid)
            return 0.5 * (lo + hi), "found"
    return math.nan, "stable"


@dataclass
class LinearStabilityResult:
    """Linear stability of one wagon configuration over a speed range (SI)."""

    friction: bool                       #: friction elements as in the model (True) or μ = 0
    speeds: np.ndarray                   #: (n,) m/s
    real_part: np.ndarray                #: (n,) Re λ of the least-damped hunting mode [1/s]
    frequency: np.ndarray                #: (n,) its frequency [Hz]
    damping_ratio: np.ndarray            #: (n,) its damping ratio [-]
    #: lowest speed with Re λ ≥ 0 [m/s] (nan: none in range; the first speed if already unstable there)
    critical_speed: float
    status: str                          #: 'found' | 'stable' (in range) | 'unstable' (at the first speed)
    critical_frequency: float = math.nan   #: Hz
    critical_wavelength: float = math.nan  #: m
    #: (n,) Re λ of the least-damped oscillatory mode of any kind (undamped ones left out) [1/s]
    real_part_any: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: lowest speed where any oscillatory mode has Re λ > 0 [m/s], and its status — any mode,
    #: also non-lateral ones (below ~5 km/h a wheelset longitudinal/spin mode of the creep law)
    critical_speed_any: float = math.nan
    status_any: str = ""
    n_states: int = 0
    settle_speed: float = math.nan
    wall_time: float = 0.0
    notes: list = field(default_factory=list)


def linear_stability(wagon, tables, speeds, *, friction: bool = True, gauge: float = 1.435, mu: float | None = None,
                     settle_speed: float = 10.0, settle_time: float = 1.0, step: float = 5e-3,
                     hunting_share: float = HUNTING_SHARE, tol: float = 0.05, model=None) -> LinearStabilityResult:
    """Eigenvalue analysis of the wagon (``SgnssWagon``, contact ``tables`` as for
    :class:`~wagon_model.model.WagonModel`) on straight track at ``speeds`` [m/s, increasing]:
    with the model's friction (``friction=True``) or friction-free (:func:`friction_free`).
    Critical speed by bisection to ``tol`` [m/s]; see the module doc for the method. ``model``:
    a prebuilt WagonModel on straight track to use instead (its own wagon, so ``friction``,
    ``gauge``, ``mu`` and ``step`` are then not applied)."""
    import time

    from railwear.wagon_model.model import WagonModel
    from railwear.wagon_model.track import Track, straight

    t0 = time.perf_counter()
    speeds = np.asarray(speeds, float)
    if speeds.ndim != 1 or speeds.size < 2 or not np.all(np.diff(speeds) > 0) or speeds[0] <= 0:
        raise SimulationError("need ≥ 2 positive, strictly increasing speeds", "speeds")
    if not 0.0 < hunting_share < 1.0:
        raise SimulationError(f"must lie in (0, 1), got {hunting_share!r}", "hunting_share")
    if settle_time <= 0 or settle_speed <= 0:
        raise SimulationError("settle_time and settle_speed must be positive", "settle_time")
    wg = wagon if friction else friction_free(wagon)
    if model is None:
        length = 40.0 + settle_speed * settle_time + 60.0
        sample = Track([straight(length)], nominal_gauge=gauge).sample(0.25)
        model = WagonModel(wg, tables, sample, settle_speed, s_start=20.0, y0=0.0, mu=mu, step=step)
    lin = LinearisedWagon(model)
    lin.settle(settle_speed, settle_time)
    cache = {}

    def modes(v):
        if v not in cache:
            cache[v] = lin.modes(v, hunting_share)
        return cache[v]

    def re(v):
        h = modes(v).hunting
        return h.real if np.isfinite(h) else -math.inf

    def re_any(v):
        h = modes(v).least_damped
        return h.real if np.isfinite(h) else -math.inf

    vc, status = _lowest_crossing(re, speeds, tol)
    vc_any, status_any = _lowest_crossing(re_any, speeds, tol)
    grid = [modes(v) for v in speeds]
    res = LinearStabilityResult(
        friction=friction, speeds=speeds, real_part=np.array([g.hunting.real for g in grid]),
        frequency=np.array([g.frequency for g in grid]), damping_ratio=np.array([g.damping_ratio for g in grid]),
        critical_speed=vc, status=status, n_states=int(grid[0].eigenvalues.size), settle_speed=settle_speed,
        real_part_any=np.array([g.least_damped.real for g in grid]), critical_speed_any=vc_any,
        status_any=status_any)
    if status != "stable":
        mc = modes(vc)
        res.critical_frequency, res.critical_wavelength = mc.frequency, mc.wavelength
    res.wall_time = time.perf_counter() - t0
    return res
