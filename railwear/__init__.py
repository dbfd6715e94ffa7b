"""railwear — railway wheel-wear prediction on a specific line, and wheel-profile / suspension
optimisation (Exudyn multibody dynamics + FaStrip contact + USFD wear + Kriging surrogate).

Subpackages (each a top-level folder of the repository, mapped here by ``package-dir``):
``railwear.contact``, ``railwear.wear``, ``railwear.wagon_model``, ``railwear.surrogate``,
``railwear.cases``.
"""
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("railwear")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0+unknown"
