"""railwear — railway wheel-wear prediction on a specific line, and wheel-profile / suspension
optimisation (Exudyn multibody dynamics + FaStrip contact + USFD wear + Kriging surrogate).

Subpackages (each a top-level folder of the repository, mapped here by ``package-dir``):
``railwear.contact``, ``railwear.wear``, ``railwear.wagon_model``, ``railwear.surrogate``,
``railwear.cases``. Read a run's result file with :func:`railwear.open_result`
(:mod:`railwear.result`); the HDF5 convention of all result files is :mod:`railwear.hdf5`.
"""
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("railwear")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0+unknown"

__all__ = ["open_result", "__version__"]


def __getattr__(name):
    # lazy: ``import railwear`` (and so ``railwear --help``) does not load h5py/numpy
    if name == "open_result":
        from railwear.result import open_result

        return open_result
    raise AttributeError(f"module 'railwear' has no attribute {name!r}")
