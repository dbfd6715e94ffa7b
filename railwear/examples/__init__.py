"""The shipped examples: case files (``*.toml`` with ``[vehicle]``), sweep files (``*.toml`` with
``base_case``) and line files (``*.csv``), in one flat folder of package data.

Read them through :mod:`importlib.resources` (they may sit in a zip or a wheel)::

    from railwear.examples import example_path, list_examples
    with example_path("demo_short.toml") as case_file:   # a real file for the duration
        ...

The references between them (a case naming its line file, a sweep its base case) are file names
relative to this folder, so a copy (``railwear examples --copy DIR``) keeps working.
"""
from __future__ import annotations

import contextlib
from dataclasses import dataclass
from importlib import resources

__all__ = ["Example", "list_examples", "example_path", "example_text", "KINDS"]

#: example kinds in the order listed
KINDS = ("case", "sweep", "line", "doc")
_SUFFIXES = (".toml", ".csv", ".md")
_WIDTH = 160        #: longest one-line description


@dataclass(frozen=True)
class Example:
    """One shipped file: ``name`` (file name), ``kind`` (case, sweep, line, doc), ``description``
    (one line)."""

    name: str
    kind: str
    description: str


def _root():
    return resources.files(__name__)


def _describe(name: str, text: str) -> tuple[str, str]:
    lines = text.splitlines()
    if name.endswith(".md"):
        title = next((ln.lstrip("# ").strip() for ln in lines if ln.strip()), name)
        return "doc", title
    if name.endswith(".csv"):
        for ln in lines:
            if ln.lower().startswith("# name:"):
                return "line", ln.split(":", 1)[1].strip()
        return "line", next((ln.lstrip("# ").strip() for ln in lines if ln.startswith("#")), "")
    keys = {ln.split("=")[0].strip(): ln.split("=", 1)[1].strip() for ln in lines
            if "=" in ln and not ln.lstrip().startswith(("#", "["))}
    if "base_case" in keys:
        desc = keys.get("description", "").split("#")[0].strip().strip('"')
        if desc:
            return "sweep", desc
    head = []                      # the first comment paragraph, on one line
    for ln in lines:
        if not ln.startswith("#") or ln.strip() == "#":
            break
        head.append(ln.lstrip("# ").strip())
    text = " ".join(head)
    text = text.split(". ", 1)[0].rstrip(".") + "."      # its first sentence
    if len(text) > _WIDTH:
        text = text[:_WIDTH - 1].rsplit(" ", 1)[0].rstrip(",;:") + " …"
    return ("sweep" if "base_case" in keys else "case"), text


def list_examples() -> list[Example]:
    """The shipped examples, cases first, then sweeps, lines and the README; by name within."""
    out = []
    for entry in _root().iterdir():
        name = entry.name
        if not entry.is_file() or not name.endswith(_SUFFIXES):
            continue
        kind, desc = _describe(name, entry.read_text(encoding="utf-8"))
        out.append(Example(name, kind, desc))
    return sorted(out, key=lambda e: (KINDS.index(e.kind), e.name))


def _entry(name: str):
    names = [e.name for e in list_examples()]
    if name not in names:
        raise FileNotFoundError(f"{name}: no such example (shipped: {', '.join(names)})")
    return _root() / name


def example_text(name: str) -> str:
    """The text of the example file ``name`` (e.g. ``"demo_short.toml"``)."""
    return _entry(name).read_text(encoding="utf-8")


@contextlib.contextmanager
def example_path(name: str):
    """Context manager: a file-system path of the example ``name``. Inside an installed package
    folder it is the file itself (the references between examples then resolve); from a zip it is
    a temporary copy of the whole folder."""
    _entry(name)
    with resources.as_file(_root()) as folder:
        yield folder / name
