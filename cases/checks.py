"""EN 14363 acceptance checks of a case (paper §5): twist test, running stability, track shift force.

Orchestration around :mod:`wagon_model.checks` (formulas, layout, detection): builds the wagon
and the contact tables from a :class:`cases.config.Case`, runs the Exudyn wagon model for each
test, and returns plain results (:class:`CheckResult`) that ``railwear check`` prints as a verdict
table (like the paper's Table 5), writes to HDF5/JSON and plots.

What is implemented (assumptions marked [A]):

* **twist** — test track of :class:`wagon_model.checks.TwistLayout` at 5 km/h, the case's load
  state (the paper: tare), shims from the standard's formulas (``shims="standard"``) or the
  paper's numbers (``shims="paper"``), applied as extra static deflection of the primary spring
  sets; result: wheel lift ΔZ of the curve-outer leading wheel (1R) vs s (limit 5 mm) and its
  Y/Q (2 m sliding means, limit 1.2).
* **stability** — deceleration method on straight track without irregularities: the whole
  vehicle starts laterally offset by ``y0`` at ``v_start`` (110 km/h, held 150 m so the limit
  cycle can grow) and decelerates at ``deceleration``; time step ≤ ``DYNAMIC_STEP_MAX`` (1 ms);
  the critical speed is where the limit cycle of the leading wheelset's lateral displacement dies
  out (:func:`wagon_model.checks.critical_speed_from_deceleration`). Linearised check: hunting
  frequency of the limit cycle just above the critical speed, its wavelength, and the equivalent
  conicity implied by the rigid-bogie Klingel formula, beside the EN 15302 conicity of the
  contact table at the limit-cycle amplitude.
* **track-shift** — straight track with the case's irregularities (ERRI B176 'low' if the case
  has 'none') at 132/110/91 km/h, time step ≤ ``DYNAMIC_STEP_MAX``; ΣY = Y_L + Y_R per wheelset,
  band-passed f0 ± 2 Hz around the instability frequency f0 and its rms over sliding 100 m
  windows advanced by 10 m, as EN 14363 evaluates the instability criterion
  (:func:`wagon_model.checks.track_shift_rms`); the maximum over wheelsets and windows against
  ΣY_rms,lim = ½·α·(10 + 2Q0/3) kN, α = 0.85. The unfiltered value is reported beside it (the
  flange impacts of a hunting wagon put ΣY content far outside f0 ± 2 Hz: S1002 tare, 132 km/h,
  49.6 kN unfiltered against 18.0 kN filtered).
* **linear** — not an EN 14363 test: eigenvalues of the wagon linearised about centred running
  on straight track (:mod:`wagon_model.linear_stability`), twice — friction elements as in the
  model, and friction-free (Lenoir, side-bearer and pivot μ = 0); per speed the least-damped
  hunting mode (damping ratio, frequency) and the linear critical speed (lowest speed where its
  real part crosses 0). Comparable to the deceleration method of ``stability``: the linear
  critical speed is where the *centred* running loses stability (Hopf point); the deceleration
  method finds where a *large* limit cycle dies out, which is lower for a subcritical
  bifurcation and which cannot see a small limit cycle (below its 2 mm threshold) — both are
  shown side by side when run together. Pass: linear critical speed with friction above the
  line's v_max (51 km/h), like ``stability``.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from railwear.wagon_model import checks as ck

TESTS = ("twist", "stability", "track-shift")
#: every test ``run_checks`` accepts ("all" on the command line means TESTS: the EN 14363 ones)
ALL_TESTS = TESTS + ("linear",)
KMH = 1.0 / 3.6


@dataclass
class CheckResult:
    """One test: scalar ``values`` (JSON), ``passed`` flag, ``series`` (arrays for HDF5/plots)."""

    test: str
    values: dict
    passed: bool | None
    wall_time: float = 0.0
    series: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    def as_json(self) -> dict:
        return {**self.values, "pass": self.passed, "wall_time_s": round(self.wall_time, 2),
                "notes": list(self.notes)}


# ----------------------------------------------------------------------------------------------
#: largest time step of the dynamic checks (stability, track shift) [s]. A hunting wheelset hits
#: its flange ~5 times a second; the Hertz contact (≈ 100 Hz wheel-on-rail mode of the tare
#: wheelset) and the flange impacts are not resolved at the wear runs' 5 ms: the wheelset then
#: bounces (wheel forces 0 ↔ 300 kN, lift > 28 mm), a numerical "derailment" of the tare wagon at
#: 110–132 km/h within 1–5 s. At 1 ms the same runs give a bounded flange-to-flange limit cycle,
#: unchanged at 0.5 ms (measured, /tmp/issue8 notes in the issue). The case's step is used when smaller.
DYNAMIC_STEP_MAX = 1.0e-3
#: largest time step of the quasi-static twist run [s]: the tare wagon at 10 km/h in the R 150 m
#: twist curve, its leading wheelsets flanging on the 50 MN/m longitudinal guide stops, diverged at
#: 5 ms (Newton settled on a non-physical state, car body position → 1e16 m) and runs at 2.5 ms
#: in the same wall time (measured; fewer Newton iterations per step)
TWIST_STEP_MAX = 2.5e-3

#: lateral range of the contact tables of the checks [m]: in R = 150 m the gauge is widened by
#: 13.3 mm (paper Eq. 1), flange contact is at y ≈ 7 + 6.7 mm, beyond the default ±15 mm
TABLE_Y_MAX = 24e-3


def _setup(case):
    from railwear.cases.run import rail_profile, wagon, wheel_profiles
    from railwear.wagon_model.contact_tables import dynamics_table, fit_problem
    from railwear.wagon_model.errors import SimulationError

    wheels = wheel_profiles(case)
    rail = rail_profile(case)
    wg = wagon(case)
    tables = [dynamics_table(wheels[2 * i], rail, wheel_right=wheels[2 * i + 1], gauge=case.track.gauge,
                             flange_back=case.track.flange_back, nominal_radius=wg.wheel_radius,
                             y_max=TABLE_Y_MAX)
              for i in range(4)]
    for i, tab in enumerate(tables):
        reason = fit_problem(tab)
        if reason:
            raise SimulationError(f"wheelset {i + 1}: {reason}", "gauge")
    return wg, tables


def _profile_name(case) -> str:
    w = case.wheel
    return w.profile or (f"S1002 a={w.a:g}" if w.a is not None else str(w.file))


# ----------------------------------------------------------------------------------------------
def run_twist(case, layout: ck.TwistLayout = ck.TwistLayout(), shims: str = "standard",
              speed: float = ck.TWIST_SPEED, past_ramp: float = 10.0, sample_ds: float = 0.1,
              setup=None) -> CheckResult:
    """Twist test (see the module doc). Runs until the trailing wheelset is ``past_ramp`` m
    beyond the end of the twist ramp. ``shims``: 'standard' | 'paper' | 'none'."""
    from railwear.wagon_model.errors import SimulationError
    from railwear.wagon_model.model import WagonModel
    from railwear.wagon_model.wheel_rail import R_FLAT, R_FVERT

    t0 = time.perf_counter()
    wg, tables = setup or _setup(case)
    half = wg.pivot_distance / 2 + wg.wheelbase / 2
    lead_in = half + 12.0
    track = ck.twist_track(layout, lead_in=lead_in, nominal_gauge=case.track.gauge)
    sample = track.sample(0.1)
    s_start = half + 2.0                        # track chainage; layout chainage = s − lead_in
    s_end = lead_in + layout.ramp_end + half + past_ramp
    if s_end > track.s_end - 16.0:
        s_end = track.s_end - 16.0
    duration = (s_end - s_start) / speed
    std = ck.twist_shims(wg.wheelbase, wg.pivot_distance, spring_half_spacing=1.0, contact_base=1.5)
    pap = ck.paper_twist_shims()
    used = {"standard": std, "paper": pap, "none": None}[shims]
    model = WagonModel(wg, tables, sample, speed, s_start=s_start, mu=case.contact.mu,
                       step=min(case.solver.step, TWIST_STEP_MAX), spectral_radius=case.solver.spectral_radius)
    if used is not None:
        ck.apply_shims(model, ck.shim_pattern(used, outer_side=1))
    every = max(1, int(round(sample_ds / (speed * model.step))))
    rec = {"t": [], "s": [], "lift": [], "Q": [], "Y": [], "y1": []}
    count = {"n": 0}

    def progress(t, s):
        count["n"] += 1
        if count["n"] % every:
            return
        r = model.contact.record  # (4, 2, 3, N_REC)
        rec["t"].append(t)
        rec["s"].append(model.contact.s_state[0])   # s of the leading wheelset
        rec["lift"].append(ck.wheel_lift(model).reshape(8))
        rec["Q"].append(r[..., R_FVERT].sum(axis=2).reshape(8))
        rec["Y"].append(r[..., R_FLAT].sum(axis=2).reshape(8))

    status, message = "complete", ""
    try:
        model.run(duration, sample_every=max(1, every), progress=progress)
    except SimulationError as exc:   # incl. DerailmentError: a failed test, results so far kept
        status, message = "failed", f"{type(exc).__name__}: {exc}"
    s_trk = np.asarray(rec["s"])
    s = s_trk - lead_in                          # layout chainage of the leading wheelset
    lift = np.asarray(rec["lift"]).reshape(-1, 8)
    Q = np.asarray(rec["Q"]).reshape(-1, 8)
    Y = np.asarray(rec["Y"]).reshape(-1, 8)
    yq = ck.y_over_q(Y[:, 1], Q[:, 1], s, side=1, q_min=0.05 * wg.static_wheel_load) if s.size else np.zeros(0)
    # evaluate where the leading wheelset is on the arc (the paper's Fig. 17 region)
    on = (s >= layout.lead_straight + layout.transition) if s.size else np.zeros(0, bool)
    max_lift = float(np.nanmax(lift[on, 1])) if on.any() else math.nan
    max_lift_all = float(np.nanmax(lift[:, 1])) if s.size else math.nan
    max_yq = float(np.nanmax(yq)) if np.isfinite(yq).any() else math.nan
    passed = (status == "complete" and max_lift_all < ck.WHEEL_LIFT_LIMIT and max_yq < ck.Y_OVER_Q_LIMIT)
    values = {
        "profile": _profile_name(case), "load": case.vehicle.load, "speed_kmh": speed / KMH,
        "shims_used": shims,
        "max_wheel_lift_mm": round(max_lift_all * 1e3, 3),
        "max_wheel_lift_on_arc_mm": round(max_lift * 1e3, 3),
        "s_at_max_lift_m": round(float(s[np.nanargmax(lift[:, 1])]), 2) if s.size else math.nan,
        "wheel_lift_limit_mm": ck.WHEEL_LIFT_LIMIT * 1e3,
        "max_y_over_q": round(max_yq, 4), "y_over_q_limit": ck.Y_OVER_Q_LIMIT,
        "min_Q_1R_kN": round(float(np.nanmin(Q[:, 1])) / 1e3, 3) if s.size else math.nan,
        "Q0_kN": round(wg.static_wheel_load / 1e3, 3),
        "twist_g0_permille": round(layout.twist * 1e3, 4),
        "shims_standard": std.as_dict_mm(), "shims_paper": pap.as_dict_mm(),
        "status": status, "message": message,
    }
    notes = ["wheel = curve-outer wheel of the leading wheelset (1R, left-hand curve)",
             f"ramp +{layout.ramp_u * 1e3:g} → −{layout.ramp_u * 1e3:g} mm at s = {layout.ramp_start:g}…"
             f"{layout.ramp_end:g} m [A: position in the arc]",
             "Y/Q: ratio of 2 m sliding means of Y and Q of wheel 1R"]
    series = {"s": s, "wheel_lift": lift, "Q": Q, "Y": Y, "y_over_q_1R": yq,
              "superelevation": np.asarray(track.superelevation(s_trk)) if s.size else s}
    return CheckResult("twist", values, bool(passed), time.perf_counter() - t0, series, notes)


# ----------------------------------------------------------------------------------------------
def restart_speed_kmh(v_start_kmh: float, failed_at_kmh: float | None, v_end_kmh: float,
                      restart_step_kmh: float) -> float | None:
    """The start speed [km/h] of the next attempt of a deceleration run that failed (derailed) at
    ``failed_at_kmh``: ``restart_step_kmh`` below the lower of the start speed and the speed of
    failure, or None when that is not above ``v_end_kmh + restart_step_kmh`` (too little speed
    range left to find where a limit cycle dies out) or the failure speed is unknown.

    Why a restart is sound: the deceleration method reads the critical speed where the limit
    cycle dies out as the speed falls, so any start speed at which the wagon hunts gives the same
    reading. A worn-profile wagon that hunts hard enough to climb its flange at 110 km/h (a
    numerical derailment, not a critical speed) is started again lower, where it still hunts."""
    if failed_at_kmh is None or not math.isfinite(failed_at_kmh):
        return None
    v = min(v_start_kmh, failed_at_kmh) - restart_step_kmh
    return v if v > v_end_kmh + restart_step_kmh else None


def run_stability(case, v_start_kmh: float = 110.0, v_end_kmh: float = 30.0, deceleration: float = 0.2,
                  y0: float = 7e-3, hold: float = 150.0, sample_dt: float = 0.02, setup=None,
                  v_max_kmh: float = 51.0, step: float | None = None, restart_step_kmh: float = 10.0,
                  max_restarts: int = 2) -> CheckResult:
    """Deceleration method (see the module doc); ``deceleration`` [m/s²], ``y0`` [m] the
    initial lateral offset of the whole vehicle (7 mm: with the Lenoir shoes sticking and damped,
    a 3 mm offset at 110 km/h starts no limit cycle, the model is bistable; 7 mm at 110 km/h and
    5 mm at 120 km/h both give 88.9 km/h for the tare S1002 wagon), ``hold`` [m] run at ``v_start`` first (the
    limit cycle needs ~2–4 s to grow from the 3 mm offset), ``step`` [s] the time step (default
    ``min(case step, DYNAMIC_STEP_MAX)``).

    A run that fails (derails while hunting, :class:`~wagon_model.errors.SimulationError`) is
    started again ``restart_step_kmh`` lower (:func:`restart_speed_kmh`), at most
    ``max_restarts`` times; the failed attempts are listed in ``values["restarts"]`` and the
    reported ``v_start_kmh`` is the one of the attempt that gave the result. The wheel-lift limit
    of a derailment is the case's ``solver.lift_limit``."""
    if max_restarts < 0 or not restart_step_kmh > 0.0:
        raise ValueError(f"run_stability: max_restarts must be ≥ 0 and restart_step_kmh > 0, got "
                         f"{max_restarts} and {restart_step_kmh:g}")
    t0 = time.perf_counter()
    setup = setup or _setup(case)
    restarts = []
    while True:
        res = _stability_attempt(case, v_start_kmh, v_end_kmh, deceleration, y0, hold, sample_dt, setup,
                                 v_max_kmh, step)
        v_next = restart_speed_kmh(v_start_kmh, res.values["failed_at_kmh"], v_end_kmh, restart_step_kmh)
        if res.values["status"] == "complete" or len(restarts) >= max_restarts or v_next is None:
            break
        restarts.append({"v_start_kmh": v_start_kmh, "failed_at_kmh": res.values["failed_at_kmh"],
                         "message": res.values["message"]})
        v_start_kmh = v_next
    res.values["restarts"] = restarts
    if restarts and res.values["detection"] == "stable":
        res.values["critical_speed_note"] += (f"; a start at {restarts[-1]['v_start_kmh']:g} km/h derailed "
                                              "while hunting")
    if restarts:
        res.notes.append(f"restarted {len(restarts)}×: " + "; ".join(
            f"from {r['v_start_kmh']:g} km/h failed at {r['failed_at_kmh']:.1f} km/h" for r in restarts))
    res.wall_time = time.perf_counter() - t0
    return res


def _stability_attempt(case, v_start_kmh, v_end_kmh, deceleration, y0, hold, sample_dt, setup, v_max_kmh,
                       step) -> CheckResult:
    """One deceleration run of :func:`run_stability` from ``v_start_kmh``."""
    from railwear.contact.conicity import equivalent_conicity
    from railwear.wagon_model.errors import SimulationError
    from railwear.wagon_model.model import WagonModel
    from railwear.wagon_model.simulate import travel_time
    from railwear.wagon_model.track import Track, straight

    t0 = time.perf_counter()
    wg, tables = setup
    v0, v1 = v_start_kmh * KMH, v_end_kmh * KMH
    s_start = 20.0
    (sp_s, sp_v), dist = ck.deceleration_speed_profile(v0, v1, deceleration, s_start, hold=hold)
    length = s_start + dist + 60.0
    sample = Track([straight(length)], nominal_gauge=case.track.gauge).sample(0.25)
    s_stop = s_start + dist + 20.0
    duration = travel_time(sp_s, sp_v, s_start, s_stop)
    h = min(case.solver.step, DYNAMIC_STEP_MAX) if step is None else float(step)
    model = WagonModel(wg, tables, sample, (sp_s, sp_v), s_start=s_start, y0=y0, mu=case.contact.mu, step=h,
                       spectral_radius=case.solver.spectral_radius, lift_limit=case.solver.lift_limit)
    status, message = "complete", ""
    try:
        r = model.run(duration, sample_every=max(1, int(round(sample_dt / model.step))))
    except SimulationError as exc:
        status, message = "failed", f"{type(exc).__name__}: {exc}"
        r = exc.result
    t, v, y = r.time, r.speed, r.wheelset_y[:, 0]
    # the initial offset decays (or grows) within a few seconds; the flange-to-flange limit cycle
    # is ≈ 6 mm (flange contact at |y| ≈ 5.6–6.4 mm for S1002/60E1 1:40); below the critical speed
    # a small wheelset oscillation of ≈ 0.7 mm at 3–5 Hz persists (high small-amplitude conicity
    # of S1002/60E1 1:40 near the centred position, bounded by the primary): the "died out"
    # threshold is 2 mm, above that residual and well below the limit cycle [A]
    dec = ck.critical_speed_from_deceleration(t, v, y, window=1.5, abs_threshold=2.0e-3, settle=3.0,
                                              hunt_threshold=3.0e-3)
    derailed_at = float(v[-1] / KMH) if status == "failed" and v.size else None
    vc = dec.critical_speed
    # linearised check: hunting frequency over the last 5 s of the limit cycle before it dies out
    f_h = wl = con_kl = con_tab = amp = math.nan
    if dec.status == "found":
        k_last = int(np.nonzero(v >= vc)[0][-1])
        sel = (t > t[k_last] - 5.0) & (t <= t[k_last])
        f_h = ck.hunting_frequency(t[sel], y[sel])
        if math.isfinite(f_h):
            wl = vc / f_h
            con_kl = ck.klingel_conicity(wl, 0.75, wg.wheel_radius, semi_wheelbase=wg.wheelbase / 2)
        amp = float(np.max(np.abs(y[sel] - np.median(y[sel])))) if sel.any() else math.nan
        tab = tables[0]
        if math.isfinite(amp) and amp > 0.05e-3:
            con_tab = float(equivalent_conicity(tab.y * 1e3, tab.rolling_radius_difference() * 1e3, [amp * 1e3])[0])
    elif dec.status == "unstable":
        vc = v1 if status == "complete" else math.nan
    elif dec.status == "stable":
        vc = v0
    if status != "complete" and dec.status != "found":    # failed before the limit cycle died out
        vc = math.nan
    passed = bool(status == "complete" and dec.status != "unstable" and vc > v_max_kmh * KMH)
    values = {
        "profile": _profile_name(case), "load": case.vehicle.load,
        "critical_speed_kmh": round(vc / KMH, 1) if math.isfinite(vc) else None,
        "detection": dec.status if status == "complete" else f"failed at {derailed_at:.1f} km/h",
        "failed_at_kmh": derailed_at,
        "critical_speed_note": ("run failed (DerailmentError/SimulationError) while hunting: the critical "
                                "speed is below the speed of failure" if status != "complete" else {"found": "speed where the limit cycle dies out",
                                "stable": f"no hunting from {v_start_kmh:g} km/h: critical speed ≥ v_start",
                                "unstable": f"still hunting at {v_end_kmh:g} km/h: critical speed ≤ v_end"}[dec.status]),
        "v_max_kmh": v_max_kmh,
        "hunting_frequency_hz": round(f_h, 3) if math.isfinite(f_h) else None,
        "hunting_wavelength_m": round(wl, 2) if math.isfinite(wl) else None,
        "limit_cycle_amplitude_mm": round(amp * 1e3, 2) if math.isfinite(amp) else None,
        "conicity_klingel_rigid_bogie": round(con_kl, 4) if math.isfinite(con_kl) else None,
        "conicity_table_at_amplitude": round(con_tab, 4) if math.isfinite(con_tab) else None,
        "max_amplitude_mm": round(dec.max_amplitude * 1e3, 2), "threshold_mm": round(dec.threshold * 1e3, 3),
        "v_start_kmh": v_start_kmh, "v_end_kmh": v_end_kmh, "deceleration_m_s2": deceleration,
        "initial_offset_mm": y0 * 1e3, "hold_m": hold, "step_s": h, "status": status, "message": message,
    }
    notes = ["deceleration method: straight track, no irregularities; criterion = lateral "
             "displacement of the leading wheelset (paper Fig. 18)",
             "pass: critical speed above the line's v_max (51 km/h, paper §5.2)"]
    series = {"t": t, "speed": v, "wheelset_y": r.wheelset_y, "envelope": dec.envelope}
    return CheckResult("stability", values, passed, time.perf_counter() - t0, series, notes)


# ----------------------------------------------------------------------------------------------
def run_track_shift(case, speeds_kmh=ck.TRACK_SHIFT_SPEEDS_KMH, length: float = 600.0, lead: float = 150.0,
                    window: float = 100.0, step_window: float = 10.0, sample_dt: float = 0.01,
                    setup=None, v_adm_check_kmh: float = 110.0, step: float | None = None) -> CheckResult:
    """Track shift force (see the module doc): for each speed ``lead`` m settling, then
    ``length`` m evaluated. ``pass`` is judged at the speeds ≤ ``v_adm_check_kmh`` (110 km/h =
    100 + 10 for v_adm = 100 km/h); 132 km/h exceeds the wagon's admissible speed, the paper
    also reports it above the limit."""
    from railwear.wagon_model.errors import SimulationError
    from railwear.wagon_model.irregularities import TrackIrregularities
    from railwear.wagon_model.model import WagonModel
    from railwear.wagon_model.track import Track, straight

    t0 = time.perf_counter()
    wg, tables = setup or _setup(case)
    level = case.track.irregularity if case.track.irregularity != "none" else "low"
    irr = TrackIrregularities(level, case.track.seed)
    lim = ck.track_shift_limit(wg.static_wheel_load)
    h = min(case.solver.step, DYNAMIC_STEP_MAX) if step is None else float(step)
    s_start = 20.0
    total = s_start + lead + length + 40.0
    sample = Track([straight(total)], nominal_gauge=case.track.gauge).sample(0.25)
    per_speed, unfiltered, f0s, series, msgs = {}, {}, {}, {}, []
    ok = True
    for vk in speeds_kmh:
        V = vk * KMH
        model = WagonModel(wg, tables, sample, V, irregularities=irr, s_start=s_start, mu=case.contact.mu,
                           step=h, spectral_radius=case.solver.spectral_radius)
        try:
            r = model.run((lead + length + 10.0) / V, sample_every=max(1, int(round(sample_dt / model.step))))
        except SimulationError as exc:
            msgs.append(f"{vk:g} km/h: {type(exc).__name__}: {exc}")
            r = exc.result
            ok = False
        Y = r.Y.reshape(-1, 4, 2).sum(axis=2)     # ΣY per wheelset [N]
        m = (r.s >= s_start + lead) & (r.s <= s_start + lead + length)
        best, best_ws, raw = 0.0, 0, 0.0
        if m.sum() > 2 and r.s[m][-1] - r.s[m][0] >= window:
            after = r.s >= s_start + 1.0        # the start (the wagon dropped onto the track) not filtered
            f0, rms = ck.track_shift_rms(Y[after], r.s[after], V, (s_start + lead, s_start + lead + length),
                                         window, step_window)
            best_ws = int(np.nanargmax(rms))
            best = float(rms[best_ws])
            f0s[f"{vk:g}"] = round(f0, 2)
            for i in range(4):      # the unfiltered ΣY (window mean removed), for comparison
                _, rr = ck.sliding_rms(Y[m, i], r.s[m], window, step_window)
                raw = max(raw, float(rr.max()) if rr.size else 0.0)
        per_speed[f"{vk:g}"] = round(best / 1e3, 3) if best > 0 else None
        unfiltered[f"{vk:g}"] = round(raw / 1e3, 3) if raw > 0 else None
        series[f"sumY_{vk:g}kmh"] = Y
        series[f"s_{vk:g}kmh"] = r.s
        series[f"wheelset_max_{vk:g}kmh"] = np.array(best_ws)
    judged = [v for k, v in per_speed.items() if float(k) <= v_adm_check_kmh]
    passed = bool(ok and all(v is not None and v < lim / 1e3 for v in judged))
    values = {"profile": _profile_name(case), "load": case.vehicle.load, "irregularity": level,
              "seed": case.track.seed, "track_shift_rms_kN": per_speed,
              "instability_frequency_hz": f0s, "track_shift_rms_unfiltered_kN": unfiltered,
              "limit_kN": round(lim / 1e3, 3), "alpha": ck.TRACK_SHIFT_ALPHA,
              "Q0_kN": round(wg.static_wheel_load / 1e3, 3),
              "above_limit": {k: (None if v is None else v >= lim / 1e3) for k, v in per_speed.items()},
              "pass_judged_at_kmh": [float(k) for k in per_speed if float(k) <= v_adm_check_kmh],
              "window_m": window, "window_step_m": step_window, "evaluated_length_m": length, "step_s": h,
              "message": "; ".join(msgs)}
    notes = ["ΣY = Y_L + Y_R of each wheelset (track frame), band-passed f0 ± 2 Hz (4th-order "
             "Butterworth, zero phase; f0 the spectral peak of ΣY in 0.5–10 Hz), rms over sliding 100 m "
             "windows, step 10 m (EN 14363 instability criterion); maximum over the 4 wheelsets. "
             "track_shift_rms_unfiltered_kN: the same without the band-pass (window mean removed)",
             f"irregularities ERRI B176 '{level}' seed {case.track.seed}"]
    return CheckResult("track-shift", values, passed, time.perf_counter() - t0, series, notes)


# ----------------------------------------------------------------------------------------------
def linear_speeds_kmh(v_min_kmh: float = 10.0, v_max_kmh: float = 200.0, v_step_kmh: float = 5.0) -> np.ndarray:
    """Speed grid [km/h] of the linear test; bad values raise ValueError naming the option."""
    for name, v in (("v_min_kmh", v_min_kmh), ("v_max_kmh", v_max_kmh), ("v_step_kmh", v_step_kmh)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name}: must be a positive number, got {v!r}")
    if v_max_kmh <= v_min_kmh:
        raise ValueError(f"v_max_kmh: must exceed v_min_kmh = {v_min_kmh:g}, got {v_max_kmh:g}")
    if v_max_kmh > 500.0:
        raise ValueError(f"v_max_kmh: at most 500 km/h, got {v_max_kmh:g}")
    n = int(math.floor((v_max_kmh - v_min_kmh) / v_step_kmh + 1e-9)) + 1
    if n < 2:
        raise ValueError(f"v_step_kmh: {v_step_kmh:g} leaves fewer than 2 speeds in [{v_min_kmh:g}, {v_max_kmh:g}]")
    if n > 400:
        raise ValueError(f"v_step_kmh: {v_step_kmh:g} gives {n} speeds (at most 400)")
    return v_min_kmh + v_step_kmh * np.arange(n)


def run_linear(case, v_min_kmh: float = 10.0, v_max_kmh: float = 200.0, v_step_kmh: float = 5.0,
               setup=None, v_max_line_kmh: float = 51.0, hunting_share: float | None = None,
               settle_time: float = 1.0) -> CheckResult:
    """Linear stability (see the module doc) over ``v_min_kmh … v_max_kmh`` in ``v_step_kmh``,
    with the model's friction and friction-free; critical speeds bisected to 0.1 km/h."""
    from railwear.wagon_model import linear_stability as lsm

    t0 = time.perf_counter()
    speeds_kmh = linear_speeds_kmh(v_min_kmh, v_max_kmh, v_step_kmh)
    wg, tables = setup or _setup(case)
    share = lsm.HUNTING_SHARE if hunting_share is None else hunting_share
    res = {}
    for key, fric in (("friction", True), ("friction_free", False)):
        res[key] = lsm.linear_stability(wg, tables, speeds_kmh * KMH, friction=fric, gauge=case.track.gauge,
                                        mu=case.contact.mu, hunting_share=share, tol=0.05 * KMH,
                                        settle_time=settle_time, step=case.solver.step)

    def crit(r):
        vc = r.critical_speed
        return {"critical_speed_kmh": round(vc / KMH, 1) if math.isfinite(vc) else None,
                "detection": {"found": "Re λ crosses 0", "stable": f"stable up to {v_max_kmh:g} km/h",
                              "unstable": f"unstable already at {v_min_kmh:g} km/h"}[r.status],
                "hunting_frequency_hz": round(r.critical_frequency, 3) if math.isfinite(r.critical_frequency) else None,
                "critical_speed_any_mode_kmh": (round(r.critical_speed_any / KMH, 1)
                                                if math.isfinite(r.critical_speed_any) else None),
                "detection_any_mode": r.status_any,
                "hunting_wavelength_m": round(r.critical_wavelength, 2) if math.isfinite(r.critical_wavelength) else None,
                "wall_time_s": round(r.wall_time, 2)}

    def nan_none(x, nd):
        return [round(float(v), nd) if math.isfinite(v) else None for v in x]

    rf = res["friction"]
    vc = rf.critical_speed if rf.status == "found" else (math.inf if rf.status == "stable" else 0.0)
    passed = bool(vc > v_max_line_kmh * KMH)
    values = {"profile": _profile_name(case), "load": case.vehicle.load,
              **{f"{k}": crit(r) for k, r in res.items()},
              "v_max_kmh": v_max_line_kmh, "speeds_kmh": [round(float(v), 3) for v in speeds_kmh],
              **{f"damping_ratio_{k}": nan_none(r.damping_ratio, 5) for k, r in res.items()},
              **{f"frequency_hz_{k}": nan_none(r.frequency, 4) for k, r in res.items()},
              "hunting_share": share, "n_states": rf.n_states, "settle_time_s": settle_time,
              "settle_speed_kmh": round(rf.settle_speed / KMH, 2)}
    notes = ["linearised about centred running on straight track (no irregularities); hunting mode = "
             f"least-damped oscillatory mode with ≥ {share:g} of its kinetic energy in wheelset lateral + yaw",
             "friction: the model's friction elements as its force/Jacobian give them at the equilibrium; "
             "friction-free: Lenoir, side-bearer, pivot μ = 0",
             "pass: linear critical speed with friction above the line's v_max (51 km/h); comparable to the "
             "deceleration method (stability), which finds where a large limit cycle dies out"]
    series = {"speed": speeds_kmh * KMH,
              **{f"damping_ratio_{k}": r.damping_ratio for k, r in res.items()},
              **{f"frequency_{k}": r.frequency for k, r in res.items()},
              **{f"real_part_{k}": r.real_part for k, r in res.items()}}
    return CheckResult("linear", values, passed, time.perf_counter() - t0, series, notes)


# ----------------------------------------------------------------------------------------------
def run_checks(case, tests=TESTS, **kw) -> list[CheckResult]:
    """Run the selected tests on one case, sharing the wagon and contact tables."""
    setup = _setup(case)
    out = []
    for name in tests:
        fn = {"twist": run_twist, "stability": run_stability, "track-shift": run_track_shift,
              "linear": run_linear}[name]
        out.append(fn(case, setup=setup, **kw.get(name, {})))
    return out


def verdict_lines(case, results: list[CheckResult]) -> list[str]:
    """Verdict table like the paper's Table 5 (plus the twist and stability lines)."""
    lines = [f"EN 14363 checks — case '{case.name}', wheel {_profile_name(case)}, {case.vehicle.load} wagon",
             f"{'test':<14} {'quantity':<34} {'value':>22} {'limit':>12} {'verdict':>8}"]
    for r in results:
        v = r.values
        verdict = "PASS" if r.passed else "FAIL"
        if r.test == "twist":
            lines.append(f"{'twist':<14} {'max wheel lift ΔZ 1R [mm]':<34} {v['max_wheel_lift_mm']:>22.3f} "
                         f"{'< ' + format(v['wheel_lift_limit_mm'], 'g'):>12} {verdict:>8}")
            lines.append(f"{'':<14} {'max Y/Q 1R [-]':<34} {v['max_y_over_q']:>22.3f} "
                         f"{'< ' + format(v['y_over_q_limit'], 'g'):>12}")
            sp, ss = v["shims_paper"], v["shims_standard"]
            lines.append(f"{'':<14} {'shims d+/d* used (' + v['shims_used'] + ') [mm]':<34} "
                         f"{(ss if v['shims_used'] == 'standard' else sp)['d_plus_mm']:>10.2f} / "
                         f"{(ss if v['shims_used'] == 'standard' else sp)['d_star_mm']:<9.2f}")
            lines.append(f"{'':<14} {'  standard: g*lim, h+, h*':<34} "
                         f"{ss['g_star_lim_permille']:.2f}‰, {ss['h_plus_mm']:.2f}, {ss['h_star_mm']:.2f} mm")
            lines.append(f"{'':<14} {'  paper:    g*lim, h+, h*, d+, d*':<34} "
                         f"{sp['g_star_lim_permille']:.2f}‰, {sp['h_plus_mm']:.2f}, {sp['h_star_mm']:.2f}, "
                         f"{sp['d_plus_mm']:.2f}, {sp['d_star_mm']:.2f} mm")
            if v["status"] != "complete":
                lines.append(f"{'':<14} {v['message']}")
        elif r.test == "stability":
            vc = v["critical_speed_kmh"]
            lines.append(f"{'stability':<14} {'critical speed (deceleration) [km/h]':<34} "
                         f"{('n/a' if vc is None else format(vc, '.1f')) + ' (' + v['detection'] + ')':>22} "
                         f"{'> ' + format(v['v_max_kmh'], 'g'):>12} {verdict:>8}")
            lines.append(f"{'':<14} {'hunting f [Hz] / λ [m] / tanγe':<34} "
                         f"{str(v['hunting_frequency_hz'])} / {str(v['hunting_wavelength_m'])} / "
                         f"{str(v['conicity_klingel_rigid_bogie'])} (table {v['conicity_table_at_amplitude']})")
        elif r.test == "track-shift":
            sp = v["track_shift_rms_kN"]
            head = "  ".join(f"{k} km/h" for k in sp)
            vals = "  ".join(("fail" if x is None else f"{x:.2f}{'*' if v['above_limit'][k] else ''}")
                             for k, x in sp.items())
            lines.append(f"{'track shift':<14} {'ΣY_rms [kN] at ' + head:<34}")
            lines.append(f"{'':<14} {'':<34} {vals:>22} {format(v['limit_kN'], '.2f'):>12} {verdict:>8}")
            lines.append(f"{'':<14} (* above the limit; pass judged at ≤ 110 km/h)")
            f0 = v.get("instability_frequency_hz", {})
            raw = v.get("track_shift_rms_unfiltered_kN", {})
            if f0:
                lines.append(f"{'':<14} band-passed f0 ± 2 Hz, f0 [Hz] " + " / ".join(f"{f0.get(k, float('nan')):.2f}" for k in sp)
                             + "; unfiltered [kN] " + " / ".join("n/a" if raw.get(k) is None else f"{raw[k]:.2f}" for k in sp))
            if v["message"]:
                lines.append(f"{'':<14} {v['message']}")
        elif r.test == "linear":
            lines += _linear_lines(v, verdict, next((x.values for x in results if x.test == "stability"), None))
        lines.append(f"{'':<14} wall time {r.wall_time:.1f} s")
    return lines


def _linear_lines(v, verdict, stability=None) -> list[str]:
    """The linear test's rows: critical speeds with/without friction (beside the deceleration
    method's if it ran), then the speed table of the least-damped hunting mode."""
    def fmt(c):
        vc = c["critical_speed_kmh"]
        return ("n/a" if vc is None else format(vc, ".1f")) + f" ({c['detection']})"

    f, g = v["friction"], v["friction_free"]
    lines = [f"{'linear':<14} {'critical speed, friction [km/h]':<34} {fmt(f):>22} "
             f"{'> ' + format(v['v_max_kmh'], 'g'):>12} {verdict:>8}",
             f"{'':<14} {'critical speed, friction-free':<34} {fmt(g):>22}"]
    for name, c in (("friction", f), ("friction-free", g)):
        if c["hunting_frequency_hz"] is not None:
            lines.append(f"{'':<14} {'  at v_crit ' + name + ': f [Hz] / L [m]':<34} "
                         f"{c['hunting_frequency_hz']} / {c['hunting_wavelength_m']}")
    if stability is not None:
        vd = stability["critical_speed_kmh"]
        lines.append(f"{'':<14} {'cf. deceleration method [km/h]':<34} "
                     f"{('n/a' if vd is None else format(vd, '.1f')) + ' (' + stability['detection'] + ')':>22}")
    lines.append(f"{'':<14} {'V [km/h]':>9} {'ζ friction':>11} {'f [Hz]':>7} {'ζ no fric.':>11} {'f [Hz]':>7}")

    def cell(x, spec):
        return "—" if x is None else format(x, spec)

    for k, V in enumerate(v["speeds_kmh"]):
        lines.append(f"{'':<14} {V:>9.1f} {cell(v['damping_ratio_friction'][k], '.4f'):>11} "
                     f"{cell(v['frequency_hz_friction'][k], '.3f'):>7} "
                     f"{cell(v['damping_ratio_friction_free'][k], '.4f'):>11} "
                     f"{cell(v['frequency_hz_friction_free'][k], '.3f'):>7}")
    return lines


def write_hdf5(path, case, results: list[CheckResult]) -> None:
    """One HDF5 file in the :mod:`railwear.hdf5` convention (``kind = "check"``): root attrs
    case_name, units; ``case_toml``; per test a group with attributes ``verdict`` ("pass" |
    "fail" | "none"), ``pass`` (bool, when there is a verdict), ``wall_time_s``, the values as
    the sub-group ``values/`` (scalars → attributes, lists → datasets, dicts → sub-groups:
    :func:`railwear.hdf5.write_mapping`), notes as a string dataset, and the series as datasets
    (SI); a series named ``s``, ``t`` or ``speed`` is the dimension scale of the series of the
    same length."""
    from railwear import hdf5 as rh5
    from railwear.cases.atomic import atomic_output

    with atomic_output(path) as tmp:
        with rh5.create(tmp, "check") as f:
            f.attrs["case_name"] = case.name
            f.attrs["units"] = "SI (m, N, s, m/s)"
            f.create_dataset("case_toml", data=case.to_toml(), dtype=rh5.STR)
            for r in results:
                g = f.create_group(r.test)
                g.attrs["verdict"] = "none" if r.passed is None else ("pass" if r.passed else "fail")
                if r.passed is not None:
                    g.attrs["pass"] = bool(r.passed)
                g.attrs["wall_time_s"] = float(r.wall_time)
                rh5.write_mapping(g.create_group("values"), r.values)
                g.create_dataset("notes", data=np.asarray([str(n) for n in r.notes], dtype=object), dtype=rh5.STR)
                axis = None
                for k in ("s", "t", "speed"):
                    if k in r.series and np.ndim(r.series[k]) == 1:
                        axis = k
                        break
                for k, a in r.series.items():
                    g[k] = np.asarray(a)
                if axis is not None:
                    sc = g[axis]
                    sc.make_scale(axis)
                    for k in r.series:
                        if k != axis and g[k].ndim >= 1 and g[k].shape[0] == sc.shape[0]:
                            rh5.attach(g[k], sc)


def read_hdf5(path) -> dict:
    """A check file written by :func:`write_hdf5` as ``{test: {"verdict", "passed", "wall_time_s",
    "values", "notes", "series"}}`` plus ``"case_name"``; refuses foreign or newer files."""
    from railwear import hdf5 as rh5

    out = {}
    with rh5.reading(path, kind="check") as f:
        out["case_name"] = str(f.attrs["case_name"])
        for test, g in f.items():
            if test == "case_toml":
                continue
            out[test] = {"verdict": str(g.attrs["verdict"]),
                         "passed": bool(g.attrs["pass"]) if "pass" in g.attrs else None,
                         "wall_time_s": float(g.attrs["wall_time_s"]),
                         "values": rh5.read_mapping(g["values"]), "notes": rh5.strings(g["notes"]),
                         "series": {k: v[()] for k, v in g.items() if k not in ("values", "notes")}}
    return out


def plot_results(out_dir, case, results: list[CheckResult]) -> list[str]:
    """Figures: twist (wheel lift and Y/Q vs s, paper Fig. 17), stability (lateral displacement
    and amplitude vs speed, Fig. 18), track shift (ΣY_rms vs speed with the limit). Pyplot-free
    Figures (no backend is selected), saved atomically; returns the file names."""
    from pathlib import Path

    from matplotlib.figure import Figure

    from railwear._atomic import save_figure

    def subplots(n=1, **kw):
        fig = Figure(figsize=kw.pop("figsize"))
        return fig, fig.subplots(n, 1, **kw)

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    name = _profile_name(case)
    for r in results:
        p = out_dir / f"{case.name}_{r.test}.png"
        if r.test == "twist" and r.series["s"].size:
            s = r.series["s"]
            fig, ax = subplots(3, figsize=(8, 8), sharex=True)
            ax[0].plot(s, r.series["superelevation"] * 1e3, "k")
            ax[0].set_ylabel("superelevation [mm]")
            ax[1].plot(s, r.series["wheel_lift"][:, 1] * 1e3, label=f"{name} 1R")
            ax[1].axhline(ck.WHEEL_LIFT_LIMIT * 1e3, color="r", ls="--", label="limit 5 mm")
            ax[1].set_ylabel("wheel lift ΔZ [mm]")
            ax[1].legend()
            ax[2].plot(s, r.series["y_over_q_1R"], label=f"{name} 1R")
            ax[2].axhline(ck.Y_OVER_Q_LIMIT, color="r", ls="--", label="1.2")
            ax[2].set_ylabel("Y/Q [-]")
            ax[2].set_xlabel("s of the leading wheelset [m]")
            ax[2].legend()
            fig.suptitle(f"twist test, {case.vehicle.load}, 5 km/h, shims {r.values['shims_used']}")
        elif r.test == "stability" and r.series["t"].size:
            v = r.series["speed"] / KMH
            fig, ax = subplots(2, figsize=(8, 6))
            ax[0].plot(r.series["t"], r.series["wheelset_y"][:, 0] * 1e3, lw=0.6)
            ax[0].set_xlabel("t [s]")
            ax[0].set_ylabel("wheelset 1 lateral y [mm]")
            ax[1].plot(v, r.series["envelope"] * 1e3)
            vc = r.values["critical_speed_kmh"]
            if vc is not None:
                ax[1].axvline(vc, color="r", ls="--", label=f"v_crit ≈ {vc:.0f} km/h")
                ax[1].legend()
            ax[1].invert_xaxis()
            ax[1].set_xlabel("speed [km/h] (decreasing)")
            ax[1].set_ylabel("amplitude [mm]")
            fig.suptitle(f"deceleration method, {name}, {case.vehicle.load}")
        elif r.test == "track-shift":
            sp = r.values["track_shift_rms_kN"]
            fig, ax = subplots(figsize=(6, 4))
            ax.plot([float(k) for k in sp], [np.nan if x is None else x for x in sp.values()], "o-", label=name)
            ax.axhline(r.values["limit_kN"], color="r", ls="--", label=f"limit {r.values['limit_kN']:.2f} kN")
            ax.set_xlabel("speed [km/h]")
            ax.set_ylabel("max ΣY_rms (100 m) [kN]")
            ax.legend()
            ax.set_title(f"track shift force, {case.vehicle.load}")
        else:
            continue
        fig.tight_layout()
        save_figure(fig, p, dpi=110)
        files.append(str(p))
    return files
