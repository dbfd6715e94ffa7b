"""Result files of ``railwear run``: one HDF5 file per run, never half-written.

Layout (SI inside, units as attributes):

* root attributes: ``status`` ("complete" | "failed"), ``reason``, ``case_name``, ``created``,
  ``railwear_version``, ``exudyn_version``, ``numpy_version``, ``seed``, ``wall_time_s``,
  ``mileage_m``, ``stretch_m`` (s0, s1), ``wheel_names``;
* ``case_toml``: the case echo (string dataset);
* ``y``: profile grid [m]; ``initial/dr`` (8, n) [m]; ``initial/flange`` (8, 3) Sh, Sd, qR [m];
* ``iterations/NNNN/``: ``depth`` (8, n), ``area`` (8,), ``dr`` (8, n), ``flange`` (8, 3) and
  attributes ``direction``, ``simulated_distance_m``, ``step_distance_m``, ``mileage_m``,
  ``wall_time_s``;
* ``summary/``: ``wear_area_m2`` (8,), ``depth`` (8, n) total, ``final_dr`` (8, n);
* ``samples/``: the contact samples of the last iteration, thinned (wear.samples layout).

The file is written under a temporary name in the target folder and renamed when complete
(:func:`cases.atomic.atomic_output`), so an interrupted run leaves no partial result.
"""
from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from railwear.cases.atomic import atomic_output

WHEEL_NAMES = ("1L", "1R", "2L", "2R", "3L", "3R", "4L", "4R")


def _versions() -> dict:
    import exudyn
    import numpy

    try:
        from importlib.metadata import version
        rw = version("railwear")
    except Exception:  # pragma: no cover - not installed
        rw = "unknown"
    return {"railwear_version": rw, "exudyn_version": exudyn.__version__, "numpy_version": numpy.__version__}


def write_result(path, *, case_name: str, case_toml: str, status: str, reason: str = "", loop=None,
                 stretch=(0.0, 0.0), seed: int = 0, wall_time: float = 0.0, thin: int = 10) -> Path:
    """Write the result file atomically; ``loop`` is a :class:`wear.loop.LoopResult` or None."""
    path = Path(path)
    with atomic_output(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs.update(_versions())
            f.attrs["status"] = status
            f.attrs["reason"] = reason
            f.attrs["case_name"] = case_name
            f.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
            f.attrs["seed"] = int(seed)
            f.attrs["wall_time_s"] = float(wall_time)
            f.attrs["stretch_m"] = np.asarray(stretch, dtype=float)
            f.attrs["wheel_names"] = ",".join(WHEEL_NAMES)
            f.create_dataset("case_toml", data=case_toml)
            f.attrs["mileage_m"] = float(loop.mileage) if loop is not None else 0.0
            if loop is None:
                return path
            f.create_dataset("y", data=loop.y).attrs["unit"] = "m"
            g = f.create_group("initial")
            g.create_dataset("dr", data=loop.initial_dr).attrs["unit"] = "m"
            g.create_dataset("flange", data=loop.initial_flange).attrs["columns"] = "Sh,Sd,qR [m]"
            it_g = f.create_group("iterations")
            for k, it in enumerate(loop.iterations):
                gi = it_g.create_group(f"{k:04d}")
                gi.create_dataset("depth", data=it.depth, compression="gzip")
                gi.create_dataset("area", data=it.area)
                gi.create_dataset("dr", data=it.profiles_dr, compression="gzip")
                gi.create_dataset("flange", data=it.flange)
                gi.attrs.update(direction=it.direction, simulated_distance_m=it.simulated_distance,
                                step_distance_m=it.step_distance, mileage_m=it.mileage, wall_time_s=it.wall_time)
            s = f.create_group("summary")
            if loop.iterations:
                s.create_dataset("wear_area_m2", data=loop.area)
                s.create_dataset("depth", data=loop.total_depth, compression="gzip")
                s.create_dataset("final_dr", data=loop.iterations[-1].profiles_dr, compression="gzip")
            if loop.last_samples is not None:
                loop.last_samples.subset(0, loop.last_samples.n_samples).write_hdf5(f.create_group("samples")) \
                    if thin <= 1 else _thinned(loop.last_samples, thin).write_hdf5(f.create_group("samples"))
    return path


def _thinned(samples, thin: int):
    from dataclasses import fields

    from railwear.wear.samples import ContactSamples

    kw = {fl.name: (getattr(samples, fl.name)[::thin] if getattr(samples, fl.name) is not None else None)
          for fl in fields(samples)}
    kw["dt"] = kw["dt"] * thin
    return ContactSamples(**kw)


@dataclass
class ResultSummary:
    status: str
    reason: str
    case_name: str
    total_wear_area_mm2: float
    wear_area_mm2: dict
    mileage_km: float
    wall_time_s: float
    result_file: str
    n_iterations: int
    figures: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"status": self.status, "reason": self.reason, "case": self.case_name,
                "total_wear_area_mm2": self.total_wear_area_mm2, "wear_area_mm2": self.wear_area_mm2,
                "mileage_km": self.mileage_km, "wall_time_s": self.wall_time_s,
                "result_file": self.result_file, "iterations": self.n_iterations, "figures": self.figures}

    def lines(self) -> list[str]:
        out = [f"case {self.case_name}: {self.status}" + (f" ({self.reason})" if self.reason else ""),
               f"  mileage {self.mileage_km:.3f} km in {self.n_iterations} wear iteration(s), "
               f"wall time {self.wall_time_s:.1f} s"]
        if self.wear_area_mm2:
            out.append("  wear area [mm²]  " + "  ".join(f"{k} {v:.4f}" for k, v in self.wear_area_mm2.items()))
            out.append(f"  total wear area {self.total_wear_area_mm2:.4f} mm² (8 wheels)")
        out.append(f"  result: {self.result_file}")
        for fig in self.figures:
            out.append(f"  figure: {fig}")
        return out


def read_summary(path) -> ResultSummary:
    """Summary of an existing result file (``railwear show``)."""
    path = Path(path)
    try:
        f = h5py.File(path, "r")
    except (OSError, FileNotFoundError) as exc:
        raise FileNotFoundError(f"{path}: not a readable railwear result file ({exc})") from None
    with f:
        areas = {}
        total = 0.0
        n_it = len(f["iterations"]) if "iterations" in f else 0
        if "summary" in f and "wear_area_m2" in f["summary"]:
            a = f["summary/wear_area_m2"][()] * 1e6
            areas = {n: float(v) for n, v in zip(WHEEL_NAMES, a)}
            total = float(a.sum())
        return ResultSummary(str(f.attrs.get("status", "?")), str(f.attrs.get("reason", "")),
                             str(f.attrs.get("case_name", "?")), total, areas,
                             float(f.attrs.get("mileage_m", 0.0)) / 1e3, float(f.attrs.get("wall_time_s", 0.0)),
                             str(path), n_it)
