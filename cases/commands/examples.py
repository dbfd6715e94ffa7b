"""``railwear examples``: list the shipped case, sweep and line files, or copy them to a folder."""
from __future__ import annotations

from pathlib import Path

from railwear.cases.commands._common import add_json, report, write_json, wrote


def add_parser(sub) -> None:
    p = sub.add_parser("examples", help="list the shipped cases, sweeps and lines; --copy DIR copies them",
                       description="List the example files shipped with railwear (case files, sweep "
                                   "files, line files) with a one-line description each, or copy them "
                                   "all into a folder to edit and run, e.g. 'railwear examples --copy ex "
                                   "&& railwear run ex/demo_short.toml'. The files refer to each other "
                                   "by name, so the copies work together.")
    p.add_argument("--copy", type=Path, metavar="DIR", default=None,
                   help="copy every example into DIR (created if missing); existing files are not overwritten")
    p.add_argument("--force", action="store_true", help="with --copy: overwrite existing files")
    add_json(p, "the list (name, kind, description[, copied path])")
    p.set_defaults(func=run)


def run(args) -> int:
    from railwear._atomic import atomic_write
    from railwear.errors import UserInputError
    from railwear.examples import example_path, list_examples

    examples = list_examples()
    if args.force and args.copy is None:
        raise UserInputError("--force: only used with --copy DIR")
    say = report(args)
    rows = [{"name": e.name, "kind": e.kind, "description": e.description} for e in examples]
    if args.copy is None:
        w = max(len(e.name) for e in examples)
        for e in examples:
            say(f"{e.name:<{w}}  {e.kind:<5}  {e.description}")
        write_json(args, rows, "list")
        return 0
    dest = Path(args.copy)
    if dest.exists() and not dest.is_dir():
        raise UserInputError(f"--copy {dest}: exists and is not a folder")
    clash = [e.name for e in examples if (dest / e.name).exists()]
    if clash and not args.force:
        raise UserInputError(f"--copy {dest}: {len(clash)} file(s) exist ({', '.join(clash)}); "
                             f"nothing copied (--force overwrites)")
    for e, row in zip(examples, rows):
        with example_path(e.name) as src, atomic_write(dest / e.name, "wb") as fh:
            fh.write(Path(src).read_bytes())
        row["path"] = str(dest / e.name)
        wrote("copied", dest / e.name)
    say(f"copied {len(examples)} examples to {dest}")
    write_json(args, rows, "list")
    return 0
