"""Set up the pinned environment, then run the replication or the tests, or open a recording.

    python3 workflow/run.py replicate [snakemake arguments]
    python3 workflow/run.py test [pytest arguments]
    python3 workflow/run.py view [NAME] [--scenario SCENARIO]

Needs only Python 3.11+ (standard library).  The first call creates ``.venv/``
beside the repository's ``Snakefile`` and installs ``envs/requirements.txt``
and this package into it; later calls reuse it until the pinned files change.

``view NAME`` opens ``results/recordings/NAME.rrd`` in the rerun viewer of
``.venv`` (without a display it prints the command instead); ``--scenario``
opens the tab of that scenario (e.g. ``room/random`` of ``seat_experiments``)
through a blueprint file written beside the system's temporary files.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import shlex
import subprocess
import sys
import tempfile
import venv
from collections.abc import Mapping
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
PYTHON = BIN / ("python.exe" if os.name == "nt" else "python")
STAMP = VENV / ".mrcascade-env.sha256"
PINNED = [ROOT / "envs" / "requirements.txt", ROOT / "pyproject.toml"]
RECORDINGS_DIR = Path("results") / "recordings"
VIEW_DIR = Path(tempfile.gettempdir()) / "mrcascade-view"  # blueprint files of `view --scenario`

# The recordings the workflow writes (results/recordings/NAME.rrd) and what each one shows.
RECORDINGS = {
    "room": "the generated data set at room temperature, one tab per test",
    "hot": "the generated data set at high temperature, one tab per test",
    "heating": "the heating run",
    "identification_forward": "the forward network against the data, one tab per test",
    "identification_ablation": "the static map alone against the data, one tab per test",
    "identification_hammerstein": "the Hammerstein model against the data, one tab per test",
    "identification_inverse": "the inverse network tracking the test data, one tab per test",
    "simulation_section4": "Table 2 / Figs. 11-12, one tab per reference",
    "simulation_five_frequency": "the five-frequency study, one tab per frequency",
    "seat_experiments": "the seat experiments (Section 5), one tab per temperature and road",
}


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


def has_display(environ: Mapping[str, str] = os.environ, platform: str = sys.platform) -> bool:
    """Whether a window can open: on Linux and the BSDs an X11 or Wayland display is set; elsewhere, yes."""
    if platform.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        return bool(environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"))
    return True


def available_recordings() -> list[str]:
    """The workflow's recordings and any other ``.rrd`` file of ``results/recordings``."""
    present = {p.stem for p in (ROOT / RECORDINGS_DIR).glob("*.rrd")}
    return [*RECORDINGS, *sorted(present - set(RECORDINGS))]


def _listing() -> str:
    folder = ROOT / RECORDINGS_DIR
    lines = []
    for name in available_recordings():
        state = "" if (folder / f"{name}.rrd").exists() else "  (not built yet)"
        lines.append(f"  {name:28s} {RECORDINGS.get(name, '')}{state}")
    return "\n".join(lines)


def view(args: list[str]) -> int:
    """``view NAME [--scenario SCENARIO]``: open a recording, or print how to (no display)."""
    parser = argparse.ArgumentParser(prog="run.py view", description="Open a recording in the rerun viewer.")
    parser.add_argument("name", nargs="?", help="recording name, e.g. seat_experiments")
    parser.add_argument("--scenario", help="open the tab of this scenario, e.g. room/random")
    opts = parser.parse_args(args)
    if opts.name is None or opts.name not in available_recordings():
        problem = "which recording?" if opts.name is None else f"no recording called {opts.name!r}."
        print(f"[run.py] {problem} The recordings (results/recordings/NAME.rrd):\n{_listing()}", file=sys.stderr)
        return 2
    rel = RECORDINGS_DIR / f"{opts.name}.rrd"
    path = ROOT / rel
    if not path.exists():
        print(f"[run.py] {rel} is not built yet; the Snakemake target {rel} builds it:\n"
              f"  python3 workflow/run.py replicate {rel}", file=sys.stderr)  # fmt: skip
        return 1
    ensure_environment()
    cmd = [str(BIN / ("rerun.exe" if os.name == "nt" else "rerun")), str(path)]
    if opts.scenario is not None:
        slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", opts.scenario)
        blueprint = VIEW_DIR / f"{opts.name}.{slug}.rbl"
        made = subprocess.run([str(PYTHON), "-m", "mrcascade.recording_blueprint", str(path), opts.scenario,
                               str(blueprint)], stdout=subprocess.DEVNULL)  # fmt: skip
        if made.returncode != 0:
            return made.returncode
        cmd.append(str(blueprint))
    if not has_display():
        print(f"[run.py] no display (neither DISPLAY nor WAYLAND_DISPLAY is set); the recording is {path}\n"
              f"open it where a display is with:\n  {shlex.join(cmd)}")  # fmt: skip
        return 0
    print("[run.py] " + shlex.join(cmd), flush=True)
    return subprocess.run(cmd).returncode


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in {"replicate", "test", "view"}:
        print(__doc__)
        return 2
    if argv[0] == "view":
        return view(argv[1:])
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
