"""Start-up time of the command line: ``railwear --help`` (and ``--version``), each in a fresh
interpreter, for this source tree and optionally for other trees (e.g. an older commit unpacked
with ``git archive``), side by side in one run. Prints medians [s] and ratios.

    python benchmarks/bench_cli.py [--repeat 15] [--tree OLD_TREE ...]

A tree is a repository checkout; it is imported through a temporary folder holding a ``railwear``
package whose subpackages link to the tree's top-level folders (the ``package-dir`` mapping of
pyproject.toml), so no install is needed. Bare interpreter start-up is measured as the floor. (A
tree without --version answers it with a usage error, after the same imports.)
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SUBPACKAGES = ("contact", "wear", "wagon_model", "surrogate", "cases")


def shim(tree: Path, into: Path) -> Path:
    """A folder with ``railwear/`` = the tree's ``railwear/`` files + links to its subpackages."""
    pkg = into / "railwear"
    pkg.mkdir(parents=True)
    for entry in (tree / "railwear").iterdir():
        if entry.name != "__pycache__":
            (pkg / entry.name).symlink_to(entry)
    for sub in SUBPACKAGES:
        if not (pkg / sub).exists():
            (pkg / sub).symlink_to(tree / sub)
    return into


def timed(cmd: list[str], env: dict, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--tree", type=Path, action="append", default=[], help="another source tree to compare")
    a = ap.parse_args()
    trees = [("this tree", ROOT)] + [(str(t), t.resolve()) for t in a.tree]
    py = sys.executable
    with tempfile.TemporaryDirectory() as tmp:
        envs = []
        for i, (name, tree) in enumerate(trees):
            env = dict(os.environ, PYTHONPATH=str(shim(tree, Path(tmp) / str(i))))
            envs.append((name, env))
        # warm the bytecode / file caches once per tree
        for _, env in envs:
            subprocess.run([py, "-c", "from railwear.cases.cli import main; main(['--help'])"], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        floor = timed([py, "-c", "pass"], os.environ.copy(), a.repeat)
        # interleave the trees so that the machine's load affects them alike
        res = {name: {"--help": [], "--version": []} for name, _ in envs}
        for _ in range(a.repeat):
            for name, env in envs:
                for arg in ("--help", "--version"):
                    res[name][arg].append(timed([py, "-c", "import sys; from railwear.cases.cli import main; "
                                                 f"sys.exit(main(['{arg}']))"], env, 1))
    print(f"python start-up (floor): {floor:.3f} s (median of {a.repeat})")
    print(f"{'tree':<40} {'--help [s]':>11} {'--version [s]':>14}")
    base = None
    for name, _ in envs:
        h, v = (statistics.median(res[name][k]) for k in ("--help", "--version"))
        base = base or h
        print(f"{name:<40} {h:11.3f} {v:14.3f}   help: {h / base:.2f}x this tree")


if __name__ == "__main__":
    main()
