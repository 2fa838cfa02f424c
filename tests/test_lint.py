"""Lint as part of the test command: ruff (rules and formatting, pyproject.toml) and ``snakemake --lint``.

Each fails on any finding and prints the findings.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import ROOT

BIN = Path(sys.executable).parent


def _run(*cmd: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=240)


@pytest.mark.parametrize("args", [("check", "."), ("format", "--check", ".")], ids=["ruff-check", "ruff-format"])
def test_ruff_finds_nothing(args):
    proc = _run(str(BIN / "ruff"), *args)
    assert proc.returncode == 0, f"ruff {' '.join(args)}:\n{proc.stdout}\n{proc.stderr}"


def test_snakemake_lint_finds_nothing(tmp_path):
    for name in ("config", "resources", "matplotlibrc", "ERRATA.md"):
        (tmp_path / name).symlink_to(ROOT / name)
    proc = _run(str(BIN / "snakemake"), "--snakefile", str(ROOT / "Snakefile"), "--directory", str(tmp_path), "--lint",
                cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 0, f"snakemake --lint:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    assert "Congratulations" in proc.stdout + proc.stderr
