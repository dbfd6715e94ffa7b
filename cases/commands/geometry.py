"""``railwear geometry``: wheelset–track contact geometry and EN 15302 conicity report."""
from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

from railwear.cases.commands._common import add_json, report, write_json, wrote

#: defaults of the lengths [m], as :mod:`railwear.contact.geometry` gives them (a test checks
#: that they agree; written here so that ``--help`` does not import the contact package)
DEFAULT_GAUGE = 1.435
DEFAULT_FLANGE_BACK = 1.360
DEFAULT_RADIUS = 0.46


def add_parser(sub) -> None:
    p = sub.add_parser("geometry", help="contact-point chart, rolling-radius difference and conicity",
                       description="Rigid contact geometry of a wheelset on track: contact points for "
                                   "y = -10 ... +10 mm, the rolling-radius difference and the EN 15302 "
                                   "equivalent conicity. Lengths on the command line in metres (gauge, "
                                   "flange back) as written; report in mm.")
    p.add_argument("--wheel", default="S1002", help="wheel profile name: S1002 or S1002Axxx (default S1002)")
    p.add_argument("--a", type=float, default=None, help="profile factor a in [0.90, 1.10] (overrides --wheel)")
    p.add_argument("--wheel-file", type=Path, help="wheel profile file (.prw or two-column CSV in mm)")
    p.add_argument("--rail", default="60E1", help="rail name: 60E1/UIC60 or 60E2 (60E1 geometry) (default 60E1)")
    p.add_argument("--inclination", default=None,
                   help="rail inclination, e.g. 1/40, 1/20, inf (default 1/40; a --rail-file is used "
                        "as it is, already inclined or not, unless this is given)")
    p.add_argument("--rail-file", type=Path, help="rail profile file (.prr or two-column CSV in mm)")
    p.add_argument("--gauge", type=float, default=DEFAULT_GAUGE, help=f"track gauge [m] (default {DEFAULT_GAUGE})")
    p.add_argument("--curve-radius", type=float, default=None, help="curve radius [m] for the gauge widening of paper Eq. (1)")
    p.add_argument("--flange-back", type=float, default=DEFAULT_FLANGE_BACK,
                   help=f"flange-back spacing [m] (default {DEFAULT_FLANGE_BACK:.3f})")
    p.add_argument("--radius", type=float, default=DEFAULT_RADIUS, help=f"nominal rolling radius [m] (default {DEFAULT_RADIUS})")
    p.add_argument("--out", type=Path, default=Path("out"), help="folder for the default figure (default out/)")
    p.add_argument("--plot", type=Path, help="figure file (PNG); default OUT/geometry_<wheel>_<rail>.png")
    add_json(p, "the numbers")
    p.set_defaults(func=run)


def _wheel(args):
    from railwear.contact.profile_io import load_profile
    from railwear.contact.profiles import s1002_scaled, wheel_by_name

    if args.wheel_file is not None:
        return load_profile(args.wheel_file, "wheel")
    if args.a is not None:
        return s1002_scaled(args.a)
    return wheel_by_name(args.wheel)


def _rail(args):
    from railwear.contact.profile_io import load_profile
    from railwear.contact.profiles import incline, parse_inclination, rail_by_name

    if args.rail_file is not None:
        rail = load_profile(args.rail_file, "rail")
        return incline(rail, parse_inclination(args.inclination)) if args.inclination else rail
    return rail_by_name(args.rail, args.inclination or "1/40")


def run(args: argparse.Namespace) -> int:
    from railwear.cases.geometry_report import GeometryReport
    from railwear.contact.errors import ProfileError
    from railwear.contact.geometry import WheelsetTrack

    for name in ("gauge", "flange_back", "radius"):
        v = getattr(args, name)
        if not math.isfinite(v):
            raise ProfileError(f"--{name.replace('_', '-')} = {v} is not a finite number")
    wheel, rail = _wheel(args), _rail(args)
    track = WheelsetTrack(wheel, rail, gauge=args.gauge, curve_radius=args.curve_radius,
                          flange_back=args.flange_back, nominal_radius=args.radius)
    geo = GeometryReport.compute(track)
    say = report(args)
    for line in geo.summary_lines():
        say(line)
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", f"geometry_{wheel.name}_{rail.name}")
    plot = args.plot or (args.out / f"{stem}.png")
    geo.plot(plot)
    wrote("figure", plot)
    write_json(args, geo.to_dict(), "numbers", allow_nan=False)
    return 0
