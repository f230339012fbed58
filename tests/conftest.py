"""Shared test helpers: paths, per-test ROS domains, process handling."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("GSO_SHARED", REPO.parent / "shared"))
REFERENCE = SHARED / "reference" / "sox"


@pytest.fixture
def reference_dir() -> Path:
    if not REFERENCE.is_dir():
        pytest.fail(f"reference traces not found at {REFERENCE} (set GSO_SHARED)")
    return REFERENCE
