"""railwear: wear package.

USFD / Archard wear laws (:mod:`wear.laws`), patch -> wear depth across the profile
(:mod:`wear.depth`), batched accumulation over recorded contact samples (:mod:`wear.samples`,
:mod:`wear.accumulate`), smoothing, step control and the worn profile (:mod:`wear.update`),
EN 15313 flange measures (:mod:`wear.flange`) and reports/figures (:mod:`wear.report`).
SI units inside; the USFD law in its own units (N/mm², µg/(m·mm²)) at its boundary.
"""
from railwear.contact import _numba_cache

_numba_cache.configure()   # before any kernel module imports numba
from railwear.wear.errors import WearError
from railwear.wear.laws import (ArchardParams, UsfdParams, archard_coefficient, archard_wear,
                       usfd_wear_rate, wear_index_N_per_mm2)
from railwear.wear.depth import (NOMINAL_RADIUS, RHO_STEEL, ProfileGrid, WearModel, cell_mass_rate,
                        cell_wear_depth, circumferential_depth, map_strips_to_profile,
                        patch_profile_depth, strip_wear_depth, wear_area)
from railwear.wear.samples import WHEEL_NAMES, ContactSamples, synthetic_samples, wheel_sides
from railwear.wear.accumulate import WearResult, WearSettings, accumulate_wear
from railwear.wear.update import (DEFAULT_DELTA_D, ProfileUpdate, StepScale, scale_to_step, smooth_depth,
                         smoothing_window, update_profiles, worn_profile)
from railwear.wear.flange import FlangeLimits, FlangeMeasures, check_limits, flange_measures

__all__ = [
    "WearError", "UsfdParams", "ArchardParams", "usfd_wear_rate", "wear_index_N_per_mm2",
    "archard_coefficient", "archard_wear", "RHO_STEEL", "NOMINAL_RADIUS", "ProfileGrid",
    "WearModel", "cell_wear_depth", "strip_wear_depth", "cell_mass_rate", "circumferential_depth",
    "map_strips_to_profile", "patch_profile_depth", "wear_area", "WHEEL_NAMES", "ContactSamples",
    "synthetic_samples", "wheel_sides", "WearResult", "WearSettings", "accumulate_wear",
    "DEFAULT_DELTA_D", "ProfileUpdate", "StepScale", "scale_to_step", "smooth_depth",
    "smoothing_window", "update_profiles", "worn_profile", "FlangeLimits", "FlangeMeasures",
    "check_limits", "flange_measures",
]
