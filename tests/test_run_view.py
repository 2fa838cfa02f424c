"""``python3 workflow/run.py view``: open a recording, or say why not; run.py imports the standard library only."""

from __future__ import annotations

import ast
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from rerun.chunk import RrdReader

from mrcascade.recording import write_recording

from .conftest import ROOT

RUN_PY = ROOT / "workflow" / "run.py"


@pytest.fixture
def run_py(tmp_path, monkeypatch):
    """workflow/run.py as a module whose repository is `tmp_path` (with a results/recordings folder), whose
    environment is this interpreter's and whose subprocesses are recorded (the viewer is never started)."""
    spec = importlib.util.spec_from_file_location("run_py_under_test", RUN_PY)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    (tmp_path / "results" / "recordings").mkdir(parents=True)
    monkeypatch.setattr(module, "ROOT", tmp_path)
    monkeypatch.setattr(module, "BIN", Path(sys.executable).parent)
    monkeypatch.setattr(module, "PYTHON", Path(sys.executable))
    monkeypatch.setattr(module, "ensure_environment", lambda: None)
    monkeypatch.setattr(module, "VIEW_DIR", tmp_path / "views")
    module.calls = []
    real_run = subprocess.run

    def fake_run(cmd, *args, **kwargs):
        module.calls.append(list(cmd))
        if Path(cmd[0]).name.startswith("rerun"):
            return subprocess.CompletedProcess(cmd, 0)
        return real_run(cmd, *args, **kwargs)  # the blueprint file is really written

    monkeypatch.setattr(module.subprocess, "run", fake_run)
    return module


def write_runs(path: Path) -> Path:
    t = np.arange(100) * 0.01
    frame = pd.concat([pd.DataFrame({"test_id": f"{s}/{c}", "time_s": t, "force_N": np.sin(t) * (k + 1)})
                       for s in ("fig11", "fig12") for k, c in enumerate(("cascade", "olc_im"))])  # fmt: skip
    return write_recording(frame, path, application_id="mrcascade-runs", units={"force_N": "N"},
                           views={"Force": ["force_N"]})  # fmt: skip


def test_run_py_imports_only_the_standard_library():
    tree = ast.parse(RUN_PY.read_text())
    names = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level == 0}
    assert names - {"__future__"} <= set(sys.stdlib_module_names), names - set(sys.stdlib_module_names)


def test_an_unknown_name_lists_the_recordings(run_py, capsys):
    assert run_py.main(["view", "seat"]) == 2
    err = capsys.readouterr().err
    assert "no recording called 'seat'" in err
    assert all(name in err for name in run_py.RECORDINGS) and "(not built yet)" in err
    assert run_py.main(["view"]) == 2 and "which recording?" in capsys.readouterr().err
    assert run_py.calls == []


def test_a_missing_file_names_the_target_that_builds_it(run_py, capsys):
    assert run_py.main(["view", "seat_experiments"]) == 1
    err = capsys.readouterr().err
    assert "results/recordings/seat_experiments.rrd is not built yet" in err
    assert "python3 workflow/run.py replicate results/recordings/seat_experiments.rrd" in err
    assert run_py.calls == []


def test_without_a_display_the_command_is_printed(run_py, monkeypatch, capsys):
    path = write_runs(run_py.ROOT / "results" / "recordings" / "simulation_section4.rrd")
    monkeypatch.setattr(run_py, "has_display", lambda: False)
    assert run_py.main(["view", "simulation_section4"]) == 0
    out = capsys.readouterr().out
    assert "no display" in out and str(path) in out and f"rerun {path}" in out
    assert run_py.calls == []


def test_has_display():
    spec = importlib.util.spec_from_file_location("run_py_display", RUN_PY)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert not module.has_display({}, "linux")
    assert module.has_display({"DISPLAY": ":0"}, "linux") and module.has_display({"WAYLAND_DISPLAY": "w"}, "linux")
    assert module.has_display({}, "darwin") and module.has_display({}, "win32")


def test_with_a_display_the_viewer_opens_the_file(run_py, monkeypatch):
    path = write_runs(run_py.ROOT / "results" / "recordings" / "simulation_section4.rrd")
    monkeypatch.setattr(run_py, "has_display", lambda: True)
    assert run_py.main(["view", "simulation_section4"]) == 0
    assert run_py.calls == [[str(run_py.BIN / "rerun"), str(path)]]


def test_a_scenario_opens_through_a_blueprint_file(run_py, monkeypatch, capfd):
    path = write_runs(run_py.ROOT / "results" / "recordings" / "runs.rrd")
    monkeypatch.setattr(run_py, "has_display", lambda: True)
    assert run_py.main(["view", "runs", "--scenario", "fig12"]) == 0
    viewer = run_py.calls[-1]
    assert viewer == [str(run_py.BIN / "rerun"), str(path), str(run_py.VIEW_DIR / "runs.fig12.rbl")]
    (store,) = RrdReader(viewer[2]).blueprints()
    assert store.application_id == "mrcascade-runs"
    assert run_py.main(["view", "runs", "--scenario", "fig13"]) == 1
    assert "no scenario 'fig13'; the scenarios are: fig11, fig12" in capfd.readouterr().err


def test_the_list_of_recordings_is_the_workflows(run_py, tmp_path):
    """Every recording the default DAG writes, and nothing else (a dry run of the whole DAG)."""
    work = tmp_path / "work"
    work.mkdir()
    for name in ("config", "resources", "matplotlibrc", "ERRATA.md"):
        (work / name).symlink_to(ROOT / name)
    proc = subprocess.run([str(Path(sys.executable).parent / "snakemake"), "--snakefile", str(ROOT / "Snakefile"),
                           "--directory", str(work), "-n", "--forceall"], capture_output=True, text=True,
                          timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    written = set(re.findall(r"results/recordings/([\w.-]+)\.rrd", proc.stdout))
    assert written == set(run_py.RECORDINGS)
