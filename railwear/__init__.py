"""railwear — railway wheel-wear prediction on a specific line, and wheel-profile / suspension
optimisation (Exudyn multibody dynamics + FaStrip contact + USFD wear + Kriging surrogate).

Subpackages (each a top-level folder of the repository, mapped here by ``package-dir``):
``railwear.contact``, ``railwear.wear``, ``railwear.wagon_model``, ``railwear.surrogate``,
``railwear.cases``. Read a run's result file with :func:`railwear.open_result`
(:mod:`railwear.result`); the HDF5 convention of all result files is :mod:`railwear.hdf5`.
"""

__all__ = ["open_result", "__version__"]


def __getattr__(name):
    """Lazy attributes: ``open_result`` (imports h5py/numpy on first use) and ``__version__``
    (read from the installed metadata on first use: importing importlib.metadata costs ~0.1 s,
    which ``railwear --help`` should not pay)."""
    if name == "open_result":
        from railwear.result import open_result

        return open_result
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            v = version("railwear")
        except PackageNotFoundError:  # pragma: no cover - a source tree without install
            v = "0+unknown"
        globals()["__version__"] = v
        return v
    raise AttributeError(f"module 'railwear' has no attribute {name!r}")
