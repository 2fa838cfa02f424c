"""Shared fixtures: the repository's paths and configuration."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from mrcascade.config import load_config

ROOT = Path(__file__).resolve().parents[1]
MEASURED = ROOT / "resources" / "mr-damper-measured"


@pytest.fixture(scope="session")
def default_config() -> dict:
    return load_config(ROOT / "config" / "config.yaml")


@pytest.fixture
def config(default_config) -> dict:
    """A deep copy of the default configuration that a test may modify."""
    return copy.deepcopy(default_config)
