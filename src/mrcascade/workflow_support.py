"""Small helpers shared by the workflow's rule files and scripts (no science here)."""

from __future__ import annotations

import atexit
import contextlib
import logging
import os
import resource
import sys
import time
from pathlib import Path

import numba
import numpy as np

from .config import ConfigError, read_config_file, validate_config
from .data import DataError, decimation_factor, measured_files, read_measured_file


def check_measured_dir(
    directory: str | os.PathLike, pattern: str, sample_time_s: float | None = None, key: str = "measured.*_dir"
) -> list[str]:
    """Validate every measured file of ``directory`` matching ``pattern``; return their paths.

    With ``sample_time_s`` [s] (``identification.measured.sample_time_s``) each file's sample time
    must also divide it, as the measured-damper networks keep every n-th sample.  ``key`` is the
    config key of the folder, named in the messages.

    Raises
    ------
    DataError
        If the folder is missing, the pattern leaves it or matches nothing, a matched file is a link
        out of the folder or to nothing (:func:`mrcascade.data.measured_files`), or a file is
        malformed (the message names the file).
    """
    files = measured_files(directory, pattern, folder_key=key, pattern_key="measured.pattern")
    for f in files:
        data = read_measured_file(f)
        if sample_time_s is not None:
            dt = float(np.median(np.diff(data.frame["time_s"].to_numpy())))
            if decimation_factor(dt, sample_time_s) is None:
                raise DataError(f"{f}: column 1 'time [s]' steps by {dt:g} s, which does not divide "
                                f"identification.measured.sample_time_s = {sample_time_s:g} s")  # fmt: skip
    return [str(f) for f in files]


def check_config_file(path: str | os.PathLike) -> None:
    """Stop the workflow, naming the file and the line, when the config file at ``path`` is not valid
    YAML or is empty.  The Snakefile calls it before its ``configfile:`` directive, as Snakemake's own
    message for such a file names neither.  A missing file is left to Snakemake (it may be replaced by
    ``--configfile``)."""
    if Path(path).exists():
        with stop_on_input_error():
            read_config_file(path)


def check_inputs(config: dict, schema_path: str | os.PathLike) -> tuple[list[str], list[str]]:
    """What the workflow checks while it loads, before any job: the configuration (schema and
    cross-field rules) and both measured-data folders.  Returns the calibration and validation files.

    Raises
    ------
    snakemake.exceptions.WorkflowError
        ``invalid input, nothing was run: `` and the :class:`ConfigError` or :class:`DataError`.
    """
    with stop_on_input_error():
        validate_config(config, schema_path)
        measured, dt = config["measured"], config["identification"]["measured"]["sample_time_s"]
        return tuple(
            check_measured_dir(measured[key], measured["pattern"], dt, key=f"measured.{key}")
            for key in ("calibration_dir", "validation_dir")
        )


@contextlib.contextmanager
def stop_on_input_error():
    """Turn a configuration or data error into a workflow error: one clear message, no traceback."""
    try:
        yield
    except (ConfigError, DataError) as exc:
        from snakemake.exceptions import WorkflowError

        raise WorkflowError(f"invalid input, nothing was run: {exc}") from None


def log_to(path: str | os.PathLike) -> logging.Logger:
    """Send log records (and warnings) of a workflow script to ``path``; return the package logger."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    logging.basicConfig(
        filename=str(path), filemode="w", level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        force=True,
    )  # fmt: skip
    logging.captureWarnings(True)
    log = logging.getLogger("mrcascade")
    log.info("python %s", sys.version.split()[0])
    previous_hook = sys.excepthook

    def log_uncaught(exc_type, exc, tb):
        # the job's stderr is not kept by Snakemake: write the error where its log message points
        log.critical("uncaught %s: %s", exc_type.__name__, exc, exc_info=(exc_type, exc, tb))
        previous_hook(exc_type, exc, tb)

    sys.excepthook = log_uncaught
    atexit.register(log_resources, log)
    return log


RESOURCES_LINE = "resources: wall_s={wall:.2f} cpu_s={cpu:.2f} max_rss_mb={rss:.1f}"


def process_seconds() -> float | None:
    """Wall seconds since this process started (Linux: from /proc), or None where that is not known."""
    try:
        start_ticks = int(Path("/proc/self/stat").read_text().rpartition(")")[2].split()[19])
        uptime_s = float(Path("/proc/uptime").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None
    return uptime_s - start_ticks / os.sysconf("SC_CLK_TCK")


_IMPORTED = time.monotonic()


def log_resources(log: logging.Logger) -> None:
    """Log what the job used: its wall time since the process started, the CPU time of the process and its
    children, and the peak resident memory of the largest of them (``benchmarks/rule_resources.py`` reads
    the line from every job's log)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime
    rss_mb = max(own.ru_maxrss, children.ru_maxrss) / 1024  # kB on Linux
    wall = process_seconds()
    log.info(RESOURCES_LINE.format(wall=time.monotonic() - _IMPORTED if wall is None else wall, cpu=cpu, rss=rss_mb))


def run_rule(snakemake, entry) -> None:
    """A rule script's whole body: log to the rule's log file, then call the stage entry point ``entry`` with
    the rule's named ``input``, ``output`` and ``params``."""
    log_to(snakemake.log[0])
    numba.set_num_threads(max(1, min(int(snakemake.threads), numba.config.NUMBA_NUM_THREADS)))  # the rule's share
    entry(snakemake.input, snakemake.output, snakemake.params)
