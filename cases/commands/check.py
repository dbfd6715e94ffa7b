"""``railwear check``: EN 14363 acceptance checks of a case (paper §5, Table 5).

Twist test (wheel lift and Y/Q on the twisted R = 150 m track at 5 km/h), running stability
(deceleration method) and track shift force (ΣY_rms at 132/110/91 km/h); see
:mod:`cases.checks` for what is implemented and its assumptions. ``--test linear`` (not part of
``all``, which keeps meaning the three EN 14363 tests) is the eigenvalue analysis of the wagon
linearised about centred running, with and without friction (:mod:`wagon_model.linear_stability`);
with ``--with-stability`` the deceleration method runs too and its critical speed is printed
beside the linear ones.
"""
from __future__ import annotations

from pathlib import Path

from railwear.cases.commands._common import add_json, report, write_json, wrote

_CHOICES = ("twist", "stability", "track-shift", "linear", "all")
#: options of the linear test: (argparse dest, option name, default [km/h])
_LINEAR_OPTS = (("v_min_kmh", "--v-min-kmh", 10.0, "lowest speed"),
                ("v_max_kmh", "--v-max-kmh", 200.0, "highest speed"),
                ("v_step_kmh", "--v-step-kmh", 5.0, "speed step"))


def add_parser(sub) -> None:
    p = sub.add_parser("check", help="EN 14363 checks: twist test, running stability, track shift force",
                       description="EN 14363 acceptance checks of a case file (paper §5): twist test "
                                   "(wheel lift of the leading outer wheel < 5 mm, Y/Q < 1.2), running "
                                   "stability (deceleration method, critical speed > 51 km/h) and track "
                                   "shift force (ΣY_rms at 132/110/91 km/h vs ½·0.85·(10 + 2Q0/3) kN). "
                                   "Prints a verdict table, writes OUT/<case>_check.h5 and figures. "
                                   "Exit status 0 when every test passes, 1 when one fails.")
    p.add_argument("case", type=Path, help="case file (TOML), e.g. check_s1002.toml of 'railwear examples'")
    p.add_argument("--test", choices=_CHOICES, default="all",
                   help="which test (default all = twist, stability, track-shift; 'linear' = eigenvalue "
                        "analysis with/without friction, not part of all)")
    for dest, opt, default, what in _LINEAR_OPTS:
        p.add_argument(opt, dest=dest, type=float, default=None,
                       help=f"linear test: {what} of the speed grid [km/h] (default {default:g})")
    p.add_argument("--with-stability", action="store_true",
                   help="linear test: also run the deceleration method and print its critical speed beside")
    add_json(p, "the numbers per test")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: the case's [output] folder)")
    p.add_argument("--shims", choices=("standard", "paper", "none"), default="standard",
                   help="twist-test shims: from the standard's formulas (default), the paper's numbers, or none")
    p.add_argument("--no-figures", action="store_true", help="do not write figures")
    p.set_defaults(func=run)


def run(args) -> int:
    from railwear.cases.checks import TESTS, linear_speeds_kmh, plot_results, run_checks, verdict_lines, write_hdf5
    from railwear.cases.config import load_case
    from railwear.errors import EXIT_OK, EXIT_VERDICT_FAIL, UserInputError

    given = {dest: getattr(args, dest, None) for dest, *_ in _LINEAR_OPTS}
    opt_name = {dest: opt for dest, opt, *_ in _LINEAR_OPTS}
    if args.test != "linear":
        for dest, v in given.items():
            if v is not None:
                raise UserInputError(f"{opt_name[dest]}: only used with --test linear")
        if getattr(args, "with_stability", False):
            raise UserInputError("--with-stability: only used with --test linear")
    lin = {dest: (given[dest] if given[dest] is not None else default) for dest, _, default, _ in _LINEAR_OPTS}
    if args.test == "linear":
        try:
            linear_speeds_kmh(**lin)
        except ValueError as exc:
            dest, _, reason = str(exc).partition(": ")
            raise UserInputError(f"{opt_name.get(dest, dest)}: {reason}") from None
    case = load_case(args.case)
    if args.test == "all":
        tests = TESTS
    elif args.test == "linear":
        tests = ("stability", "linear") if args.with_stability else ("linear",)
    else:
        tests = (args.test,)
    results = run_checks(case, tests, twist={"shims": args.shims}, linear=lin)
    say = report(args)
    for line in verdict_lines(case, results):
        say(line)
    out = Path(args.out) if args.out is not None else Path(case.output.folder)
    h5 = out / f"{case.name}_check.h5"
    write_hdf5(h5, case, results)
    wrote("result", h5)
    if case.output.figures and not args.no_figures:
        for f in plot_results(out, case, results):
            wrote("figure", f)
    passed = all(bool(r.passed) for r in results)
    write_json(args, {"case": case.name, "tests": {r.test: r.as_json() for r in results}, "pass": passed},
               "numbers", ensure_ascii=False, default=float)
    return EXIT_OK if passed else EXIT_VERDICT_FAIL
