"""Shared test fixtures: where the real data lives (../shared/data beside the checkout)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

try:  # CI runs property tests on a fixed set of examples; local runs explore new ones
    from hypothesis import settings as _hyp_settings

    _hyp_settings.register_profile("ci", derandomize=True, print_blob=True)
    if os.environ.get("CI") == "true":
        _hyp_settings.load_profile("ci")
except ImportError:  # pragma: no cover - hypothesis is a test dependency
    pass

ROOT = Path(__file__).resolve().parents[1]


def shared_data_dir() -> Path | None:
    """``$SKETCHWB_SHARED_DATA`` or ``../shared/data`` beside the checkout, if present."""
    env = os.environ.get("SKETCHWB_SHARED_DATA")
    cands = [Path(env)] if env else []
    cands.append(ROOT.parent / "shared" / "data")
    for c in cands:
        if c.is_dir():
            return c
    return None


@pytest.fixture
def shared_data() -> Path:
    d = shared_data_dir()
    if d is None:
        pytest.skip("real data not found: ../shared/data is absent (set SKETCHWB_SHARED_DATA to its folder)")
    return d
