"""The ``railwear`` command line.

Each subcommand lives in its own module in :mod:`cases.commands` and exposes
``add_parser(subparsers)`` (registering its options, with ``func=run``) and ``run(args) -> int``.
User-input errors (profiles, contact, configuration) are printed as one line on stderr and give
exit status 2; nothing prints a bare traceback for bad input.
"""
from __future__ import annotations

import argparse
import importlib
import sys

#: subcommand modules in cases.commands, in the order shown by ``railwear --help``
COMMANDS = ["run", "show", "plot", "geometry", "surrogate", "sweep", "check"]


class UserInputError(Exception):
    """Raised by a subcommand for bad user input; printed in one line by :func:`main`."""


def _user_errors() -> tuple[type[BaseException], ...]:
    errors: list[type[BaseException]] = [UserInputError, FileNotFoundError, IsADirectoryError]
    from railwear.contact.errors import ContactError, ProfileError

    errors += [ProfileError, ContactError]
    for mod, name in [("railwear.cases.config", "ConfigError"), ("railwear.wear.errors", "WearError"), ("railwear.cases.line", "LineError"),
                      ("railwear.surrogate.errors", "SurrogateError"), ("railwear.cases.sweep", "SweepError"),
                      ("railwear.wagon_model.errors", "SimulationError")]:
        try:
            errors.append(getattr(importlib.import_module(mod), name))
        except (ImportError, AttributeError):
            pass
    return tuple(errors)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="railwear",
        description="Railway wheel-wear prediction on a specific line, and wheel-profile / "
                    "suspension optimisation. SI inside; files and reports in mm where stated.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"railwear.cases.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"railwear.cases.commands.{name}":
                continue  # subcommand not shipped in this build
            raise
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 1
    try:
        return int(args.func(args) or 0)
    except _user_errors() as exc:
        print(f"railwear {args.command}: error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
