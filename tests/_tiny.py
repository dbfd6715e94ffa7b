"""The smallest run the tests use (a helper module, not a test file): the tare wagon on the first
50 m of the R 300 m test curve, no irregularity, no figures (a few seconds)."""
from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "railwear" / "examples"
LINE = EXAMPLES / "curve_r300.csv"


def tiny_case(folder: Path, name: str = "tiny", out: Path | None = None, km: float = 0.05,
              irregularity: str = "none", seed: int = 1, load: str = "tare") -> Path:
    """Write the tiny case file ``folder/<name>.toml`` (output folder ``out``, default
    ``folder/out``) and return its path."""
    folder.mkdir(parents=True, exist_ok=True)
    out = out if out is not None else folder / "out"
    p = folder / f"{name}.toml"
    p.write_text(f"""
[vehicle]
load = "{load}"
[line]
file = "{LINE.as_posix()}"
stretch_km = [0.0, {km}]
[track]
irregularity = "{irregularity}"
seed = {seed}
[output]
figures = false
folder = "{Path(out).as_posix()}"
""")
    return p


def entries(folder: Path) -> list[str]:
    """Names in ``folder`` (sorted; [] when it does not exist)."""
    folder = Path(folder)
    return sorted(q.name for q in folder.iterdir()) if folder.is_dir() else []


def one_line_error(err: str, *words) -> str:
    """Assert that ``err`` (stderr of a command) is one line without a traceback and contains
    ``words``; returns it."""
    err = err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    for w in words:
        assert w in err, (w, err)
    return err
