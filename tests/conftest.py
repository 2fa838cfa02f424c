"""Shared fixtures: the repository's paths and configuration."""

from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import settings

from mrcascade.config import load_config
from mrcascade.data import DamperData
from mrcascade.identification.bpnet import BPNetwork
from mrcascade.identification.features import FORWARD_INPUTS, forward_features
from mrcascade.identification.scaling import MinMaxScaler
from mrcascade.regeneration import copy_checkout

ROOT = Path(__file__).resolve().parents[1]
MEASURED = ROOT / "resources" / "mr-damper-measured"
SNAKEMAKE = Path(sys.executable).parent / "snakemake"

# Property tests (tests/test_properties.py) draw the same examples on every run of the same command
# and on every machine: a failure in CI is a failure on a developer's machine.  (Hypothesis also draws
# constants from the project's modules that are imported, so running other test files beside it
# changes part of the examples.)  No example database: no failure is replayed from an earlier run;
# no deadline: the machine is shared and timings vary.
settings.register_profile("ci", derandomize=True, database=None, deadline=None, max_examples=100,
                          print_blob=True)  # fmt: skip
settings.load_profile("ci")


@pytest.fixture(scope="session")
def default_config() -> dict:
    return load_config(ROOT / "config" / "config.yaml")


@pytest.fixture
def config(default_config) -> dict:
    """A deep copy of the default configuration that a test may modify."""
    return copy.deepcopy(default_config)


def _random_frame(n_tests=3, n=120, seed=0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    frames = []
    for k in range(n_tests):
        t = np.arange(n + 10 * k) * 1e-3
        frames.append(pd.DataFrame({
            "test_id": f"t{k}", "condition": "room", "kind": "sine", "time_s": t,
            "current_cmd_A": rng.uniform(0, 1) + 0 * t, "displacement_m": 0.05 * np.sin(3 * t + k),
            "velocity_m_s": 0.15 * np.cos(3 * t + k), "force_N": rng.normal(0, 500, len(t)),
        }))  # fmt: skip
    return DamperData.from_frames(frames).frame


def _random_net(frame: pd.DataFrame, q=4, seed=1) -> BPNetwork:
    rng = np.random.default_rng(seed)
    X = forward_features(frame)
    return BPNetwork(
        rng.normal(size=(q, 4)), rng.normal(size=q), 0.4 * rng.normal(size=q), 0.2,
        MinMaxScaler.fit(X), MinMaxScaler.fit(frame["force_N"].to_numpy()), FORWARD_INPUTS, "force_N",
    )  # fmt: skip


@pytest.fixture
def random_frame():
    """``random_frame(n_tests, n, seed)``: a long-format frame of short tests with random forces."""
    return _random_frame


@pytest.fixture
def random_net():
    """``random_net(frame, q, seed)``: a random forward network scaled to ``frame``."""
    return _random_net


@pytest.fixture(scope="session")
def replicated_copy(tmp_path_factory) -> Path:
    """The full default replication from an empty ``results/``, run once per session (about 5 minutes on two
    cores) in a copy of the checkout without its results, as ``python3 workflow/run.py replicate`` runs it.
    Tests that change files work on a :func:`clone_run` of it."""
    copy = copy_checkout(ROOT, tmp_path_factory.mktemp("replication") / "checkout")
    cmd = [str(SNAKEMAKE), "--snakefile", str(copy / "Snakefile"), "--directory", str(copy),
           "--profile", str(copy / "profiles" / "default")]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=2400)
    assert proc.returncode == 0, f"snakemake failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return copy
