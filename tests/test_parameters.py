"""Parameters: paper values, derived loads, validation naming the field."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from railwear.wagon_model import errors
from railwear.wagon_model.errors import DerailmentError, ParameterError, SimulationError, TrackError, WagonModelError
from railwear.wagon_model.parameters import (
    P_D_ENGAGE, P_D_STOP, P_K_INNER, P_K_LAT_BUMP, P_K_OUTER, P_LAT_CLEAR, PRIMARY_ARRAY_SIZE, CentrePivot, DiscreteTrack,
    LoadState, PrimarySuspension, RigidBody, SgnssWagon, SideBearer,
)


def test_error_hierarchy_and_message():
    for cls in (ParameterError, TrackError, SimulationError, DerailmentError):
        assert issubclass(cls, WagonModelError) and issubclass(cls, ValueError)
    assert issubclass(DerailmentError, SimulationError)
    e = ParameterError("must be > 0", "PrimarySuspension.k_outer")
    assert e.field == "PrimarySuspension.k_outer" and e.reason == "must be > 0"
    assert str(e) == "PrimarySuspension.k_outer: must be > 0"
    assert set(errors.__all__) >= {"WagonModelError", "ParameterError", "TrackError"}


def test_table1_values_and_derived_travel():
    p = PrimarySuspension()
    assert p.k_outer == 498e3 and p.k_inner is None and p.k_inner_resolved == pytest.approx(808e3)
    assert p.engagement_deflection == pytest.approx(0.026, abs=1e-12)
    assert p.inner_stop_deflection == pytest.approx(0.0926, abs=1e-12)
    assert p.outer_stop_deflection == pytest.approx(0.1175, abs=1e-12)
    assert p.stop_deflection == pytest.approx(0.0926, abs=1e-12)


@pytest.mark.parametrize("k_outer", [298e3, 398e3, 498e3, 598e3, 698e3, 798e3])
def test_study_split_keeps_total(k_outer):
    p = PrimarySuspension().with_k_outer(k_outer)
    assert p.k_outer + p.k_inner_resolved == pytest.approx(1306e3)
    # dataclasses.replace also re-derives k_inner because it is stored unresolved
    q = dataclasses.replace(PrimarySuspension(), k_outer=k_outer)
    assert q.k_inner_resolved == pytest.approx(1306e3 - k_outer)


def test_explicit_k_inner_wins():
    p = PrimarySuspension(k_outer=500e3, k_inner=900e3)
    assert p.k_inner_resolved == 900e3


def test_to_array_layout():
    p = PrimarySuspension(k_outer=298e3, k_lat_bump=5e6)
    a = p.to_array()
    assert a.dtype == np.float64 and a.shape == (PRIMARY_ARRAY_SIZE,)
    assert a[P_K_OUTER] == 298e3 and a[P_K_INNER] == pytest.approx(1008e3)
    assert a[P_D_ENGAGE] == pytest.approx(0.026) and a[P_D_STOP] == pytest.approx(0.0926)
    assert a[P_LAT_CLEAR] == pytest.approx(8e-3) and a[P_K_LAT_BUMP] == pytest.approx(5e6)
    arrays = SgnssWagon(load_state="tare").to_arrays()
    assert set(arrays) == {"primary", "side_bearer", "centre_pivot"}
    assert all(v.dtype == np.float64 and np.all(np.isfinite(v)) for v in arrays.values())


def test_wagon_masses_and_static_loads():
    tare, laden = SgnssWagon(load_state=LoadState.TARE), SgnssWagon(load_state="laden")
    assert tare.car_body.mass == 10_600 and laden.car_body.mass == 70_000
    assert tare.car_body.Izz == 366_177 and laden.car_body.Iyy == 1_998_266
    assert tare.total_mass == pytest.approx(20_074, abs=1)            # brief §8: 20.07 t
    assert tare.static_wheel_load == pytest.approx(24.6e3, rel=0.01)   # Q0 ≈ 24.6 kN
    assert tare.spring_set_static_load == pytest.approx(8.81e3, rel=2e-3)
    assert laden.spring_set_static_load == pytest.approx(45.2e3, rel=2e-3)
    assert tare.pivot_distance == 14.2 and tare.wheelbase == 1.8 and tare.wheel_radius == 0.46
    assert tare.side_bearer.half_spacing == 0.85
    assert tare.track is None
    t = SgnssWagon(load_state="tare", track=DiscreteTrack())
    assert t.track.sleeper_mass == 330 and t.track.k_vertical == 150e6
    assert t.track.roll_stiffness == pytest.approx(150e6 * 0.75 ** 2)


def test_frozen():
    p = PrimarySuspension()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.k_outer = 1.0


@pytest.mark.parametrize("kwargs, field", [
    (dict(k_outer=-1.0), "PrimarySuspension.k_outer"),
    (dict(k_outer=1306e3), "PrimarySuspension.k_outer"),        # no inner stiffness left
    (dict(k_outer=float("nan")), "PrimarySuspension.k_outer"),
    (dict(k_outer="stiff"), "PrimarySuspension.k_outer"),
    (dict(k_inner=-5.0), "PrimarySuspension.k_inner"),
    (dict(rest_length_inner=0.27), "PrimarySuspension.rest_length_inner"),
    (dict(stop_length_outer=0.3), "PrimarySuspension.stop_length_outer"),
    (dict(lenoir_mu=1.5), "PrimarySuspension.lenoir_mu"),
    (dict(lenoir_angle=math.radians(85)), "PrimarySuspension.lenoir_angle"),
    (dict(kink_width=0.01), "PrimarySuspension.kink_width"),
    (dict(lenoir_stick_stiffness=0.0), "PrimarySuspension.lenoir_stick_stiffness"),
    (dict(lenoir_stick_stiffness=-1e6), "PrimarySuspension.lenoir_stick_stiffness"),
    (dict(lenoir_mu=-0.1), "PrimarySuspension.lenoir_mu"),
    (dict(lenoir_outer_share=1.2), "PrimarySuspension.lenoir_outer_share"),
    (dict(shoe_damping=-1.0), "PrimarySuspension.shoe_damping"),
    (dict(lateral_clearance=-1e-3), "PrimarySuspension.lateral_clearance"),
    (dict(k_lat_bump=-1.0), "PrimarySuspension.k_lat_bump"),
])
def test_primary_validation_names_field(kwargs, field):
    with pytest.raises(ParameterError) as ei:
        PrimarySuspension(**kwargs)
    assert ei.value.field == field
    assert field in str(ei.value)


@pytest.mark.parametrize("factory, field", [
    (lambda: RigidBody(0.0, 1.0, 1.0, 1.0), "RigidBody.mass"),
    (lambda: SideBearer(mu=-0.1), "SideBearer.mu"),
    (lambda: SideBearer(stiffness=0.0), "SideBearer.stiffness"),
    (lambda: SideBearer(stick_stiffness=0.0), "SideBearer.stick_stiffness"),
    (lambda: SideBearer(mu=1.5), "SideBearer.mu"),
    (lambda: CentrePivot(stick_stiffness=-1.0), "CentrePivot.stick_stiffness"),
    (lambda: CentrePivot(mu=1.1), "CentrePivot.mu"),
    (lambda: CentrePivot(effective_radius=-0.1), "CentrePivot.effective_radius"),
    (lambda: DiscreteTrack(sleeper_mass=-330.0), "DiscreteTrack.sleeper_mass"),
    (lambda: SgnssWagon(load_state="full"), "SgnssWagon.load_state"),
    (lambda: SgnssWagon(load_state="tare", n_spring_sets=0), "SgnssWagon.n_spring_sets"),
    (lambda: SgnssWagon(load_state="tare", wheel_rail_friction=2.0), "SgnssWagon.wheel_rail_friction"),
    (lambda: SgnssWagon(load_state="tare", wheel_rail_damping=-1.0), "SgnssWagon.wheel_rail_damping"),
    (lambda: SgnssWagon(load_state="tare", primary=SideBearer()), "SgnssWagon.primary"),
])
def test_other_validation_names_field(factory, field):
    with pytest.raises(ParameterError) as ei:
        factory()
    assert ei.value.field == field
