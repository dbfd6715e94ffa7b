"""Shared test helpers: where the project's reference data live (../shared/reference), and the
fuzz suite's long profile.

Tests that need the shared reference data use the ``reference_dir`` fixture (or
``require_reference(...)``) and are skipped with a clear reason when the folder is absent, so a
user who cloned only this repository still runs every core physics test.

``pytest --fuzz-long`` (or ``RAILWEAR_FUZZ_LONG=1``) runs the fuzz suite (``test_fuzz.py``) with
1000 examples per format instead of its quick default; the examples run per format and their
outcomes are printed at the end.

The tests run with one BLAS thread (``OPENBLAS_NUM_THREADS`` and its siblings, unless set; and
threadpoolctl for libraries loaded before this file). ``make test`` runs one test process per
core, so BLAS threads only oversubscribe the cores: on a busy 2-core machine a Kriging test ran
13–15 s with one thread and 31–108 s with the default. The product itself keeps the default
(its adaptive rounds limit BLAS themselves, :func:`surrogate.adaptive.one_blas_thread`).
"""
from __future__ import annotations

import os
import signal
import threading
from pathlib import Path

import pytest

for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")          # this process's BLAS, and every process it starts

PROJECT_ROOT = Path(__file__).resolve().parents[1]
REFERENCE_DIR = PROJECT_ROOT.parent / "shared" / "reference"


def require_reference(*relative: str) -> Path:
    """Path to ``../shared/reference/<relative>``; skip the test if it is missing."""
    path = REFERENCE_DIR.joinpath(*relative)
    if not path.exists():
        pytest.skip(f"reference data not available: {path} (clone ../shared beside the project)")
    return path


@pytest.fixture
def reference_dir() -> Path:
    return require_reference()


def pytest_addoption(parser):
    parser.addoption("--fuzz-long", action="store_true", default=False,
                     help="fuzz suite: >= 1000 examples per input format (same as RAILWEAR_FUZZ_LONG=1)")


def pytest_configure(config):
    try:            # a BLAS loaded before this file read its thread count already
        from threadpoolctl import threadpool_limits

        if os.environ.get("OPENBLAS_NUM_THREADS") == "1":
            threadpool_limits(limits=1, user_api="blas")
    except ImportError:
        pass
    if config.getoption("--fuzz-long"):
        os.environ["RAILWEAR_FUZZ_LONG"] = "1"      # read by test_fuzz.py when it is imported


def pytest_terminal_summary(terminalreporter):
    import sys

    fuzz = sys.modules.get("test_fuzz")
    stats = getattr(fuzz, "STATS", None)
    if not stats:
        return
    terminalreporter.write_sep("-", f"fuzz examples per format ({'long' if fuzz.LONG else 'default'} profile)")
    for fmt, counts in stats.items():
        outcomes = ", ".join(f"{k} {v}" for k, v in counts.most_common())
        terminalreporter.write_line(f"{fmt:8s} {sum(counts.values()):6d} examples: {outcomes}")


@pytest.fixture(autouse=True)
def sigint_raises_keyboard_interrupt():
    """Ctrl-C as Python has it by default, in every test and the processes it starts.

    pytest-xdist's workers (``make test``) ignore SIGINT, and an ignored signal stays ignored in
    the processes they start: the tests of Ctrl-C (in this process, or sent to a ``railwear``
    subprocess) would find no KeyboardInterrupt. A handler set here is reset to the default in a
    child, whose Python then installs its own."""
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        yield
        return
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
