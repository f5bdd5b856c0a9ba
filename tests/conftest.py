"""Shared test set-up: hypothesis without deadlines (the first call of a numba kernel compiles
it), and the third-party robot models found beside the checkout."""

from pathlib import Path

import pytest
from hypothesis import settings

settings.register_profile("propgc", deadline=None)
settings.load_profile("propgc")

SHARED_ROBOTS = Path(__file__).resolve().parents[1].parent / "shared" / "robots"


def require_jvrc1() -> None:
    """Skip the calling test when ../shared/robots/jvrc1 (test data, not ours) is absent."""
    if not (SHARED_ROBOTS / "jvrc1" / "xml" / "jvrc1.xml").is_file():
        pytest.skip("JVRC-1 test model not found at ../shared/robots/jvrc1")


def require_booster_t1() -> None:
    """Skip the calling test when ../shared/robots/booster_t1 (test data, not ours) is absent."""
    if not (SHARED_ROBOTS / "booster_t1" / "scene.xml").is_file():
        pytest.skip("Booster T1 test model not found at ../shared/robots/booster_t1")
