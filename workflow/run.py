"""Set up the pinned environment, then run the replication or the tests.

    python3 workflow/run.py replicate [snakemake arguments]
    python3 workflow/run.py test [pytest arguments]

Needs only Python 3.11+ (standard library).  The first call creates ``.venv/``
beside the repository's ``Snakefile`` and installs ``envs/requirements.txt``
and this package into it; later calls reuse it until the pinned files change.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
PYTHON = BIN / ("python.exe" if os.name == "nt" else "python")
STAMP = VENV / ".mrcascade-env.sha256"
PINNED = [ROOT / "envs" / "requirements.txt", ROOT / "pyproject.toml"]


def fingerprint() -> str:
    h = hashlib.sha256()
    for p in PINNED:
        h.update(p.read_bytes())
    return h.hexdigest()


def ensure_environment() -> None:
    """Create or update ``.venv`` so that it matches the pinned files."""
    if sys.version_info < (3, 11):  # noqa: UP036 (this file may be started by an older python3)
        sys.exit(f"Python 3.11 or newer is needed, this is {sys.version.split()[0]}")
    want = fingerprint()
    if PYTHON.exists() and STAMP.exists() and STAMP.read_text().strip() == want:
        return
    print(f"[run.py] setting up {VENV} from envs/requirements.txt", flush=True)
    if not PYTHON.exists():
        venv.EnvBuilder(with_pip=True).create(VENV)
    pip = [str(PYTHON), "-m", "pip", "--disable-pip-version-check"]
    subprocess.run([*pip, "install", "-r", str(ROOT / "envs" / "requirements.txt")], check=True)
    subprocess.run([*pip, "install", "--no-deps", "--no-build-isolation", "-e", str(ROOT)], check=True)
    STAMP.write_text(want + "\n")


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in {"replicate", "test"}:
        print(__doc__)
        return 2
    ensure_environment()
    os.chdir(ROOT)
    if argv[0] == "replicate":
        cmd = [str(BIN / "snakemake"), *argv[1:]]
    else:
        cmd = [str(PYTHON), "-m", "pytest", *argv[1:]]
    print("[run.py] " + " ".join(cmd), flush=True)
    return subprocess.run(cmd).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
