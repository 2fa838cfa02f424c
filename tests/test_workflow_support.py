"""Helpers of the workflow scripts: a failing script leaves its traceback in its log."""

from __future__ import annotations

import subprocess
import sys


def test_an_uncaught_error_is_written_to_the_log(tmp_path):
    log = tmp_path / "logs" / "job.log"
    code = (
        f"from mrcascade.workflow_support import log_to; log_to({str(log)!r}); raise ValueError('column x is broken')"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode != 0
    text = log.read_text()
    assert "uncaught ValueError: column x is broken" in text
    assert "Traceback" in text
    assert "column x is broken" in proc.stderr  # still reported on stderr
