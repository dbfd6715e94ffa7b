"""Shared test helpers: where the project's reference data live (../shared/reference).

Tests that need the shared reference data use the ``reference_dir`` fixture (or
``require_reference(...)``) and are skipped with a clear reason when the folder is absent, so a
user who cloned only this repository still runs every core physics test.
"""
from __future__ import annotations

from pathlib import Path

import pytest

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
