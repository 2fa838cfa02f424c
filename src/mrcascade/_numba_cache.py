"""Compiled-code cache keyed by the package's source, so that an edit anywhere in it recompiles.

numba's own cache checks only the file of each compiled function, not the files of the functions it
calls: after an edit to a called function (or to a registered controller) the cached caller would run
the old code.  Every numba cache of this package therefore lives in a folder named by a hash of all its
Python sources (``$XDG_CACHE_HOME/mrcascade/numba/<hash>``); a user-set ``NUMBA_CACHE_DIR`` is kept.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path


def source_hash(root: Path) -> str:
    """SHA-256 (16 hex digits) of every ``.py`` file under ``root``, with its relative path."""
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def use_source_keyed_cache(root: Path | None = None) -> str | None:
    """Point numba's cache at the folder of the source under ``root`` (this package by default); returns the
    folder (None when the user chose one)."""
    if os.environ.get("NUMBA_CACHE_DIR") and os.environ.get("MRCASCADE_NUMBA_CACHE") != os.environ["NUMBA_CACHE_DIR"]:
        return None  # the user's own choice
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "mrcascade" / "numba"
    folder = str(base / source_hash(root or Path(__file__).resolve().parent))
    os.environ["NUMBA_CACHE_DIR"] = os.environ["MRCASCADE_NUMBA_CACHE"] = folder  # inherited by child processes
    if "numba" in sys.modules:  # imported already: its config has read the environment
        sys.modules["numba"].config.CACHE_DIR = folder
    return folder
