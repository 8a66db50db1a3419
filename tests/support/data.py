"""The shared recordings with truth (../shared/data, or $IMUSCOPE_SHARED_DATA): the one lookup.

Tests take it as the ``shared_data`` fixture (tests/conftest.py); module-level tables and helpers
that cannot take a fixture call these functions.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def shared_data() -> Path:
    """The shared data folder: $IMUSCOPE_SHARED_DATA, else ../shared/data beside the repository."""
    env = os.environ.get("IMUSCOPE_SHARED_DATA")
    return Path(env) if env else REPO.parent / "shared" / "data"


def need(*parts: str) -> Path:
    """The shared data file at ``parts`` (``need("broad", "02_x.mat")`` or ``need("broad/02_x.mat")``);
    the test skips, saying where it looked, when it is not there."""
    path = shared_data().joinpath(*parts)
    if not path.exists():
        pytest.skip(f"shared data file {path} not found (set IMUSCOPE_SHARED_DATA)")
    return path
