"""contact: wheel/rail profiles, contact geometry, EN 15302 conicity, Hertz, Kalker, FASTSIM,
FaStrip and the creep-force law used by the dynamics. SI units (m, N, Pa, rad) throughout."""
from contact.errors import ContactError, ProfileError

__all__ = ["ContactError", "ProfileError"]
