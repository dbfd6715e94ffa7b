"""Helpers shared by the subcommands: ``--json PATH|-`` and the text report (standard library
only, so that registering the subcommands stays fast)."""
from __future__ import annotations

import logging
import sys
from pathlib import Path

log = logging.getLogger("railwear.cli")

STDOUT = "-"


def json_dest(text: str):
    """argparse type of ``--json``: ``-`` (stdout) or a path."""
    return STDOUT if text == STDOUT else Path(text)


def add_json(p, what: str) -> None:
    """``--json PATH|-``: write ``what`` as JSON to PATH, or to stdout with ``-``."""
    p.add_argument("--json", type=json_dest, default=None, metavar="PATH|-",
                   help=f"write {what} as JSON to PATH ('-': to stdout, the text report then goes to stderr)")


def json_to_stdout(args) -> bool:
    return getattr(args, "json", None) == STDOUT


def report(args):
    """The function that prints the text report: stdout, or the log (stderr) when the JSON goes
    to stdout."""
    if json_to_stdout(args):
        return lambda line="": log.info("%s", line)
    return print


def _same_folder(a, b) -> bool:
    try:
        return Path(a).expanduser().resolve() == Path(b).expanduser().resolve()
    except OSError:
        return False


def check_json(args, creates=None) -> None:
    """Before the command's work: ``--json PATH`` must be writable and its folder must exist,
    unless it is ``creates`` (the output folder the command makes). Raises
    :class:`railwear.errors.OutputError`. Missing folders are never created for the JSON."""
    dest = getattr(args, "json", None)
    if dest is None or dest == STDOUT:
        return
    from railwear._atomic import check_writable

    allowed = creates is not None and _same_folder(Path(dest).parent, creates)
    check_writable(dest, create=allowed, what="--json")


def write_json(args, data, what: str = "numbers", *, done: str | None = None, **dumps_kw) -> None:
    """Write ``data`` to ``args.json`` (a path: atomically, into an existing folder; ``-``:
    stdout); nothing without it. A failure is an :class:`railwear.errors.OutputError` naming the
    path and, with ``done``, what was already achieved (e.g. the run's result file)."""
    dest = getattr(args, "json", None)
    if dest is None:
        return
    import json

    dumps_kw.setdefault("indent", 1)
    text = json.dumps(data, **dumps_kw) + "\n"
    if dest == STDOUT:
        sys.stdout.write(text)
        return
    from railwear._atomic import atomic_write, check_writable
    from railwear.errors import OutputError

    note = f" ({done})" if done else ""
    try:
        check_writable(dest, create=False, what="--json")
        with atomic_write(dest, "w") as fh:
            fh.write(text)
    except OutputError as exc:
        raise OutputError(f"{exc}{note}") from None
    except OSError as exc:
        raise OutputError(f"--json {dest}: {exc.strerror or ' '.join(str(exc).split())}{note}") from None
    log.info("%s: %s", what, dest)


def wrote(what: str, path) -> None:
    """Say that a file was written (an info message on stderr; hidden by -q)."""
    log.info("%s: %s", what, path)
