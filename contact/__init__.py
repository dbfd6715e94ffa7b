"""contact: wheel/rail profiles, contact geometry, EN 15302 conicity, Hertz, Kalker, FASTSIM,
FaStrip and the creep-force law used by the dynamics. SI units (m, N, Pa, rad) throughout."""
from contact.errors import ContactError, ProfileError

__all__ = ["ContactError", "ProfileError"]

# --- contact mechanics (Hertz, Kalker, FASTSIM/FaStrip, creep law) ---
from contact.creep_law import creep_forces, creep_forces_nb, creep_table  # noqa: E402
from contact.hertz import HertzResult, hertz_patch, hertz_patch_array, hertz_patch_nb  # noqa: E402
from contact.kalker import kalker_coefficients, kalker_coefficients_nb  # noqa: E402
from contact.tangential import (BOUND_ELLIPTIC, BOUND_PARABOLIC, METHOD_FASTRIP,  # noqa: E402
                                METHOD_FASTSIM, patch_cells_nb, solve_patch, solve_patches)

__all__ += ["hertz_patch", "hertz_patch_nb", "hertz_patch_array", "HertzResult",
            "kalker_coefficients", "kalker_coefficients_nb", "solve_patch", "solve_patches",
            "patch_cells_nb", "METHOD_FASTSIM", "METHOD_FASTRIP", "BOUND_ELLIPTIC",
            "BOUND_PARABOLIC", "creep_forces", "creep_forces_nb", "creep_table"]
# --- end contact mechanics ---
