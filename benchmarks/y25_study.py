"""Y25 physics study (issue 13): what the study inputs and the assumed Y25 parameters do.

Prints tables (not a test). Parts, each selectable by name on the command line:

* ``curve``  — laden wagon, R = 300 m, 40 km/h, cant deficiency 0, k_outer = 298 / 498 / 798 kN/m:
  angle of attack of the leading wheelsets (paper Fig. 13), the primary longitudinal deflections
  of wheelset 1's spring sets, whether they reach the guide clearance, and the share of Lenoir
  shoes that stick.
* ``wear``   — total wear area on a curvy stretch of the Rübeland line (default km 0–2.5, the demo
  stretch; ``--stretch``), laden, one trip: a = 1.00 and 1.03 at k_outer = 298 / 798, the k_outer
  ratio and the a = 1.00 → 1.03 change (at 498).
* ``sensitivity`` — the ``wear`` figures for each assumed primary parameter at its low and high
  value (``SENSITIVITY``: value and its reason).
* ``stability`` — tare wagon, deceleration method (cases.checks.run_stability) for S1002 and
  S1002A103, and ΣY_rms at 132 / 110 / 91 km/h (run_track_shift), at the current defaults.
* ``calibrate`` — the tare S1002 critical speed over the longitudinal guide-stop stiffness (the one
  calibration reference: the paper's 91 km/h), with what else was tried.

Run: .venv/bin/python benchmarks/y25_study.py curve wear [--stretch 0:2.5] [--set primary.lenoir_mu=0.3]
     [--track rigid]   (every part on the discrete track, the case default, unless --track rigid)
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "railwear" / "examples"

#: assumed primary parameters: (case key under [vehicle.primary], low, high, reason)
SENSITIVITY = [
    ("longitudinal_clearance", 0.5e-3, 5e-3, "Y25 axlebox guide play, 0.5-5 mm per side (worn guides more)"),
    ("lateral_clearance", 5e-3, 10e-3, "Y25 lateral guide play +-5...10 mm per side"),
    ("k_long_bump", 2e6, 50e6, "guide stop: elastomer-lined (2 MN/m) to metal-to-metal (50 MN/m)"),
    ("lenoir_stick_stiffness", 1e6, 20e6, "shoe/link/cap compliance, 1-20 MN/m (no drawing)"),
    ("lenoir_mu", 0.25, 0.45, "dry steel / Mn-steel wear plates 0.25-0.45 (brief 7.2: 0.3-0.4)"),
    ("lenoir_angle", math.radians(15.0), math.radians(35.0), "link inclination 15-35 deg (no drawing)"),
    ("lenoir_link_length", 0.08, 0.20, "link length 80-200 mm (no drawing)"),
    ("longitudinal_shear_factor", 0.5, 1.0, "coil-spring shear longitudinal/lateral: 1 axisymmetric, 0.5 for tilted caps"),
]


def _case_text(load: str, a: float, k_outer: float, stretch, primary: dict, extra: dict, irregularity="low",
               inclination="line") -> str:
    lines = [
        "[vehicle]", f'load = "{load}"', f"k_outer_kN_per_m = {k_outer:g}",
    ]
    if primary:
        lines += ["[vehicle.primary]"] + [f"{k} = {v!r}" for k, v in primary.items()]
    for table in ("side_bearer", "centre_pivot"):
        if extra.get(table):
            lines += [f"[vehicle.{table}]"] + [f"{k} = {v!r}" for k, v in extra[table].items()]
    lines += ["[wheel]", f"a = {a:g}", "[rail]", 'profile = "60E1"', f'inclination = "{inclination}"',
              "[line]", 'file = "ruebeland.csv"', f"stretch_km = [{stretch[0]:g}, {stretch[1]:g}]",
              "[track]", f'irregularity = "{irregularity}"', "seed = 1", f'model = "{extra["track_model"]}"',
              "[wear]", 'law = "usfd"', "trips = 1", "[output]", 'folder = "out/y25_study"',
              "figures = false"]
    return "\n".join(lines) + "\n"


def _parse_sets(sets) -> tuple[dict, dict]:
    primary, extra = {}, {"side_bearer": {}, "centre_pivot": {}, "track_model": "discrete"}
    for item in sets or []:
        key, val = item.split("=", 1)
        table, name = key.split(".", 1)
        target = primary if table == "primary" else extra[table]
        target[name] = float(val)
    return primary, extra


def wear_area(load, a, k_outer, stretch, primary, extra) -> float:
    from railwear.cases.config import parse_case
    from railwear.cases.run import run_case

    text = _case_text(load, a, k_outer, stretch, primary, extra)
    case = parse_case(text, source=f"y25_a{a:g}_k{k_outer:g}.toml", base_dir=CASES)
    with tempfile.TemporaryDirectory() as tmp:
        summary = run_case(case, out_dir=tmp, quiet=True)
    if summary.status != "complete":
        return math.nan
    return summary.total_wear_area_mm2


FULL = ((1.00, 298), (1.00, 798), (1.03, 298), (1.03, 798), (1.00, 498), (1.03, 498))
REDUCED = ((1.00, 298), (1.00, 798), (1.00, 498), (1.03, 498))


def wear_figures(stretch, primary, extra, combos=FULL) -> dict:
    t0 = time.perf_counter()
    w = {c: math.nan for c in FULL}
    for a, k in combos:
        w[(a, k)] = wear_area("laden", a, k, stretch, primary, extra)
    return {"wear": w, "ratio_a100": w[(1.00, 798)] / w[(1.00, 298)],
            "ratio_a103": w[(1.03, 798)] / w[(1.03, 298)],
            "a_change_pct": 100 * (w[(1.03, 498)] / w[(1.00, 498)] - 1), "wall_s": time.perf_counter() - t0}


def part_curve(args, primary, extra):
    from railwear.contact.profiles import rail_60e1, s1002
    from railwear.wagon_model.model import WagonModel
    from railwear.wagon_model.parameters import CentrePivot, DiscreteTrack, PrimarySuspension, SgnssWagon, SideBearer
    from railwear.wagon_model.suspension import outer_spring_force
    from railwear.wagon_model.suspension_element import O_FRICTION_X, O_SLIDER
    from railwear.wagon_model.track import Track, arc, clothoid, straight
    from railwear.wagon_model.contact_tables import dynamics_table

    table = dynamics_table(s1002(), rail_60e1("1/40"))
    R, V = 300.0, 40 / 3.6
    u = 1.5 * V**2 / (9.81 * R)
    track = Track([straight(30.0), clothoid(30.0, None, R, 0.0, u), arc(250.0, R, u)]).sample(0.25)
    print("\n## R = 300 m, 40 km/h, laden, cant deficiency 0 (t > 16 s)")
    print("| k_outer kN/m | AoA ws1 mrad | AoA ws3 mrad | AoA ws2 mrad | ws1 long. defl. mm (4 sets) | at clearance | Lenoir sticking |")
    print("|---|---|---|---|---|---|---|")
    for k in (298, 498, 798):
        prim = PrimarySuspension(**primary).with_k_outer(k * 1e3)
        wg = SgnssWagon("laden", primary=prim, side_bearer=SideBearer(**extra["side_bearer"]),
                        centre_pivot=CentrePivot(**extra["centre_pivot"]),
                        track=DiscreteTrack() if extra["track_model"] == "discrete" else None)
        m = WagonModel(wg, table, track, V, s_start=15.0)
        stick, defl = [], []
        coef = prim.lenoir_mu * math.tan(prim.lenoir_angle) * prim.lenoir_outer_share

        def progress(t, s):
            if t > 16.0:
                o = m.susp_out[:16]
                f = prim.lenoir_stick_stiffness * np.hypot(o[:, O_FRICTION_X] - o[:, O_SLIDER],
                                                           o[:, O_FRICTION_X + 1] - o[:, O_SLIDER + 1])
                fmax = coef * outer_spring_force(o[:, O_FRICTION_X], prim)
                stick.append(np.mean(f < 0.999 * fmax))
                defl.append(o[:4, 0].copy())

        r = m.run(20.0, sample_every=4, progress=progress)
        kk = r.time > 16.0
        aoa = r.angle_of_attack(1.0)[kk].mean(axis=0) * 1e3
        d = np.mean(defl, axis=0) * 1e3
        at = np.any(np.abs(d) >= prim.longitudinal_clearance * 1e3 - 0.05)
        print(f"| {k} | {aoa[0]:.3f} | {aoa[2]:.3f} | {aoa[1]:.3f} | {', '.join(f'{x:+.2f}' for x in d)} | "
              f"{'yes' if at else 'no'} | {100 * np.mean(stick):.0f} % |", flush=True)


def part_wear(args, primary, extra):
    f = wear_figures(args.stretch, primary, extra)
    w = f["wear"]
    print(f"\n## Wear on km {args.stretch[0]:g}-{args.stretch[1]:g}, laden, one trip ({f['wall_s']:.0f} s)")
    print("| a | k_outer 298 | 498 | 798 | ratio 798/298 |")
    print("|---|---|---|---|---|")
    for a in (1.00, 1.03):
        print(f"| {a:.2f} | {w[(a, 298)]:.4f} | {w[(a, 498)]:.4f} | {w[(a, 798)]:.4f} | {w[(a, 798)] / w[(a, 298)]:.3f} |")
    print(f"a 1.00 -> 1.03 at 498: {f['a_change_pct']:+.1f} %", flush=True)
    return f


def part_sensitivity(args, primary, extra):
    print(f"\n## Sensitivity, km {args.stretch[0]:g}-{args.stretch[1]:g}, laden (wear area mm², 8 wheels)")
    print("| parameter | value | wear a=1.00 k=498 | k ratio a=1.00 | k ratio a=1.03 | a 1.00→1.03 | reason |")
    print("|---|---|---|---|---|---|---|")
    names = args.only or [s[0] for s in SENSITIVITY]
    if args.baseline:
        f = wear_figures(args.stretch, primary, extra, REDUCED)
        print(f"| (defaults) | | {f['wear'][(1.00, 498)]:.4f} | {f['ratio_a100']:.3f} | | "
              f"{f['a_change_pct']:+.1f} % | |", flush=True)
    for name, lo, hi, why in SENSITIVITY:
        if name not in names:
            continue
        for val in (lo, hi):
            f = wear_figures(args.stretch, {**primary, name: val}, extra, REDUCED)
            print(f"| {name} | {val:g} | {f['wear'][(1.00, 498)]:.4f} | {f['ratio_a100']:.3f} | "
                  f"{f['ratio_a103']:.3f} | {f['a_change_pct']:+.1f} % | {why} |", flush=True)


def _check_case(a, primary, extra, load="tare", inclination="line"):
    from railwear.cases.config import parse_case

    text = _case_text(load, a, 498, (0.0, 1.0), primary, extra, irregularity="none", inclination=inclination)
    return parse_case(text, source=f"check_a{a:g}.toml", base_dir=CASES)


def part_stability(args, primary, extra):
    from railwear.cases.checks import run_stability, run_track_shift

    print("\n## Empty wagon: deceleration method and track shift")
    for a in args.a or (1.00, 1.03):
        case = _check_case(a, primary, extra, inclination=args.rail_inclination)
        st = run_stability(case, v_start_kmh=args.v_start, y0=args.y0_mm * 1e-3)
        v = st.values
        print(f"a = {a:.2f}: critical speed {v['critical_speed_kmh']} km/h ({v['detection']}), "
              f"hunting {v['hunting_frequency_hz']} Hz, wavelength {v['hunting_wavelength_m']} m, "
              f"max amplitude {v['max_amplitude_mm']} mm ({st.wall_time:.0f} s) {v['message']}", flush=True)
        if args.only_s1002:
            break
        if not args.no_track_shift:
            ts = run_track_shift(case)
            print(f"   ΣY_rms: {json.dumps({k: v for k, v in ts.values.items() if 'rms' in k})} ({ts.wall_time:.0f} s)",
                  flush=True)


#: the calibration grid (stop stiffness of the longitudinal axlebox guide [N/m]) and the other
#: assumed parameters tried against the same reference (tare S1002, from 7 mm at 132 km/h, before
#: the shoe damping and the FaStrip correction), with the critical speed measured at the 10 MN/m
#: stop (km/h): the limit cycle was insensitive to them. The final model is run from 7 mm at
#: 110 km/h (a 132 km/h start leaves the contact table): S1002 88.9 km/h at 50 MN/m
CALIBRATION_GRID = (10e6, 50e6, 100e6)
TRIED = {"lenoir_stick_stiffness 10 / 20 MN/m": "70.0 / 70.1", "side_bearer.preload 10 kN": "71.4",
         "side_bearer.mu 0.4": "71.6", "centre_pivot.mu 0.4": "72.5",
         "side_bearer.stick_stiffness 3 MN/m": "derailed at 129.6 km/h (wheel lift)",
         "longitudinal_clearance 0 / 0.5 mm": "70.8 / 75.5", "rails 1:30 (conicity 0.13)": "75.4"}


def part_calibrate(args, primary, extra):
    from railwear.cases.checks import run_stability

    print(f"\n## Calibration: tare S1002 critical speed (deceleration method from {args.y0_mm:g} mm at "
          f"{args.v_start:g} km/h), reference 91 km/h (paper); parameter k_long_bump (longitudinal guide stop)")
    for k in CALIBRATION_GRID:
        st = run_stability(_check_case(1.00, {**primary, "k_long_bump": k}, extra), v_start_kmh=args.v_start,
                           y0=args.y0_mm * 1e-3)
        v = st.values
        print(f"k_long_bump {k / 1e6:g} MN/m: {v['critical_speed_kmh']} km/h ({v['detection']}), "
              f"{v['hunting_frequency_hz']} Hz ({st.wall_time:.0f} s) {v['message']}", flush=True)
    print("also tried at 10 MN/m (km/h): " + "; ".join(f"{k}: {v}" for k, v in TRIED.items()))


PARTS = {"curve": part_curve, "wear": part_wear, "sensitivity": part_sensitivity,
         "stability": part_stability, "calibrate": part_calibrate}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("parts", nargs="+", choices=sorted(PARTS))
    ap.add_argument("--stretch", default="0:2.5", help="km S0:S1 of the Rübeland line (wear, sensitivity)")
    ap.add_argument("--set", action="append", metavar="TABLE.FIELD=VALUE",
                    help="override, e.g. primary.lenoir_mu=0.3, side_bearer.preload=9000 (SI)")
    ap.add_argument("--only", action="append", help="sensitivity: only these parameters")
    ap.add_argument("--track", choices=("discrete", "rigid"), default="discrete",
                    help="track model of every part (default: discrete, the case default)")
    ap.add_argument("--no-track-shift", action="store_true")
    ap.add_argument("--rail-inclination", default="line", help="stability: e.g. 1:30 (default: the line's 1:40)")
    ap.add_argument("--baseline", action="store_true", help="sensitivity: also the defaults' row")
    ap.add_argument("--a", type=float, action="append", help="stability: profile factors (default 1.00 and 1.03)")
    ap.add_argument("--only-s1002", action="store_true", help="stability: S1002 only")
    ap.add_argument("--v-start", type=float, default=110.0, help="stability: start speed [km/h]")
    ap.add_argument("--y0-mm", type=float, default=7.0, help="stability: initial lateral offset [mm]")
    args = ap.parse_args(argv)
    args.stretch = tuple(float(x) for x in args.stretch.split(":"))
    primary, extra = _parse_sets(args.set)
    extra["track_model"] = args.track
    for p in args.parts:
        PARTS[p](args, primary, extra)


if __name__ == "__main__":
    sys.exit(main())
