"""The compiled-code cache is keyed by the package's source: an edit to a called function is compiled."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

from mrcascade._numba_cache import source_hash


def test_the_hash_covers_every_source_file_and_its_path(tmp_path):
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    first = source_hash(tmp_path)
    assert source_hash(tmp_path) == first
    (tmp_path / "sub" / "b.py").write_text("y = 3\n")
    assert source_hash(tmp_path) != first
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    assert source_hash(tmp_path) == first
    (tmp_path / "sub" / "b.py").rename(tmp_path / "b.py")
    assert source_hash(tmp_path) != first


def test_an_edit_to_a_called_function_reaches_the_cached_caller(tmp_path):
    """numba alone would keep running the cached caller with the old callee; keyed by the source it does not."""
    pkg = tmp_path / "toy"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(
        textwrap.dedent("""
        from pathlib import Path
        from mrcascade._numba_cache import use_source_keyed_cache
        use_source_keyed_cache(Path(__file__).parent)
    """)
    )
    (pkg / "dep.py").write_text("from numba import njit\n@njit(cache=True)\ndef f(x):\n    return x + 1.0\n")
    (pkg / "top.py").write_text("from numba import njit\nfrom .dep import f\n@njit(cache=True)\ndef g(x):\n"
                                "    return 2.0 * f(x)\n")  # fmt: skip
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "MRCASCADE_NUMBA_CACHE")}
    env.update(XDG_CACHE_HOME=str(tmp_path / "cache"), PYTHONPATH=f"{tmp_path}{os.pathsep}{env.get('PYTHONPATH', '')}")

    def run():
        code = "import toy.top as t; print(t.g(1.0), t.g.stats.cache_hits.total())"
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        value, hits = out.stdout.split()
        return float(value), int(hits)

    assert run() == (4.0, 0)  # compiled
    assert run() == (4.0, 1)  # from the cache
    (pkg / "dep.py").write_text("from numba import njit\n@njit(cache=True)\ndef f(x):\n    return x + 10.0\n")
    assert run() == (22.0, 0)  # the edit is compiled, not the stale caller
