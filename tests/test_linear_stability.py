"""Linear stability (issue 13): the linearisation machinery on closed-form rigid-body cases, and
the linearised wagon against closed-form kinematics and against the nonlinear model itself.

Real Exudyn, no mocks. The wagon tests share one tare, friction-free model on S1002 / 60E1 1:40
(one contact table for the four wheelsets) settled 1 s at 10 m/s.
"""
import math
from pathlib import Path

import numpy as np
import pytest

from railwear.wagon_model import linear_stability as ls

G = 9.81


def _linearised(mbs):
    import exudyn as exu

    out = exu.solver.ComputeLinearizedSystem(mbs, exu.SimulationSettings(), returnConstraintJacobian=True)
    C = np.asarray(out[3], float).T if len(out) > 3 and np.size(out[3]) else np.zeros((0, len(out[0])))
    return (np.asarray(out[0], float), np.asarray(out[1], float), np.asarray(out[2], float), C)


def test_pendulum_constraint_projection_and_geometric_stiffness():
    """A rigid body hung from the ground by a spherical joint a distance l above its centre of
    mass: the null-space projection with the frozen joint reaction's geometric stiffness
    gives the compound-pendulum frequency ω² = m g l / (I + m l²) about both horizontal axes
    (rel. 1e-6); without the geometric stiffness there is no pendulum at all."""
    import exudyn as exu
    from exudyn import itemInterface as ei

    m, l, Ix, Iy = 40.0, 0.7, 3.0, 5.0
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddObject(ei.ObjectGround())
    nd = mbs.AddNode(ei.NodeRigidBodyRotVecLG(referenceCoordinates=[0.0] * 6))
    body = mbs.AddObject(ei.ObjectRigidBody(nodeNumber=nd, mass=m, inertia=[Ix, Iy, 2.0, 0, 0, 0]))
    mg = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=ground, localPosition=[0.0, 0.0, l]))
    mb = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, 0.0, l]))
    mbs.AddObject(ei.ObjectJointSpherical(markerNumbers=[mg, mb]))
    mbs.AddLoad(ei.LoadForceVector(markerNumber=mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=body)),
                                   loadVector=[0.0, 0.0, -m * G]))
    mbs.Assemble()
    ss = exu.SimulationSettings()     # a few steps at rest: the reaction λ of the hanging body
    ss.solution.file.write = False
    ss.timeIntegration.endTime, ss.timeIntegration.numberOfSteps = 0.01, 10
    ss.timeIntegration.verboseMode = 0
    exu.SolveDynamic(mbs, ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    ae = np.asarray(mbs.systemData.GetAECoordinates(), float)
    assert abs(ae[2]) == pytest.approx(m * G, rel=1e-9)
    mbs.systemData.SetODE2Coordinates(mbs.systemData.GetODE2Coordinates(), configuration=exu.ConfigurationType.Initial)
    M, K, D, Gc = _linearised(mbs)
    Kg = ls.joint_geometric_stiffness(mbs, ae, M.shape[0])
    A, Tp, Tv = ls.constrained_state_matrix(M, K + Kg, D, Gc, np.arange(6))
    assert Tp.shape[1] == 3 and Tv.shape[1] == 3                     # 6 − 3 constraints
    w = np.sort(np.abs(np.linalg.eigvals(A).imag))[::2]
    expected = sorted([0.0, math.sqrt(m * G * l / (Ix + m * l * l)), math.sqrt(m * G * l / (Iy + m * l * l))])
    np.testing.assert_allclose(w, expected, rtol=1e-6, atol=1e-9)
    A0, _, _ = ls.constrained_state_matrix(M, K, D, Gc, np.arange(6))
    assert np.abs(np.linalg.eigvals(A0)).max() < 1e-9                # no restoring moment without K_λ


def test_spin_correction_gives_free_precession_rate():
    """A free axisymmetric body spinning at Ω about its local y axis (the wheelset's axle): in
    the non-spinning frame its axis precesses at ω = I_y Ω / I_x (Euler); Exudyn's body-frame
    gyroscopic damping alone gives (I_y − I_x) Ω / I_x, the spin correction adds the frame
    rotation (rel. 1e-9)."""
    import exudyn as exu
    from exudyn import itemInterface as ei

    Ix, Iy, Om = 592.9, 96.34, 45.0
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nd = mbs.AddNode(ei.NodeRigidBodyRotVecLG(referenceCoordinates=[0.0] * 6, initialVelocities=[0, 0, 0, 0, Om, 0]))
    mbs.AddObject(ei.ObjectRigidBody(nodeNumber=nd, mass=1121.0, inertia=[Ix, Iy, Ix, 0, 0, 0]))
    mbs.Assemble()
    M, K, D, _ = _linearised(mbs)
    rot = [3, 5]                                                      # roll and yaw rates
    body = np.abs(np.linalg.eigvals(-np.linalg.solve(M[np.ix_(rot, rot)], D[np.ix_(rot, rot)])).imag).max()
    assert body == pytest.approx(abs(Iy - Ix) * Om / Ix, rel=1e-9)
    Dn = D + ls.spin_correction(M, [3, 4, 5], Om)
    ns = np.abs(np.linalg.eigvals(-np.linalg.solve(M[np.ix_(rot, rot)], Dn[np.ix_(rot, rot)])).imag).max()
    assert ns == pytest.approx(Iy * Om / Ix, rel=1e-9)


# ---- the wagon -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def table_140():
    """S1002 on 60E1 1:40, the checks' table range (±24 mm)."""
    from railwear.contact.profiles import rail_60e1, s1002
    from railwear.wagon_model.contact_tables import dynamics_table

    return dynamics_table(s1002(), rail_60e1("1/40"), y_max=24e-3)


@pytest.fixture(scope="module")
def wagon_lin(table_140):
    from railwear.wagon_model.model import WagonModel
    from railwear.wagon_model.parameters import SgnssWagon
    from railwear.wagon_model.track import Track, straight

    table = table_140
    wagon = ls.friction_free(SgnssWagon("tare"))
    sample = Track([straight(140.0)]).sample(0.25)
    model = WagonModel(wagon, table, sample, 10.0, s_start=20.0, step=2e-3)
    lin = ls.LinearisedWagon(model)
    lin.settle(10.0, 1.0)
    return lin


def _effective_conicity(lin, dy=1e-6):
    """The conicity the contact kernel sees at the centred wheelset: the N-weighted longitudinal
    creepage of the two wheels of wheelset 1 for a lateral shift ±dy at fixed spin,
    λ = r0·|dξ_L/dy − dξ_R/dy| / 2 (ξ = (V − ω r)/V, so dξ/dy = −(dr/dy)/r0)."""
    from railwear.wagon_model.wheel_rail import R_N, R_VALID, R_XI

    m = lin.model
    idx = np.concatenate(lin.ws_nodes)
    q, qt = lin.base["ode2"][idx], lin.base["ode2_t"][idx]

    def xi(d):
        qq = q.copy()
        qq[1] += d
        m.contact.evaluate(qq, qt)
        r = m.contact.record[0]
        N = r[..., R_N] * (r[..., R_VALID] > 0)
        return (N * r[..., R_XI]).sum(axis=1) / N.sum(axis=1)

    dxi = (xi(dy) - xi(-dy)) / (2 * dy)
    return m.wagon.wheel_radius * abs(dxi[0] - dxi[1]) / 2


def test_low_speed_hunting_is_the_free_wheelset_klingel_motion(wagon_lin):
    """At 2 and 5 m/s the hunting eigenvalue is the kinematic motion: its frequency is
    proportional to V (2 % between the speeds) and its wavelength V/f is the free-wheelset
    Klingel wavelength 2π√(r0·b0/λ) for the kernel's effective conicity λ (b0 = 0.75 m,
    r0 = 0.46 m) within 15 % (the formula neglects gravitational stiffness and the contact-angle
    terms, as the 15 % of test_wagon_model's rigid-bogie check): the Y25 primary is soft against
    the creep forces, far from the rigid bogie whose wavelength is √(1 + (a+/b0)²) = 1.56× longer."""
    lam = _effective_conicity(wagon_lin)
    assert 0.3 < lam < 1.0               # S1002 on 60E1 1:40 centred: two-point contact, high conicity
    L_free = 2 * math.pi * math.sqrt(0.46 * 0.75 / lam)
    L_bogie = L_free * math.sqrt(1 + (0.9 / 0.75) ** 2)
    m2, m5 = wagon_lin.modes(2.0), wagon_lin.modes(5.0)
    assert m5.frequency / m2.frequency == pytest.approx(2.5, rel=0.02)
    for md in (m2, m5):
        assert md.wavelength == pytest.approx(L_free, rel=0.15)
        assert md.wavelength < 0.8 * L_bogie
        assert md.hunting_share >= ls.HUNTING_SHARE


def test_linear_response_matches_the_nonlinear_model(wagon_lin):
    """The linearisation against the nonlinear model itself at 20 m/s: wheelset 1 kicked
    laterally by 0.05 mm/s from the same equilibrium; its lateral displacement over 0.6 s (a
    growing 4.4 Hz oscillation up to ≈ 0.8 µm: the centred running is unstable) from the linear
    system (:func:`linear_response`) and from the Exudyn run (h = 2 ms) differ by less than
    12 % rms of the nonlinear signal (measured 7 %; with a 10× larger kick the difference
    grows to 18 %: the effective conicity of S1002/60E1 1:40 already changes at ~10 µm)."""
    lin = wagon_lin
    V, T, kick = 20.0, 0.6, 0.05e-3
    A, Tp, Tv, M = lin.system(V)
    iy = int(lin.ws_nodes[0][1])
    dv0 = np.zeros(lin.n)
    dv0[iy] = kick
    st = lin.state_at(V)
    st["ode2_t"] = st["ode2_t"] + dv0
    m = lin.model
    m.speed_v[:] = V
    m.restore_state(st)
    r = m.run(T)
    t = r.time - float(st["time"])
    y_nl = r.wheelset_y[:, 0] - float(lin.base["ode2"][iy])
    y_lin = ls.linear_response(A, Tp, Tv, lin.positions, lin.n, dv0, t)[:, iy]
    assert np.abs(y_nl).max() > 2.5 * np.abs(y_nl[t < 0.1]).max()   # it grows
    err = np.sqrt(np.mean((y_lin - y_nl) ** 2)) / np.sqrt(np.mean(y_nl ** 2))
    assert err < 0.12, err


def test_smooth_centred_contact_is_stable_at_low_speed_and_hunts_at_high_speed():
    """With the rails inclined 1:30 the centred S1002 contact has no contact-point jump (low
    centred conicity, λ < 0.1): the friction-free tare wagon is stable at low speed (every
    hunting-type mode damped from 2 to 200 km/h), loses stability at a finite speed below
    800 km/h (measured 497 km/h; 477 km/h when the Lenoir link carried half the spring-set force
    instead of the outer spring's force, half the tare pendulum stiffness), and the unstable mode's wavelength lies between the
    free-wheelset and the rigid-bogie Klingel wavelengths for the kernel's conicity (±15 %)."""
    from railwear.contact.profiles import rail_60e1, s1002
    from railwear.wagon_model.model import WagonModel
    from railwear.wagon_model.parameters import SgnssWagon
    from railwear.wagon_model.track import Track, straight
    from railwear.wagon_model.contact_tables import dynamics_table

    table = dynamics_table(s1002(), rail_60e1("1/30"), y_max=24e-3)
    wagon = ls.friction_free(SgnssWagon("tare"))
    model = WagonModel(wagon, table, Track([straight(140.0)]).sample(0.25), 10.0, s_start=20.0)
    kmh = 1 / 3.6
    res = ls.linear_stability(wagon, table, np.arange(2.0, 801.0, 25.0) * kmh, friction=False, model=model,
                              tol=0.5 * kmh)
    low = res.speeds <= 200 * kmh
    assert not np.any(res.real_part[low] >= 0)     # NaN: no hunting-type mode at that speed
    assert res.status == "found" and 200 * kmh < res.critical_speed < 800 * kmh
    lin = ls.LinearisedWagon(model)
    lin.base = model.state()
    lam = _effective_conicity(lin)
    assert lam < 0.1
    L_free = 2 * math.pi * math.sqrt(0.46 * 0.75 / lam)
    L_bogie = L_free * math.sqrt(1 + (0.9 / 0.75) ** 2)
    assert 0.85 * L_free < res.critical_wavelength < 1.15 * L_bogie


def test_cli_linear_option_errors(capsys):
    """Bad linear-test options give exit status 2 and one line naming the option (checked
    before the case is loaded or any model is built)."""
    from railwear.cases.cli import main

    case = str(Path(__file__).resolve().parents[1] / "railwear" / "examples" / "check_s1002.toml")
    for args, opt in ((["--test", "linear", "--v-min-kmh", "-5"], "--v-min-kmh"),
                      (["--test", "linear", "--v-min-kmh", "80", "--v-max-kmh", "60"], "--v-max-kmh"),
                      (["--test", "linear", "--v-max-kmh", "nan"], "--v-max-kmh"),
                      (["--test", "linear", "--v-step-kmh", "0.001"], "--v-step-kmh"),
                      (["--test", "twist", "--v-max-kmh", "100"], "--v-max-kmh"),
                      (["--test", "stability", "--with-stability"], "--with-stability")):
        assert main(["check", case, *args]) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and opt in lines[0], lines


def test_run_linear_table_json_and_hdf5(table_140, tmp_path):
    """The ``railwear check --test linear`` study on a two-speed grid (the case's wagon, the
    shared contact table): not passed (the tare S1002 wagon on 60E1 1:40 is unstable already at
    5 km/h, with and without friction: ζ < 0), both critical speeds in the verdict table, the
    damping ratio per speed in the JSON values and the HDF5 file."""
    import h5py

    from railwear.cases.checks import run_linear, verdict_lines, write_hdf5
    from railwear.cases.config import load_case
    from railwear.wagon_model.parameters import SgnssWagon

    case = load_case(Path(__file__).resolve().parents[1] / "railwear" / "examples" / "check_s1002.toml")
    r = run_linear(case, 5.0, 10.0, 5.0, setup=(SgnssWagon("tare"), [table_140] * 4))
    assert r.passed is False
    d = r.as_json()
    assert d["speeds_kmh"] == [5.0, 10.0]
    for k in ("friction", "friction_free"):
        assert d[k]["detection"].startswith("unstable")
        assert all(z < 0 for z in d[f"damping_ratio_{k}"])
    text = "\n".join(verdict_lines(case, [r]))
    assert "critical speed, friction [km/h]" in text and "critical speed, friction-free" in text
    write_hdf5(tmp_path / "c.h5", case, [r])
    with h5py.File(tmp_path / "c.h5") as f:
        assert f["linear/damping_ratio_friction"].shape == (2,)
