"""railwear: wagon_model package — Sgnss/Y25 parameters, suspension force laws, track and
irregularities (pure physics), and later the Exudyn model.

Sub-modules: :mod:`~wagon_model.errors`, :mod:`~wagon_model.parameters`,
:mod:`~wagon_model.suspension` (numba force laws ``*_nb`` + validated wrappers),
:mod:`~wagon_model.track`, :mod:`~wagon_model.irregularities`.
"""
from railwear.contact import _numba_cache

_numba_cache.configure()   # before any kernel module imports numba
from .errors import DerailmentError, ParameterError, SimulationError, TrackError, WagonModelError
from .parameters import (CentrePivot, DiscreteTrack, LoadState, PrimarySuspension, RigidBody,
                         SgnssWagon, SideBearer)
from .track import Track, TrackState, arc, clothoid, straight
from .irregularities import TrackIrregularities, erri_psd, synthesize, sigma_check

__all__ = [
    "WagonModelError", "ParameterError", "TrackError", "SimulationError", "DerailmentError",
    "LoadState", "RigidBody", "PrimarySuspension", "SideBearer", "CentrePivot", "DiscreteTrack",
    "SgnssWagon", "Track", "TrackState", "straight", "arc", "clothoid",
    "TrackIrregularities", "erri_psd", "synthesize", "sigma_check",
]
