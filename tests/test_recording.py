"""Tests for mrcascade.recording (Rerun .rrd export and read-back) and the blueprint embedded in it."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import uuid
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from mrcascade.recording import read_recording, write_recording
from mrcascade.recording_blueprint import main as blueprint_main
from mrcascade.recording_blueprint import read_layout, save_scenario_blueprint
from mrcascade.recording_layout import MAX_TABS, leaf_tabs

APP_ID = "mrcascade_test"
TESTS = ("sine_f0.38_i1.0", "step_i0.5")
N = 500
DT = 1e-3  # s
VIEWS = {
    "Force": ["force_N", "force_true_N"],
    "Current": ["current_cmd_A", "current_eff_A"],
    "Displacement": ["displacement_m"],
    "Velocity": ["velocity_m_s"],
}
UNITS = {
    "force_N": "N", "force_true_N": "N", "force_ref_N": "N", "current_cmd_A": "A", "current_eff_A": "A",
    "current_A": "A", "displacement_m": "m", "velocity_m_s": "m/s", "temperature_C": "°C", "frequency_Hz": "Hz",
    "x1_hat_Ns2": "N·s²",
}  # fmt: skip
CONDITIONS = ("frequency_Hz", "kind")
# temperature_C is in no view, so it gets a view of its own, hidden at first.
CHANNELS = [*(c for cols in VIEWS.values() for c in cols), "temperature_C"]
NAN_CHANNEL = ("step_i0.5", "temperature_C")  # all-NaN in that test
VELOCITY_GAPS = np.array([3, 4, 250, 499])  # NaN samples of velocity_m_s in every test
CONTAINER_KINDS = {1: "tabs", 2: "horizontal", 3: "vertical", 4: "grid"}


def make_frame() -> pd.DataFrame:
    """Two tests of N samples each, rows of the two tests interleaved."""
    parts = []
    for k, test_id in enumerate(TESTS):
        t = np.arange(N) * DT
        w = 2 * np.pi * (0.38 + k)
        x = 0.01 * np.sin(w * t)
        v = 0.01 * w * np.cos(w * t)
        v_logged = v.copy()
        v_logged[VELOCITY_GAPS] = np.nan
        i_cmd = np.full(N, 1.0 - 0.5 * k)
        part = pd.DataFrame(
            {
                "test_id": test_id,
                "time_s": t,
                "force_N": 800.0 * np.tanh(50 * v) + 3.0 * k,
                "force_true_N": 790.0 * np.tanh(50 * v),
                "displacement_m": x,
                "velocity_m_s": v_logged,
                "current_cmd_A": i_cmd,
                "current_eff_A": i_cmd * (1 - np.exp(-t / 0.02)),
                "temperature_C": 25.0 + 0.01 * t if (test_id, "temperature_C") != NAN_CHANNEL else np.nan,
                "frequency_Hz": 0.38 + k,  # a test condition: constant within the test
                "kind": "sine" if k == 0 else "steps",
                "note": f"run {k}",  # non-numeric and no condition: ignored
            }
        )
        parts.append(part)
    frame = pd.concat(parts, ignore_index=True)
    return frame.sort_values("time_s", kind="stable").reset_index(drop=True)


def make_runs(controllers: dict[str, list[str]]) -> pd.DataFrame:
    """Scenario -> controllers: every run tracks the scenario's reference (the same in each of its runs)."""
    parts = []
    for s, (scenario, names) in enumerate(controllers.items()):
        t = np.arange(200 * (s + 1)) * 5e-3
        ref = 1000.0 * np.sin(2 * np.pi * t)
        for k, name in enumerate(names):
            parts.append(pd.DataFrame({
                "test_id": f"{scenario}/{name}", "time_s": t, "force_ref_N": ref,
                "force_N": ref * (0.9 + 0.05 * k), "current_A": np.clip(np.abs(ref) / 2000 + 0.1 * k, 0, 1),
                "x1_hat_Ns2": 1e-3 * np.cos(2 * np.pi * t),
            }))  # fmt: skip
    return pd.concat(parts, ignore_index=True)


RUNS = {"fig11": ["cascade", "olc_im"], "fig12": ["cascade", "olc_im", "new_controller"]}
RUN_VIEWS = {"Force": ["force_N", "force_ref_N"], "Current": ["current_A"]}


def expected_series(frame: pd.DataFrame) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    out = {}
    for test_id, g in frame.groupby("test_id"):
        for ch in CHANNELS:
            v = g[ch].to_numpy(dtype=float)
            keep = ~np.isnan(v)
            if keep.any():
                out[f"/{test_id}/{ch}"] = (g["time_s"].to_numpy()[keep], v[keep])
    return out


def write(frame: pd.DataFrame, path: Path, views=VIEWS, units=UNITS) -> Path:
    return write_recording(frame, path, application_id=APP_ID, units=units, views=views, conditions=CONDITIONS)


@pytest.fixture(scope="module")
def frame() -> pd.DataFrame:
    return make_frame()


@pytest.fixture(scope="module")
def rrd(frame: pd.DataFrame, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "nested" / "session.rrd"
    assert write(frame, path) == path
    return path


@pytest.fixture(scope="module")
def runs_rrd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write(make_runs(RUNS), tmp_path_factory.mktemp("runs") / "runs.rrd", views=RUN_VIEWS)


# ---------------------------------------------------------------------------
# Reading the blueprint back from the file
# ---------------------------------------------------------------------------


def blueprint_tree(path: Path, application_id: str = APP_ID) -> dict:
    """The blueprint stored in `path` (an .rrd or .rbl) as a tree: containers ``{"kind", "name", "active",
    "children"}``, views ``{"kind": "view", "class", "name", "origin", "contents", "visible", "legend"}``,
    and ``"time_panel"`` (its components) at the root."""
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    assert store.application_id == application_id
    parts: dict[str, dict] = {}
    for chunk in reader.stream(store=store):
        cols = chunk.to_record_batch().to_pydict()
        parts.setdefault(chunk.entity_path, {}).update(
            {k: v[-1] for k, v in cols.items() if ":" in k and v[-1] is not None}
        )

    def node(bp_path: str) -> dict:
        part = parts[f"/{bp_path}"]
        if bp_path.startswith("container/"):
            children = list(part["ContainerBlueprint:contents"])
            active = part.get("ContainerBlueprint:active_tab")
            return {"kind": CONTAINER_KINDS[part["ContainerBlueprint:container_kind"][0]],
                    "name": (part.get("ContainerBlueprint:display_name") or [None])[0],
                    "active": children.index(active[0]) if active else None,
                    "children": [node(c) for c in children]}  # fmt: skip
        legend = parts.get(f"/{bp_path}/PlotLegend", {})
        return {"kind": "view", "class": part["ViewBlueprint:class_identifier"][0],
                "name": part["ViewBlueprint:display_name"][0], "origin": part["ViewBlueprint:space_origin"][0],
                "contents": list(parts.get(f"/{bp_path}/ViewContents", {}).get("ViewContents:query", [])),
                "visible": (part.get("ViewBlueprint:visible") or [True])[0],
                "legend": (legend.get("PlotLegend:visible") or [True])[0]}  # fmt: skip

    root = bytes(parts["/viewport"]["ViewportBlueprint:root_container"][0])
    tree = node(f"container/{uuid.UUID(bytes=root)}")
    tree["time_panel"] = parts["/time_panel"]
    return tree


def leaves(tree: dict) -> list[dict]:
    """The scenario tabs: the children of the tab containers that are not tab containers themselves."""
    out = []
    for child in tree["children"]:
        out += leaves(child) if child["kind"] == "tabs" else [child]
    return out


def views_of(node: dict) -> list[dict]:
    if node["kind"] == "view":
        return [node]
    return [v for child in node["children"] for v in views_of(child)]


def recorded_entities(path: Path) -> set[str]:
    """Every entity of the recording store, static or not."""
    reader = RrdReader(path)
    return {chunk.entity_path for chunk in reader.stream(store=reader.recordings()[0])}


def channel_of(entity: str) -> str:
    return re.sub(r"\\(.)", r"\1", entity.rsplit("/", 1)[1])


def static_components(path: Path, entity: str) -> dict:
    """The static components of `entity`: ``{column: value of the last row}``."""
    reader = RrdReader(path)
    out = {}
    for chunk in reader.stream(store=reader.recordings()[0]):
        if chunk.entity_path == entity and chunk.is_static:
            cols = chunk.to_record_batch().to_pydict()
            out.update({k: v[-1] for k, v in cols.items() if not k.startswith("rerun.")})
    return out


def assert_readable(path: Path, units: dict[str, str] = UNITS) -> dict:
    """The checks every recording passes: one tab per scenario; every view in one unit, named with it, showing
    only entities the file holds (series with scalars, notes with text); playback paused."""
    application_id, layout = read_layout(path)
    tree = blueprint_tree(path, application_id)
    assert tree["kind"] == "tabs"
    tabs = leaves(tree)
    assert [t["name"] for t in tabs] == [t["name"] for t in leaf_tabs(layout)]
    assert len({t["scenario"] for t in leaf_tabs(layout)}) == len(tabs)
    series = read_recording(path)
    entities = recorded_entities(path)
    assert all(entity in entities for entity in series)
    for tab in tabs:
        for view in views_of(tab):
            if view["class"] == "TimeSeries":
                assert view["contents"] and set(view["contents"]) <= set(series), view["name"]
                found = {units[channel_of(e)] for e in view["contents"]}
                assert len(found) == 1, (view["name"], found)
                assert view["name"].endswith(f"({found.pop()})"), view["name"]
            else:
                assert view["class"] == "TextDocument" and view["contents"] == ["$origin/**"]
                assert view["origin"] in entities
                assert static_components(path, view["origin"])["TextDocument:text"][0].startswith("### ")
    assert tree["time_panel"]["TimePanelBlueprint:play_state"] == [1]  # rerun.blueprint.components.PlayState.Paused
    return tree


# ---------------------------------------------------------------------------
# The series
# ---------------------------------------------------------------------------


def test_round_trip(frame: pd.DataFrame, rrd: Path) -> None:
    expected = expected_series(frame)
    got = read_recording(rrd)

    assert set(got) == set(expected)
    assert "/{}/{}".format(*NAN_CHANNEL) not in got
    assert len(got) == len(TESTS) * len(CHANNELS) - 1
    for key, (t_exp, v_exp) in expected.items():
        t_got, v_got = got[key]
        assert t_got.dtype == np.float64 and v_got.dtype == np.float64
        assert t_got.ndim == 1 and v_got.shape == t_got.shape
        np.testing.assert_allclose(t_got, t_exp, rtol=0, atol=1e-12, err_msg=key)
        np.testing.assert_allclose(v_got, v_exp, rtol=1e-15, atol=0, err_msg=key)
    # NaN samples are dropped per channel, not per row.
    assert got["/step_i0.5/velocity_m_s"][0].size == N - VELOCITY_GAPS.size
    assert got["/step_i0.5/force_N"][0].size == N


def test_rerun_cli_verifies_file(rrd: Path, runs_rrd: Path) -> None:
    cli = Path(sys.executable).parent / "rerun"
    for path in (rrd, runs_rrd):
        result = subprocess.run([str(cli), "rrd", "verify", str(path)], capture_output=True, text=True,
                                timeout=120, check=False)  # fmt: skip
        assert result.returncode == 0, result.stdout + result.stderr


def test_conditions_are_static_values_and_text(rrd: Path) -> None:
    """A condition column constant within each test is no series: a static value of the test's entity and a
    row of the notes."""
    got = read_recording(rrd)
    assert not any(key.endswith(("/frequency_Hz", "/kind")) for key in got)
    values = static_components(rrd, "/step_i0.5")
    assert values["frequency_Hz"] == [1.38] and values["kind"] == ["steps"]
    notes = static_components(rrd, "/_scenarios/step_i0.5")["TextDocument:text"][0]
    assert "| frequency_Hz | 1.38 Hz |" in notes and "| kind | steps |" in notes
    assert "Hidden views" not in notes  # its temperature is all NaN: not recorded
    notes = static_components(rrd, f"/_scenarios/{TESTS[0]}")["TextDocument:text"][0]
    assert "| frequency_Hz | 0.38 Hz |" in notes and "**Hidden views**" in notes and "temperature_C (°C)" in notes


def test_a_condition_that_varies_is_a_channel(frame: pd.DataFrame, tmp_path: Path) -> None:
    varying = frame.assign(frequency_Hz=frame["time_s"] + 1.0)
    got = read_recording(write(varying, tmp_path / "v.rrd", views={**VIEWS, "Frequency": ["frequency_Hz"]}))
    assert "/step_i0.5/frequency_Hz" in got


# ---------------------------------------------------------------------------
# The blueprint
# ---------------------------------------------------------------------------


def test_one_tab_per_test_and_one_view_per_quantity(rrd: Path) -> None:
    tree = assert_readable(rrd)
    tabs = leaves(tree)
    assert [t["name"] for t in tabs] == list(TESTS)  # ids without "/": one scenario (and tab) per test
    assert tree["active"] == 0
    for tab, test_id in zip(tabs, TESTS, strict=True):
        assert tab["kind"] == "horizontal"
        grid, notes = tab["children"]
        assert grid["kind"] == "grid" and notes["class"] == "TextDocument"
        assert notes["origin"] == f"/_scenarios/{test_id}"
        views = {v["name"]: v for v in grid["children"]}
        assert list(views) == ["Force (N)", "Current (A)", "Displacement (m)", "Velocity (m/s)",
                               *(["temperature_C (°C)"] if test_id != NAN_CHANNEL[0] else [])]  # fmt: skip
        assert set(views["Force (N)"]["contents"]) == {f"/{test_id}/force_N", f"/{test_id}/force_true_N"}
        assert [v["visible"] for v in views.values()][:4] == [True] * 4
        if "temperature_C (°C)" in views:  # named in no view: shown on demand
            assert views["temperature_C (°C)"]["visible"] is False
        assert views["Force (N)"]["legend"] is True and views["Displacement (m)"]["legend"] is False


def test_every_run_of_a_scenario_is_on_one_view_the_reference_once(runs_rrd: Path) -> None:
    tree = assert_readable(runs_rrd)
    tabs = {t["name"]: t for t in leaves(tree)}
    assert list(tabs) == ["fig11", "fig12"]
    for scenario, controllers in RUNS.items():
        force = next(v for v in views_of(tabs[scenario]) if v["name"] == "Force (N)")
        esc = {c: rr.escape_entity_path_part(f"{scenario}/{c}") for c in controllers}
        assert force["contents"] == [f"/{esc[controllers[0]]}/force_ref_N",
                                     *(f"/{esc[c]}/force_N" for c in controllers)]  # fmt: skip
    _, layout = read_layout(runs_rrd)
    fig12 = next(t for t in leaf_tabs(layout) if t["scenario"] == "fig12")
    force = fig12["views"][0]
    assert [line["label"] for line in force["series"]] == ["force_ref_N", "cascade", "olc_im", "new_controller"]
    colors = [tuple(line["color"]) for line in force["series"]]
    assert len(set(colors)) == len(colors)  # the reference and every controller apart
    fig11 = next(t for t in leaf_tabs(layout) if t["scenario"] == "fig11")
    assert fig11["views"][0]["series"][1]["color"] == force["series"][1]["color"]  # a controller keeps its colour
    # the legend sits right of the data: the time axis runs on past the last sample
    assert force["range_s"][1] > 2.0 and fig12["views"][0]["legend"]


def test_the_value_axis_holds_the_data_and_labelled_ends(runs_rrd: Path) -> None:
    _, layout = read_layout(runs_rrd)
    series = read_recording(runs_rrd)
    for tab in leaf_tabs(layout):
        for view in tab["views"]:
            lo, hi = view["range_y"]
            values = np.concatenate([series[line["entity"]][1] for line in view["series"]])
            assert lo <= values.min() and values.max() <= hi, view["name"]
            assert hi - lo <= 12 * (values.max() - values.min()) + 1e-12, view["name"]


def test_many_scenarios_are_grouped_in_two_levels(tmp_path: Path) -> None:
    tests = [f"sine_f{f}Hz_i{i:.2f}A" for f in (0.16, 0.38) for i in np.linspace(0, 1, 7)] + ["heating"]
    assert len(tests) > MAX_TABS
    frame = pd.concat([pd.DataFrame({"test_id": t, "time_s": [0.0, 0.1], "force_N": [1.0, 2.0]}) for t in tests])
    path = write(frame, tmp_path / "many.rrd", views={"Force": ["force_N"]})
    tree = assert_readable(path)
    assert [c["name"] for c in tree["children"]] == ["sine_f0.16Hz", "sine_f0.38Hz", "heating"]
    assert [c["name"] for c in tree["children"][0]["children"]][:2] == ["i0.00A", "i0.17A"]
    assert len(leaves(tree)) == len(tests)


def test_a_scenario_blueprint_opens_its_tab(runs_rrd: Path, tmp_path: Path, capsys) -> None:
    out = save_scenario_blueprint(runs_rrd, "fig12", tmp_path / "fig12.rbl")
    tree = blueprint_tree(out)
    assert tree["active"] == 1 and leaves(tree)[1]["name"] == "fig12"
    assert blueprint_tree(runs_rrd)["active"] == 0  # the file's own blueprint opens the first tab
    with pytest.raises(KeyError, match=r"no scenario 'fig13'; the scenarios are: fig11, fig12"):
        save_scenario_blueprint(runs_rrd, "fig13", tmp_path / "x.rbl")
    assert blueprint_main([str(runs_rrd)]) == 0
    assert capsys.readouterr().out.split() == ["fig11", "fig12"]
    assert blueprint_main([str(runs_rrd), "fig13", str(tmp_path / "y.rbl")]) == 1
    assert "fig11, fig12" in capsys.readouterr().err


def test_deterministic(frame: pd.DataFrame, rrd: Path, tmp_path: Path) -> None:
    """The same frame gives the same series, layout, blueprint (but for rerun's random ids) and recording id;
    the bytes differ by rerun's time-based chunk and row ids."""
    again = write(frame, tmp_path / "again.rrd")
    a, b = read_recording(rrd), read_recording(again)
    assert list(a) == list(b)
    for key in a:
        np.testing.assert_array_equal(a[key][0], b[key][0])
        np.testing.assert_array_equal(a[key][1], b[key][1])
    assert RrdReader(again).recordings()[0].recording_id == RrdReader(rrd).recordings()[0].recording_id
    assert json.dumps(read_layout(again)) == json.dumps(read_layout(rrd))
    assert blueprint_tree(again) == blueprint_tree(rrd)


def test_overwrites_existing_file(frame: pd.DataFrame, tmp_path: Path) -> None:
    path = tmp_path / "out.rrd"
    path.write_bytes(b"old contents")
    write(frame[frame["test_id"] == TESTS[0]], path, views={"Force": ["force_N"]})
    assert {k.split("/")[1] for k in read_recording(path)} == {TESTS[0]}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.rrd"]


def test_escapes_entity_path_parts(tmp_path: Path) -> None:
    frame = pd.DataFrame({"test_id": ["run 2/a"] * 3, "time_s": [0.0, 0.1, 0.2], "force_N": [1.0, 2.0, 3.0]})
    path = write(frame, tmp_path / "e.rrd", views={})
    got = read_recording(path)
    key = f"/{rr.escape_entity_path_part('run 2/a')}/force_N"
    assert list(got) == [key]
    np.testing.assert_array_equal(got[key][1], [1.0, 2.0, 3.0])
    tree = assert_readable(path)
    assert [t["name"] for t in leaves(tree)] == ["run 2"]
    assert views_of(leaves(tree)[0])[0]["contents"] == [key]


# ---------------------------------------------------------------------------
# Refusals (nothing written)
# ---------------------------------------------------------------------------


@pytest.fixture
def sentinel(tmp_path: Path) -> Path:
    path = tmp_path / "existing.rrd"
    path.write_bytes(b"sentinel \x00\x01 bytes")
    return path


def assert_untouched(sentinel: Path) -> None:
    assert sentinel.read_bytes() == b"sentinel \x00\x01 bytes"
    assert [p.name for p in sentinel.parent.iterdir()] == [sentinel.name]


@pytest.mark.parametrize("bad_step", ["decreasing", "repeated"])
def test_non_increasing_time_raises(frame: pd.DataFrame, sentinel: Path, bad_step: str) -> None:
    bad = frame.copy()
    rows = bad.index[bad["test_id"] == TESTS[1]]
    bad.loc[rows[10], "time_s"] = bad.loc[rows[9], "time_s"] - (DT if bad_step == "decreasing" else 0.0)
    with pytest.raises(ValueError, match=r"time_s.*strictly increasing.*step_i0\.5"):
        write(bad, sentinel)
    assert_untouched(sentinel)


def test_a_channel_without_a_unit_raises(frame: pd.DataFrame, sentinel: Path) -> None:
    with pytest.raises(ValueError, match=r"no unit for the channel\(s\) \['bogus_force_N'\]"):
        write(frame.assign(bogus_force_N=1.0), sentinel)
    with pytest.raises(ValueError, match=r"view 'Force' names \['bogus_force_N'\], which have no unit"):
        write(frame, sentinel, views={**VIEWS, "Force": ["force_N", "bogus_force_N"]})
    assert_untouched(sentinel)


def test_a_view_of_two_units_raises(frame: pd.DataFrame, sentinel: Path) -> None:
    with pytest.raises(ValueError, match=r"view 'Motion' mixes units: \{'m': \['displacement_m'\], 'm/s'"):
        write(frame, sentinel, views={"Motion": ["displacement_m", "velocity_m_s"]})
    assert_untouched(sentinel)


def test_a_view_of_a_text_column_raises(frame: pd.DataFrame, sentinel: Path) -> None:
    with pytest.raises(ValueError, match="'note', which is not a numeric channel"):
        write(frame, sentinel, views={"Note": ["note"]}, units={**UNITS, "note": "-"})
    assert_untouched(sentinel)


@pytest.mark.parametrize("column", ["test_id", "time_s"])
def test_missing_column_raises(frame: pd.DataFrame, sentinel: Path, column: str) -> None:
    with pytest.raises(ValueError, match=column):
        write(frame.drop(columns=column), sentinel)
    assert_untouched(sentinel)


def test_failed_write_leaves_file_untouched(
    frame: pd.DataFrame, sentinel: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = []

    def failing_send_columns(self: rr.RecordingStream, *args: object, **kwargs: object) -> None:
        calls.append(args)
        if len(calls) == 3:
            raise OSError("simulated failure mid-write")

    monkeypatch.setattr(rr.RecordingStream, "send_columns", failing_send_columns)
    with pytest.raises(OSError, match="simulated"):
        write(frame, sentinel)
    assert_untouched(sentinel)
