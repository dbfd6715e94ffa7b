"""The Exudyn wagon model: static equilibrium, kinematic wavelength, steady curving, derailment.

Short simulations of the full model (15 bodies, Y25 force laws, 8 wheel–rail contacts); the
issue-5 checks with the tolerances stated there.
"""
import math

import numpy as np
import pytest

from railwear.contact.conicity import equivalent_conicity
from railwear.contact.profiles import rail_60e1, s1002
from railwear.wagon_model.errors import DerailmentError
from railwear.wagon_model.model import WagonModel
from railwear.wagon_model.parameters import CentrePivot, SideBearer, PrimarySuspension, SgnssWagon
from railwear.wagon_model.track import Track, arc, clothoid, straight
from railwear.wagon_model.contact_tables import dynamics_table
from railwear.wagon_model.wheel_rail import R_N, R_WHEEL_Y

MM = 1e-3


@pytest.fixture(scope="module")
def table():
    return dynamics_table(s1002(), rail_60e1("1/40"))


@pytest.fixture(scope="module")
def straight_track():
    return Track([straight(300.0)]).sample(0.25)


@pytest.mark.parametrize("load,deflection_mm", [("laden", 50.7), ("tare", 17.7)])
def test_static_equilibrium(table, straight_track, load, deflection_mm):
    wagon = SgnssWagon(load)
    m = WagonModel(wagon, table, straight_track, 10.0)
    r = m.run(1.5)
    Q = r.Q[r.time > 1.0].mean(axis=0)
    # each wheel load = total weight / 8 within 1 % (issue 5)
    np.testing.assert_allclose(Q, wagon.static_wheel_load, rtol=0.01)
    # spring-set deflection = hand calculation (domain brief §13): 17.7 / 50.7 mm
    primary = m.susp_out[:16, 2] + m.static_spring_deflection
    assert primary.mean() == pytest.approx(deflection_mm * MM, abs=0.2 * MM)
    assert r.speed[-1] == pytest.approx(10.0, abs=0.02)


def _crossings(x, y):
    k = np.nonzero(np.sign(y[1:]) != np.sign(y[:-1]))[0]
    return x[k] - y[k] * (x[k + 1] - x[k]) / (y[k + 1] - y[k])


def test_kinematic_wavelength_rigid_bogie_klingel(table, straight_track):
    """Wagon released with a 3 mm lateral offset at 10 m/s: the motion decays and its wavelength
    matches the rigid-bogie Klingel formula λ = 2π√(b0·r0/tanγe)·√(1 + (a/b0)²) for the table's
    equivalent conicity at the oscillation's amplitude, within 15 %. The formula assumes wheelsets
    held rigidly in the frame and a bogie free to yaw, so the primary's guide clearance is set to
    zero, the Lenoir shoes' stick stiffness raised to 20 MN/m (they hold the axleboxes laterally:
    with 5 MN/m the first half-wave is 9.7 m, with 20 / 50 MN/m 10.7 / 11.0 m against Klingel's
    12.0 m), and the side-bearer and pivot friction, whose stick restrains the bogie's yaw against
    the car body, is off."""
    rigid = PrimarySuspension(longitudinal_clearance=0.0, lenoir_stick_stiffness=20e6)
    wagon = SgnssWagon("laden", primary=rigid, side_bearer=SideBearer(mu=0.0), centre_pivot=CentrePivot(mu=0.0))
    m = WagonModel(wagon, table, straight_track, 10.0, y0=3 * MM)
    r = m.run(6.0)
    y, x = r.wheelset_y[:, 0], r.s
    zc = _crossings(x, y)
    assert zc.size >= 3
    half = zc[1] - zc[0]
    amp = np.max(np.abs(y[(x > zc[0]) & (x < zc[1])]))
    con = equivalent_conicity(table.y / MM, table.rolling_radius_difference() / MM, [amp / MM])[0]
    b0, r0, a = 0.75, 0.46, 0.9
    klingel = 2 * math.pi * math.sqrt(b0 * r0 / con) * math.sqrt(1 + (a / b0) ** 2)
    assert 2 * half == pytest.approx(klingel, rel=0.15)
    assert np.max(np.abs(y[r.time > 5.0])) < 0.2 * 3 * MM      # decays below the critical speed


def _curve_run(table, sign, wagon=None, model=False):
    R, V = 300.0 * sign, 40 / 3.6
    u = 1.5 * V**2 / (9.81 * 300.0) * sign                       # balanced: cant deficiency 0
    track = Track([straight(30.0), clothoid(30.0, None, R, 0.0, u), arc(250.0, R, u)]).sample(0.25)
    m = WagonModel(wagon or SgnssWagon("laden"), table, track, V, s_start=15.0)
    r = m.run(20.0, sample_every=4)
    return (r, m) if model else r


def test_steady_curve_r300(table):
    """R = 300 m, cant deficiency 0, 40 km/h: leading wheelsets with a positive angle of attack
    and outer-wheel flange(-root) contact, trailing wheelsets nearer the centre, quasi-static
    Y/Q < 0.8; reversing the curve mirrors every quantity."""
    runs = {sign: _curve_run(table, sign) for sign in (1.0, -1.0)}
    for sign, r in runs.items():
        k = r.time > 16.0
        aoa = r.angle_of_attack(sign)[k].mean(axis=0)
        y = r.wheelset_y[k].mean(axis=0)
        assert aoa[0] > 1e-3 and aoa[2] > 1e-3                   # leading wheelsets 1 and 3
        assert abs(aoa[1]) < 0.3 * aoa[0] and abs(aoa[3]) < 0.3 * aoa[2]
        assert np.all(np.abs(y[[1, 3]]) < np.abs(y[[0, 2]]))     # trailing nearer the centre
        outer = 1 if sign > 0 else 0                             # left-hand curve: right rail outer
        rec = r.record[k]
        for ws in (0, 2):
            w = 2 * ws + outer
            loaded = rec[:, w, :, R_N] > 1e3
            assert np.all(np.any(loaded & (rec[:, w, :, R_WHEEL_Y] < -20 * MM), axis=1))
        YQ = np.abs(r.Y[k] / r.Q[k])
        assert YQ.max() < 0.8
    a, b = runs[1.0], runs[-1.0]
    ka, kb = a.time > 16.0, b.time > 16.0
    np.testing.assert_allclose(a.wheelset_y[ka].mean(0), -b.wheelset_y[kb].mean(0), atol=0.05 * MM)
    Qa, Qb = a.Q[ka].mean(0), b.Q[kb].mean(0)
    np.testing.assert_allclose(Qa.reshape(4, 2), Qb.reshape(4, 2)[:, ::-1], rtol=0.01)


def test_k_outer_moves_the_guidance_r300(table):
    """Study input k_outer (k_co + k_ci fixed): a stiffer outer spring loads the Lenoir link more,
    which stiffens the wheelset guidance (pendulum Q_L/L), so where the guide stop is soft enough
    for that stiffness to matter (a 10 MN/m stop), the leading wheelsets' angle of attack in
    R = 300 m rises with k_outer (paper §4.4, Fig. 13): measured 2.95 → 3.00 mrad (298 → 798
    kN/m), and their spring sets deflect less. The leading wheelsets sit on the ±1 mm guide
    stops (deflection ≈ 1.6 mm); with the calibrated metal-to-metal stop (50 MN/m) the stop
    carries the yaw and the angle of attack changes by < 1 % (3.84 mrad at both)."""
    aoa, defl = {}, {}
    for k in (298e3, 798e3):
        prim = PrimarySuspension(k_long_bump=10e6).with_k_outer(k)
        r, m = _curve_run(table, 1.0, SgnssWagon("laden", primary=prim), model=True)
        kk = r.time > 16.0
        aoa[k] = r.angle_of_attack(1.0)[kk].mean(axis=0)
        defl[k] = np.abs(m.susp_out[:4, 0])            # wheelset 1's four spring sets, end state
    for ws in (0, 2):
        assert aoa[798e3][ws] > aoa[298e3][ws] * 1.005
    c = SgnssWagon("laden").primary.longitudinal_clearance
    assert np.all(defl[298e3] > c) and np.all(defl[798e3] > c)      # on the guide stops
    assert np.all(defl[798e3] < defl[298e3])                        # stiffer guidance deflects less


def test_derailment_detected_and_results_kept():
    """A table covering only ±2 mm forces the wheelsets out of range in the curve: the run stops
    with a DerailmentError that says where, and the samples up to then stay readable."""
    narrow = dynamics_table(s1002(), rail_60e1("1/40"), y_max=2 * MM)
    track = Track([straight(30.0), clothoid(20.0, None, 200.0, 0.0, 0.0), arc(200.0, 200.0, 0.0)]).sample(0.25)
    m = WagonModel(SgnssWagon("tare"), narrow, track, 12.0, s_start=15.0)
    with pytest.raises(DerailmentError, match=r"wheelset \d left the contact-table range .* s = ") as err:
        m.run(10.0)
    res = err.value.result
    assert res.status == "failed" and res.time.size > 10
    assert np.all(np.isfinite(res.record))


def test_contact_samples_hand_over(table, straight_track):
    from railwear.wear.samples import ContactSamples

    m = WagonModel(SgnssWagon("tare"), table, straight_track, 8.0)
    samples = ContactSamples.from_mapping(m.run(0.5, sample_every=2).contact_samples())
    assert samples.normal_force.shape[1:] == (8, 3)
    assert np.all(samples.normal_force[samples.valid] > 0)
    np.testing.assert_allclose(samples.dt[1:], 0.01, rtol=1e-6)


def test_restart_from_saved_state_continues_the_run(table, tmp_path):
    """A run paused at 3 s, saved, and restarted in a NEW model continues the uninterrupted run:
    wheelset positions within 1 µm and wheel loads within 0.01 % at 6 s (R = 300 m curve)."""
    from railwear.wagon_model.model import load_state, save_state

    R, V = 300.0, 40 / 3.6
    u = 1.5 * V**2 / (9.81 * R)
    track = Track([straight(30.0), clothoid(30.0, None, R, 0.0, u), arc(250.0, R, u)]).sample(0.25)
    wagon = SgnssWagon("laden")
    whole = WagonModel(wagon, table, track, V, s_start=15.0).run(6.0, sample_every=4)
    first = WagonModel(wagon, table, track, V, s_start=15.0)
    first.run(3.0, sample_every=4)
    save_state(first.state(), tmp_path / "state.npz")
    second = WagonModel(wagon, table, track, V, s_start=15.0)
    second.restore_state(load_state(tmp_path / "state.npz"))
    r = second.run(3.0, sample_every=4)
    assert r.time[0] > 3.0 and r.time[-1] == pytest.approx(whole.time[-1])
    np.testing.assert_allclose(r.wheelset_y[-1], whole.wheelset_y[-1], atol=1e-6)
    np.testing.assert_allclose(r.Q[-1], whole.Q[-1], rtol=1e-4)
    # the same model also continues where it stopped
    again = first.run(3.0, sample_every=4)
    np.testing.assert_allclose(again.s[-1], whole.s[-1], atol=1e-4)


def test_a_continued_run_writes_into_the_first_runs_buffers(table, straight_track):
    """``run(continue_from=(result, k))`` (a retry from a checkpoint): the samples from k on are
    the new run's, those before k are kept, all in the first run's buffers (no copy while they
    have room), grown by a copy when they have not; a foreign result is refused."""
    from railwear.wagon_model.errors import SimulationError

    m = WagonModel(SgnssWagon("tare"), table, straight_track, 8.0)
    first = m.run(1.0, sample_every=2, record="samples")
    k = first.time.size // 2
    kept = first.sample_fields[:, :k].copy()
    again = m.run(0.3, sample_every=2, record="samples", continue_from=(first, k))
    assert again.time.base is first.buffers["T"] and again.sample_fields.base is first.buffers["SF"]
    assert again.time.size > k and np.all(np.diff(again.time[k:]) > 0) and again.time[k] > first.time[-1]
    np.testing.assert_array_equal(again.sample_fields[:, :k], kept)
    longer = m.run(2.0, sample_every=2, record="samples", continue_from=(again, again.time.size))
    assert longer.time.base is not first.buffers["T"]             # no room left: grown
    np.testing.assert_array_equal(longer.time[:again.time.size], again.time)
    assert np.all(np.diff(longer.time) > 0)
    with pytest.raises(SimulationError, match="continue_from"):
        m.run(0.1, record="all", continue_from=(first, 1))      # its buffers hold samples, not records


def test_a_continued_run_that_fails_before_its_first_checkpoint_keeps_the_earlier_samples(table, straight_track):
    """A continuing run's start is its first checkpoint *with the samples before it*: a retry
    from it must not overwrite the earlier parts' samples (it did: a full-line pass whose retry
    followed a step-zone boundary or another retry within 100 m kept only the km after it)."""
    from railwear.wagon_model.errors import DerailmentError

    m = WagonModel(SgnssWagon("laden"), table, straight_track, 10.0)
    first = m.run(0.5, sample_every=2, record="samples", checkpoint_every=100.0)
    k = first.time.size
    m.lift_limit = -1.0           # every loaded wheel "lifts": the next run fails at its first step
    with pytest.raises(DerailmentError) as info:
        m.run(0.5, sample_every=2, record="samples", checkpoint_every=100.0, continue_from=(first, k))
    state, k_cp = info.value.result.checkpoint
    assert k_cp == k and state["time"] == pytest.approx(first.time[-1], abs=0.02)


def test_saved_state_errors(table, straight_track, tmp_path):
    from railwear.wagon_model.errors import SimulationError
    from railwear.wagon_model.model import load_state

    bad = tmp_path / "bad.npz"
    np.savez(bad, time=np.array(0.0))
    with pytest.raises(SimulationError, match="not a wagon state"):
        load_state(bad)
    (tmp_path / "junk.npz").write_text("no")
    with pytest.raises(SimulationError, match="cannot read"):
        load_state(tmp_path / "junk.npz")
    m = WagonModel(SgnssWagon("tare"), table, straight_track, 10.0)
    st = m.state()
    st["ode2"] = st["ode2"][:-1]
    with pytest.raises(SimulationError, match="coordinates"):
        m.restore_state(st)


def test_wheel_rail_damping_reaches_the_contact_law(table, straight_track):
    """SgnssWagon.wheel_rail_damping is the c of N = N_Hertz + c·δ' (default 10 kN s/m)."""
    from railwear.wagon_model.wheel_rail import P_DAMP

    m = WagonModel(SgnssWagon("tare"), table, straight_track, 8.0)
    assert m.contact.par[P_DAMP] == 10e3
    m.close()
    m = WagonModel(SgnssWagon("tare", wheel_rail_damping=2e5), table, straight_track, 8.0)
    assert m.contact.par[P_DAMP] == 2e5
    m.close()


def test_wheel_clearance_and_lift_limit(table, straight_track):
    """Loaded wheels: clearance = minus the vertical Hertz approach (~0.1 mm at 100 kN), lift 0;
    a lift limit below that stops the run at once with a DerailmentError naming the wheel."""
    from railwear.wagon_model.wheel_rail import R_CLEAR

    wagon = SgnssWagon("laden")
    m = WagonModel(wagon, table, straight_track, 10.0)
    r = m.run(1.0)
    clear = r.record[-1, :, 0, R_CLEAR]
    assert np.all(clear < 0) and np.all(clear > -0.3 * MM)
    assert np.all(r.wheel_lift == 0.0)
    m = WagonModel(wagon, table, straight_track, 10.0, lift_limit=-2.0 * float(np.max(np.abs(clear))))
    with pytest.raises(DerailmentError, match=r"wheel \dL|wheel \dR"):
        m.run(1.0)


def test_remove_spin_keeps_the_axle_and_the_angular_velocity():
    """Turning a wheelset back by its spin angle changes neither its axle direction nor its global
    angular velocity, and leaves no spin (R[2, 0] = 0 for R = Rz·Rx); rotation vectors round-trip."""
    from railwear.wagon_model.rotations import rotation_matrix, rotation_vector
    from railwear.wagon_model.wheel_rail import remove_spin

    rng = np.random.default_rng(3)
    for _ in range(20):
        v = rng.normal(size=3) * rng.uniform(0.1, 3.0)
        R = rotation_matrix(*v)
        np.testing.assert_allclose(rotation_matrix(*rotation_vector(R)), R, atol=1e-12)
    qref = np.array([10.0, 0.0, 0.46, 0.02, 0.0, 0.0, 20.0, 0.0, 0.46, 0.0, 0.0, 0.0])
    q = np.concatenate([[0.1, 0.002, 0.0], [0.01, 2.5, 0.3], [0.0, -0.001, 0.0], [-0.02, -1.7, 0.05]])
    qt = np.concatenate([[14.0, 0.0, 0.0], [0.01, 30.0, -0.02], [14.0, 0.0, 0.0], [0.0, 30.2, 0.01]])
    before = [(rotation_matrix(*(qref[6 * i + 3:6 * i + 6] + q[6 * i + 3:6 * i + 6])), qt[6 * i + 3:6 * i + 6].copy())
              for i in range(2)]
    remove_spin(q, qt, np.array([0, 6]), qref)
    for i, (R0, w0) in enumerate(before):
        R1 = rotation_matrix(*(qref[6 * i + 3:6 * i + 6] + q[6 * i + 3:6 * i + 6]))
        np.testing.assert_allclose(R1[:, 1], R0[:, 1], atol=1e-12)
        np.testing.assert_allclose(R1 @ qt[6 * i + 3:6 * i + 6], R0 @ w0, atol=1e-10)
        assert abs(R1[2, 0]) < 1e-12


def test_allocation_free_kernels_match_their_references():
    """The @kernel helpers of the force element (no allocation, no reference counting) give
    what their reference formulas give: R·exp(ε ẽ_j) for the local rotation (to 1e-15), np.interp
    for the speed profile (clamped ends, to 1e-12)."""
    from scipy.spatial.transform import Rotation

    from railwear.wagon_model.suspension_element import _interp
    from railwear.wagon_model.rotations import local_rotation_into, rotation_into

    rng = np.random.default_rng(5)
    R, out = np.empty((3, 3)), np.empty((3, 3))
    for _ in range(10):
        v = rng.normal(size=3)
        rotation_into(R, *v)
        np.testing.assert_allclose(R, Rotation.from_rotvec(v).as_matrix(), atol=1e-14)
        for j in range(3):
            eps = rng.uniform(-0.1, 0.1)
            local_rotation_into(R, j, eps, out)
            np.testing.assert_allclose(out, R @ Rotation.from_rotvec(eps * np.eye(3)[j]).as_matrix(), atol=1e-15)
    xp = np.cumsum(rng.uniform(0.5, 20.0, 30))
    fp = rng.uniform(5.0, 25.0, 30)
    for x in np.r_[xp[0] - 5.0, xp, rng.uniform(xp[0], xp[-1], 50), xp[-1] + 5.0]:
        assert _interp(x, xp, fp) == pytest.approx(np.interp(x, xp, fp), abs=1e-12)


def test_kernel_decorator_refuses_allocation():
    """A @kernel function runs without numba's reference counting, so it must not allocate;
    numba refuses to compile one that does (the first rule of contact._kernel)."""
    from numba.core.errors import NumbaError

    from railwear.contact._kernel import kernel

    def allocating(n):
        return np.zeros(n).sum()

    f = kernel(allocating)
    with pytest.raises(NumbaError, match="Only accept returning of array|NRT required"):
        f(3)


_KERNEL_RULES = r"""
import importlib, pkgutil, sys
import numpy as np
from numba.core import types
from numba.core.registry import CPUDispatcher
from railwear.contact.profiles import rail_60e1, s1002
from railwear.wagon_model.model import WagonModel
from railwear.wagon_model.parameters import SgnssWagon
from railwear.wagon_model.track import Track, straight
from railwear.wagon_model.contact_tables import dynamics_table

m = WagonModel(SgnssWagon("laden"), dynamics_table(s1002(), rail_60e1("1/40")),
               Track([straight(100.0)]).sample(0.25), 10.0)
q = list(np.zeros(len(m.susp_f)))
m._susp_uf(None, 0.0, 0, q, q)
m._susp_ufj(None, 0.0, 0, q, q, -1.0, -0.01)
n_kernels = n_compiled = 0
for pkg in ("railwear.contact", "railwear.wear", "railwear.wagon_model"):
    for info in pkgutil.iter_modules(importlib.import_module(pkg).__path__):
        mod = importlib.import_module(pkg + "." + info.name)
        for name, d in vars(mod).items():
            if not (isinstance(d, CPUDispatcher) and d.py_func.__module__ == mod.__name__
                    and d.targetoptions.get("_nrt") is False):
                continue
            n_kernels += 1
            for cres in d.overloads.values():
                n_compiled += 1
                rt = cres.signature.return_type
                parts = rt.types if isinstance(rt, types.BaseTuple) else (rt,)
                if any(isinstance(t, types.Array) for t in parts):
                    sys.exit(f"{mod.__name__}.{name} returns {rt}")
            g = d.py_func.__globals__
            plain = [n for n in d.py_func.__code__.co_names if isinstance(g.get(n), CPUDispatcher)
                     and g[n].targetoptions.get("_nrt") is not False]
            if plain:
                sys.exit(f"{mod.__name__}.{name} calls plain njit {plain}")
print("kernels", n_kernels, "compiled", n_compiled)
"""


def test_kernels_return_no_arrays_and_call_only_kernels(tmp_path):
    """The other two rules of contact._kernel, on every @kernel of the package, compiled afresh
    (own numba cache: a cached caller does not compile its callees) by the model's force and
    Jacobian functions: no kernel returns an array (an uncounted reference would crash its
    caller), and none calls a plain njit function (it would inherit the NRT setting of whichever
    caller compiles it first)."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    out = subprocess.run([sys.executable, "-c", _KERNEL_RULES], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=600)
    assert out.returncode == 0, out.stderr.strip().splitlines()[-3:]
    words = out.stdout.split()
    n_kernels, n_compiled = int(words[words.index("kernels") + 1]), int(words[words.index("compiled") + 1])
    assert n_kernels > 30 and n_compiled > 30, out.stdout


def test_discrete_track_static_and_curving(table, straight_track):
    """Discrete track (a 3-DOF sleeper under each wheelset, paper §2.2): static sleeper deflection
    = (2 Q0 + m_s g)/k_t within 0.5 % with wheel loads W/8 within 1 %; in the R = 300 m curve the
    sleeper's lateral displacement is the wheelset's lateral rail force over k_lateral (reaction)
    and the angles of attack stay within 5 % of the rigid track's."""
    from railwear.wagon_model.parameters import DiscreteTrack

    dt = DiscreteTrack()
    wagon = SgnssWagon("laden", track=dt)
    r = WagonModel(wagon, table, straight_track, 10.0).run(1.5)
    k = r.time > 1.0
    np.testing.assert_allclose(r.Q[k].mean(axis=0), wagon.static_wheel_load, rtol=0.01)
    z_static = -(2 * wagon.static_wheel_load + dt.sleeper_mass * wagon.gravity) / dt.k_vertical
    np.testing.assert_allclose(r.sleeper[k, :, 1].mean(axis=0), z_static, rtol=0.005)
    R, V = 300.0, 40 / 3.6
    u = 1.5 * V**2 / (9.81 * R)
    track = Track([straight(30.0), clothoid(30.0, None, R, 0.0, u), arc(250.0, R, u)]).sample(0.25)
    runs = {d is None: WagonModel(SgnssWagon("laden", track=d), table, track, V, s_start=15.0).run(20.0, sample_every=4)
            for d in (None, dt)}
    rigid, disc = runs[True], runs[False]
    kr, kd = rigid.time > 16.0, disc.time > 16.0
    np.testing.assert_allclose(disc.angle_of_attack(1.0)[kd].mean(0)[[0, 2]],
                               rigid.angle_of_attack(1.0)[kr].mean(0)[[0, 2]], rtol=0.05)
    ws_y_force = disc.Y[kd].reshape(-1, 4, 2).sum(axis=2).mean(axis=0)      # on the wheels
    np.testing.assert_allclose(disc.sleeper[kd, :, 0].mean(axis=0), -ws_y_force / dt.k_lateral,
                               rtol=0.05, atol=1e-7)



def test_rail_inclination_varying_along_the_line():
    """1:40 → 10 m ramp → 1:20 (the Rübeland line has both): one contact table per inclination,
    forces blended on the ramp. After the ramp the contact is that of a constant 1:20 track
    (rail contact position within 0.05 mm, wheel load within 0.5 %), and the wheel loads stay
    within 10 % of static through the ramp (measured: 8.6 %, a short vertical transient where
    the wheelset enters and leaves the ramp at 15 m/s)."""
    from railwear.wagon_model.simulate import plateau_values, simulate_stretch
    from railwear.wagon_model.wheel_rail import R_RAIL_Y

    wagon = SgnssWagon("laden")
    varying = Track([straight(300.0)], inclination=([0.0, 150.0, 160.0, 300.0],
                                                    [1 / 40, 1 / 40, 1 / 20, 1 / 20])).sample(0.25)
    assert plateau_values(varying["inclination"]) == pytest.approx([1 / 40, 1 / 20])
    const = Track([straight(300.0)], inclination=1 / 20).sample(0.25)
    runs = [simulate_stretch(s1002(), lambda t: rail_60e1(t), tr, 15.0, wagon).result for tr in (varying, const)]

    def rail_y(r, i):
        k = np.argmax(r.record[i, 0, :, R_N])
        return r.record[i, 0, k, R_RAIL_Y]

    a, b = runs
    ia, ib = int(np.argmin(np.abs(a.s - 250.0))), int(np.argmin(np.abs(b.s - 250.0)))
    assert rail_y(a, ia) == pytest.approx(rail_y(b, ib), abs=0.05 * MM)
    np.testing.assert_allclose(a.Q[ia], b.Q[ib], rtol=0.005)
    settled = a.time > 1.0                          # after the start's own settling
    np.testing.assert_allclose(a.Q[settled], wagon.static_wheel_load, rtol=0.10)


def test_inclination_outside_the_tables_is_an_error(table):
    from railwear.contact.errors import ContactError
    from railwear.wagon_model.track_arrays import pack_track

    tr = Track([straight(100.0)], inclination=1 / 10).sample(0.5)
    with pytest.raises(ContactError, match="outside the contact tables"):
        pack_track(tr, inclinations=(1 / 40, 1 / 20))
