"""contact: wheel/rail profiles, contact geometry, EN 15302 conicity, Hertz, Kalker, FASTSIM,
FaStrip and the creep-force law used by the dynamics. SI units (m, N, Pa, rad) throughout."""
from railwear.contact import _numba_cache

_numba_cache.configure()   # before any kernel module imports numba
from railwear.contact.errors import ContactError, ProfileError
from railwear.contact.conicity import equivalent_conicity, tolerance_band
from railwear.contact.geometry import ContactTable, WheelsetTrack, gauge_widening
from railwear.contact.profile_io import load_profile, read_csv, read_simpack, write_csv, write_simpack
from railwear.contact.profiles import (RailProfile, WheelProfile, rail_60e1, rail_by_name, s1002, s1002_scaled,
                              wheel_by_name)

__all__ = ["ContactError", "ProfileError", "WheelProfile", "RailProfile", "s1002", "s1002_scaled",
           "wheel_by_name", "rail_60e1", "rail_by_name", "load_profile", "read_simpack", "write_simpack",
           "read_csv", "write_csv", "WheelsetTrack", "ContactTable", "gauge_widening",
           "equivalent_conicity", "tolerance_band"]

# --- contact mechanics (Hertz, Kalker, FASTSIM/FaStrip, creep law) ---
from railwear.contact.creep_law import creep_forces, creep_forces_nb, creep_table  # noqa: E402
from railwear.contact.hertz import HertzResult, hertz_patch, hertz_patch_array, hertz_patch_nb  # noqa: E402
from railwear.contact.kalker import kalker_coefficients, kalker_coefficients_nb  # noqa: E402
from railwear.contact.tangential import (BOUND_ELLIPTIC, BOUND_PARABOLIC, METHOD_FASTRIP,  # noqa: E402
                                METHOD_FASTSIM, patch_cells_nb, solve_patch, solve_patches)

__all__ += ["hertz_patch", "hertz_patch_nb", "hertz_patch_array", "HertzResult",
            "kalker_coefficients", "kalker_coefficients_nb", "solve_patch", "solve_patches",
            "patch_cells_nb", "METHOD_FASTSIM", "METHOD_FASTRIP", "BOUND_ELLIPTIC",
            "BOUND_PARABOLIC", "creep_forces", "creep_forces_nb", "creep_table"]
# --- end contact mechanics ---
