"""The ``railwear`` command line (argparse only).

Each subcommand lives in its own module in :mod:`railwear.cases.commands` and exposes
``add_parser(subparsers)`` (registering its options, with ``func=run``) and ``run(args) -> int``.
Those modules import only the standard library at module level (the work is imported inside
``run``), so ``railwear --help`` starts fast.

:func:`main` selects matplotlib's Agg backend (before any pyplot import), sets up logging
(``-q`` warnings only, ``-v`` debug; messages on stderr, results on stdout), runs the command and
maps its outcome to the exit status (see :data:`EPILOG`): a :class:`railwear.errors.RailwearError`
is printed as one line and exits with its ``exit_code``; anything unexpected is an internal error
(one line, the traceback with ``-v``). Output piped into ``head`` ends quietly (exit 0).
"""
from __future__ import annotations

import argparse
import importlib
import logging
import os
import re
import sys

from railwear.errors import (EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_OK,
                             RailwearError, UserInputError)

__all__ = ["main", "build_parser", "UserInputError", "COMMANDS", "EPILOG"]

#: subcommand modules in railwear.cases.commands, in the order shown by ``railwear --help``
COMMANDS = ["run", "show", "plot", "compare", "geometry", "surrogate", "sweep", "report", "check", "examples"]

EPILOG = """\
exit status:
  0    ok
  1    verdict fail (e.g. 'railwear check' whose verdict is FAIL)
  2    bad input (case, sweep, line, profile or table file, option)
  3    run failed (e.g. the wagon derailed; the result file records why)
  4    internal error (a bug: please report it; -v shows the traceback)
  130  interrupted

Every command takes -q/--quiet (warnings only, no progress bar) and -v/--verbose (debug
messages); messages go to stderr, results to stdout. --json PATH writes the numbers as JSON to
PATH, --json - to stdout (then the text report goes to stderr). 'railwear examples' lists the
shipped cases, sweeps and lines; 'railwear COMMAND --help' describes a command."""

log = logging.getLogger("railwear.cli")


def _add_verbosity(p: argparse.ArgumentParser, top: bool) -> None:
    """``-q/-v`` on the main parser (defaults) and on each subparser (defaults suppressed, so a
    subcommand without them keeps what was given before the command name)."""
    g = p.add_argument_group("output") if not top else p
    d = {} if top else {"default": argparse.SUPPRESS}
    g.add_argument("-q", "--quiet", action="store_true", help="warnings and errors only, no progress bar",
                   **({"default": False} if top else d))
    g.add_argument("-v", "--verbose", action="count", help="more messages (debug); tracebacks of internal errors",
                   **({"default": 0} if top else d))


class _VersionAction(argparse.Action):
    """``--version``: reads :data:`railwear.__version__` (installed metadata) only when asked."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0,
                         help=help or "show the version and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        import railwear

        print(f"railwear {railwear.__version__}")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="railwear",
        description="Railway wheel-wear prediction on a specific line, and wheel-profile / "
                    "suspension optimisation. SI inside; files and reports in mm where stated.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action=_VersionAction)
    _add_verbosity(parser, top=True)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"railwear.cases.commands.{name}").add_parser(sub)
        _add_verbosity(sub.choices[name], top=False)
    return parser


class _StderrHandler(logging.StreamHandler):
    """A handler that writes to the *current* ``sys.stderr`` (which tests and callers may swap)."""

    _railwear_cli = True

    def __init__(self):
        super().__init__(sys.stderr)

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):   # StreamHandler.__init__ assigns it; always use sys.stderr
        pass


def _setup_logging(quiet: bool, verbose: int) -> None:
    logger = logging.getLogger("railwear")
    handler = next((h for h in logger.handlers if getattr(h, "_railwear_cli", False)), None)
    if handler is None:
        handler = _StderrHandler()
        logger.addHandler(handler)
    level = logging.WARNING if quiet else (logging.DEBUG if verbose else logging.INFO)
    handler.setFormatter(logging.Formatter("%(name)s: %(levelname)s: %(message)s" if verbose
                                           else "railwear: %(message)s"))
    handler.setLevel(level)
    logger.setLevel(level)


def _select_agg_backend() -> None:
    """The CLI only writes files: matplotlib's Agg backend, chosen before any pyplot import."""
    os.environ["MPLBACKEND"] = "Agg"
    mpl = sys.modules.get("matplotlib")
    if mpl is not None and "pyplot" not in sys.modules:
        mpl.use("Agg")


def _silence_stdout() -> None:
    """After a broken pipe (``railwear … | head``): point stdout at devnull so that the final
    flush at exit raises nothing (the recipe of the Python docs, 'Note on SIGPIPE')."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


#: options whose value may start with '-' (a negative number): argparse would take
#: ``--stretch -1:0.3`` for two options, so the pair is glued to ``--stretch=-1:0.3`` first
#: (and the value is then checked, and refused with a reason, by the command)
NEGATIVE_VALUE_OPTIONS = ("--stretch",)
_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


def glue_negative_values(argv: list[str]) -> list[str]:
    """``[..., "--stretch", "-1:0.3", ...]`` -> ``[..., "--stretch=-1:0.3", ...]`` (not after ``--``)."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--":
            out.extend(argv[i:])
            break
        if a in NEGATIVE_VALUE_OPTIONS and i + 1 < len(argv) and _NEGATIVE_VALUE.match(argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _run(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    cmd = f"railwear {args.command}"
    try:
        if not getattr(args, "json_checked_by_command", False):
            from railwear.cases.commands._common import check_json

            check_json(args)     # --json PATH must be writable before the command's work
        return int(args.func(args) or 0)
    except RailwearError as exc:
        print(f"{cmd}: error: {exc.one_line()}", file=sys.stderr)
        log.debug("traceback", exc_info=True)
        return int(exc.exit_code)
    except (FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError) as exc:
        msg = " ".join(str(exc).split())
        print(f"{cmd}: error: {type(exc).__name__}: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"{cmd}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        raise
    except Exception as exc:  # noqa: BLE001 - the one place that turns a bug into exit status 4
        msg = " ".join(str(exc).split())
        hint = "" if args.verbose else "; run again with -v for the traceback"
        print(f"{cmd}: internal error: {type(exc).__name__}: {msg} (a bug in railwear: please "
              f"report it{hint})", file=sys.stderr)
        if args.verbose:
            import traceback

            traceback.print_exc(file=sys.stderr)
        return EXIT_INTERNAL


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (see :data:`EPILOG`)."""
    _select_agg_backend()
    try:
        parser = build_parser()
        args = parser.parse_args(glue_negative_values(sys.argv[1:] if argv is None else list(argv)))
        _setup_logging(args.quiet, args.verbose)
        if not getattr(args, "func", None):
            parser.print_help(sys.stderr)
            return EXIT_BAD_INPUT
        from railwear._interrupt import swallowed_interrupts

        with swallowed_interrupts() as lost:
            rc = _run(parser, args)
        if lost and rc == EXIT_OK:      # a Ctrl-C that Python could not raise: still an interrupt
            print(f"railwear {args.command}: interrupted", file=sys.stderr)
            rc = EXIT_INTERRUPTED
        sys.stdout.flush()
        return rc
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
