"""Checkpoints of a run: the wear loop's state after a wear step, so that an interrupted run
resumes without losing its completed steps (issue 19).

``<folder>/<case>.checkpoint.h5`` is written by :func:`cases.run.run_case` after every wear step
but the last (``[output] checkpoint``, default on), atomically like every railwear file
(:func:`cases.atomic.atomic_output`: an interruption while writing leaves the previous
checkpoint), and removed once the complete result file is written. A run that failed keeps it.

A wear step ends where the next dynamics pass starts afresh from the start of the stretch with
the updated profiles, so the loop's state is all a resume needs: the eight current profiles (all
their points, so the resumed profiles are bit-identical), the completed steps (everything the
result file shows of them), the adaptive step's state (:class:`wear.loop.LoopState`), the passes
retried at half the step and the wall time so far. The wagon's restart state
(``WagonModel.state`` / ``save_state``) is not needed between passes; inside a pass it is what
the half-step retry uses. A resumed run therefore gives the result of the uninterrupted one, to
round-off (the contact tables of the resumed profiles are rebuilt, content-keyed, identical).

Layout (railwear HDF5 convention :mod:`railwear.hdf5`, ``kind = "checkpoint"``, SI)::

    /            attrs: case_name, stretch_m (s0, s1), workers, steps, mileage_m, wall_time_s
    case_toml    the case echo the checkpoint belongs to
    retried_passes (str)
    profiles/<1L … 4R>/y, dr  attrs name, source ("" for none)
    state/       attrs delta_d_m, change; rate (wheel, y) when known
    iterations/<field>  every wear.loop.Iteration field stacked over the steps

It is used only by the run it was written for (:func:`read_checkpoint`): the same case
(:func:`cases.config.same_case`), stretch and number of chunk workers; otherwise the run starts
from the beginning (and says why).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railwear import hdf5 as rh5
from railwear.cases.atomic import atomic_output
from railwear.hdf5 import WHEEL_NAMES

__all__ = ["Checkpoint", "checkpoint_path", "write_checkpoint", "read_checkpoint", "remove_checkpoint"]


@dataclass
class Checkpoint:
    """What :func:`read_checkpoint` returns: the wear loop's ``iterations``, current ``profiles``
    (8) and ``state``, the ``retried`` passes and the ``wall_time_s`` so far."""

    iterations: list
    profiles: tuple
    state: object
    retried: list
    wall_time_s: float

    def resume(self) -> tuple:
        """The ``resume`` argument of :func:`wear.loop.wear_loop`."""
        return self.iterations, self.profiles, self.state


def checkpoint_path(out_dir, case_name: str) -> Path:
    """``<out_dir>/<case_name>.checkpoint.h5``."""
    return Path(out_dir) / f"{case_name}.checkpoint.h5"


def _stretch(stretch) -> np.ndarray:
    return np.asarray([math.nan, math.nan] if stretch is None else stretch, dtype=float)


def write_checkpoint(path, *, case_name: str, case_toml: str, stretch, workers: int, loop, retried=(),
                     wall_time_s: float = 0.0) -> Path:
    """Write the checkpoint of ``loop`` (a :class:`wear.loop.LoopResult` after a step) atomically."""
    from railwear.wear.loop import Iteration

    path = Path(path)
    its = loop.iterations
    with atomic_output(path) as tmp:
        with rh5.create(tmp, "checkpoint") as f:
            f.attrs.update({"case_name": case_name, "stretch_m": _stretch(stretch), "workers": int(workers),
                            "steps": len(its), "mileage_m": float(loop.mileage),
                            "wall_time_s": float(wall_time_s)})
            f.create_dataset("case_toml", data=case_toml, dtype=rh5.STR)
            f.create_dataset("retried_passes", data=np.array(list(retried), dtype=object), dtype=rh5.STR)
            g = f.create_group("profiles")
            for name, p in zip(WHEEL_NAMES, loop.profiles):
                gp = g.create_group(name)
                gp.create_dataset("y", data=np.asarray(p.y, float))
                gp.create_dataset("dr", data=np.asarray(p.dr, float))
                gp.attrs["name"] = str(p.name)
                gp.attrs["source"] = "" if p.source is None else str(p.source)
            st = f.create_group("state")
            st.attrs["delta_d_m"] = float(loop.state.delta_d)
            st.attrs["change"] = float(loop.state.change)
            if loop.state.rate is not None:
                st.create_dataset("rate", data=np.asarray(loop.state.rate, float), compression="gzip", shuffle=True)
            gi = f.create_group("iterations")
            for fl in dataclasses.fields(Iteration):
                vals = [getattr(i, fl.name) for i in its]
                if fl.type == "str" or (vals and isinstance(vals[0], str)):
                    gi.create_dataset(fl.name, data=np.asarray([str(v) for v in vals], dtype=object), dtype=rh5.STR)
                else:
                    # uncompressed: the file is rewritten after every step and removed when the
                    # run is complete; gzip of the (k, 8, 1201) histories took 1.3 s at step 189
                    # of a 2 000 km run (0.16 s raw, 29 MB) and grows with k, 5-10 % of a step
                    gi.create_dataset(fl.name, data=np.stack([np.asarray(v, dtype=float) for v in vals]))
    return path


def read_checkpoint(path, case, stretch=None, workers: int = 1) -> tuple[Checkpoint | None, str]:
    """``(checkpoint, "")`` if ``path`` holds a checkpoint of this run (``case``, ``stretch`` (s0,
    s1) [m] or None, ``workers``), else ``(None, why not)``: missing, unreadable, of another case,
    stretch or number of workers. The case may differ in its stop criterion and output-only keys
    (:func:`cases.config.resumable_case`)."""
    from railwear.cases.config import resumable_case
    from railwear.contact.profiles import WheelProfile
    from railwear.wear.loop import Iteration, LoopState

    path = Path(path)
    if not path.is_file():
        return None, "no checkpoint"
    try:
        with rh5.reading(path, kind="checkpoint") as f:
            if not resumable_case(rh5.text(f["case_toml"]), case):
                return None, f"{path.name} belongs to another version of the case"
            if not np.array_equal(np.asarray(f.attrs["stretch_m"], float), _stretch(stretch), equal_nan=True):
                return None, f"{path.name} was written for another stretch"
            if int(f.attrs["workers"]) != int(workers):
                return None, f"{path.name} was written with --workers {int(f.attrs['workers'])}"
            profiles = tuple(WheelProfile(f[f"profiles/{n}/y"][()], f[f"profiles/{n}/dr"][()],
                                          str(f[f"profiles/{n}"].attrs["name"]),
                                          str(f[f"profiles/{n}"].attrs["source"]) or None) for n in WHEEL_NAMES)
            st = f["state"]
            state = LoopState(float(st.attrs["delta_d_m"]), st["rate"][()] if "rate" in st else None,
                              float(st.attrs["change"]))
            gi = f["iterations"]
            k = int(f.attrs["steps"])
            cols = {}
            for fl in dataclasses.fields(Iteration):
                d = gi[fl.name]
                cols[fl.name] = rh5.strings(d) if _is_str(d) else d[()]
                if len(cols[fl.name]) != k:
                    raise ValueError(f"iterations/{fl.name} has {len(cols[fl.name])} entries, not {k}")
            its = []
            for i in range(k):
                kw = {}
                for name, v in cols.items():
                    x = v[i]
                    kw[name] = x if isinstance(x, str) else (float(x) if np.ndim(x) == 0 else np.array(x))
                its.append(Iteration(**kw))
            retried = rh5.strings(f["retried_passes"]) if "retried_passes" in f else []
            wall = float(f.attrs.get("wall_time_s", 0.0))
    except rh5.ResultFileError as exc:
        return None, f"unreadable checkpoint ({exc.reason})"
    return Checkpoint(its, profiles, state, list(retried), wall), ""


def _is_str(ds) -> bool:
    import h5py

    return h5py.check_string_dtype(ds.dtype) is not None


def remove_checkpoint(path) -> None:
    """Remove the checkpoint (when the run is complete); a missing file is fine."""
    try:
        Path(path).unlink()
    except FileNotFoundError:
        pass
