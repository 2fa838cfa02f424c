"""Tests for mrcascade.recording (Rerun .rrd export and read-back)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from mrcascade.recording import read_recording, write_recording

APP_ID = "mrcascade_test"
TESTS = ("sine_f0.38_i1.0", "step_i0.5")
N = 500
DT = 1e-3  # s
VIEWS = {
    "Force (N)": ["force_N", "force_true_N"],
    "Current (A)": ["current_cmd_A", "current_eff_A"],
    "Motion": ["displacement_m", "velocity_m_s"],
}
# temperature_C is in no view, so it goes into the "Other" view.
CHANNELS = [*(c for cols in VIEWS.values() for c in cols), "temperature_C"]
NAN_CHANNEL = ("step_i0.5", "temperature_C")  # all-NaN in that test
VELOCITY_GAPS = np.array([3, 4, 250, 499])  # NaN samples of velocity_m_s in every test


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
                "note": f"run {k}",  # non-numeric, ignored
            }
        )
        parts.append(part)
    frame = pd.concat(parts, ignore_index=True)
    return frame.sort_values("time_s", kind="stable").reset_index(drop=True)


def expected_series(frame: pd.DataFrame) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    out = {}
    for test_id, g in frame.groupby("test_id"):
        for ch in CHANNELS:
            v = g[ch].to_numpy(dtype=float)
            keep = ~np.isnan(v)
            if keep.any():
                out[f"/{test_id}/{ch}"] = (g["time_s"].to_numpy()[keep], v[keep])
    return out


@pytest.fixture(scope="module")
def frame() -> pd.DataFrame:
    return make_frame()


@pytest.fixture(scope="module")
def rrd(frame: pd.DataFrame, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "nested" / "session.rrd"
    written = write_recording(frame, path, application_id=APP_ID, views=VIEWS)
    assert written == path
    return path


def blueprint_views(path: Path) -> dict[str, list[str]]:
    """View title -> contents queries, read from the blueprint store of `path`."""
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    assert store.application_id == APP_ID
    names: dict[str, str] = {}
    queries: dict[str, list[str]] = {}
    for chunk in reader.stream(store=store):
        cols = chunk.to_record_batch().to_pydict()
        if "ViewBlueprint:display_name" in cols:
            names[chunk.entity_path] = cols["ViewBlueprint:display_name"][-1][0]
        if "ViewContents:query" in cols:
            queries[chunk.entity_path.removesuffix("/ViewContents")] = list(cols["ViewContents:query"][-1])
    return {name: queries.get(view, []) for view, name in names.items()}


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


def test_rerun_cli_verifies_file(rrd: Path) -> None:
    cli = Path(sys.executable).parent / "rerun"
    result = subprocess.run(
        [str(cli), "rrd", "verify", str(rrd)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_blueprint_is_embedded(rrd: Path) -> None:
    reader = RrdReader(rrd)
    (recording,) = reader.recordings()
    assert recording.application_id == APP_ID

    views = blueprint_views(rrd)
    assert set(views) == {*VIEWS, "Other"}
    for title, channels in VIEWS.items():
        assert set(views[title]) == {f"/{t}/{ch}" for t in TESTS for ch in channels}
    # The all-NaN series was not recorded, so it is not in the view either.
    assert views["Other"] == ["/sine_f0.38_i1.0/temperature_C"]


def test_deterministic(frame: pd.DataFrame, rrd: Path, tmp_path: Path) -> None:
    again = write_recording(frame, tmp_path / "again.rrd", application_id=APP_ID, views=VIEWS)
    a, b = read_recording(rrd), read_recording(again)
    assert list(a) == list(b)
    for key in a:
        np.testing.assert_array_equal(a[key][0], b[key][0])
        np.testing.assert_array_equal(a[key][1], b[key][1])
    assert RrdReader(again).recordings()[0].recording_id == RrdReader(rrd).recordings()[0].recording_id


def test_overwrites_existing_file(frame: pd.DataFrame, tmp_path: Path) -> None:
    path = tmp_path / "out.rrd"
    path.write_bytes(b"old contents")
    small = frame[frame["test_id"] == TESTS[0]]
    write_recording(small, path, application_id=APP_ID, views={"Force (N)": ["force_N"]})
    assert {k.split("/")[1] for k in read_recording(path)} == {TESTS[0]}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.rrd"]


def test_escapes_entity_path_parts(tmp_path: Path) -> None:
    frame = pd.DataFrame({"test_id": ["run 2/a"] * 3, "time_s": [0.0, 0.1, 0.2], "force_N": [1.0, 2.0, 3.0]})
    got = read_recording(write_recording(frame, tmp_path / "e.rrd", application_id=APP_ID, views={}))
    key = f"/{rr.escape_entity_path_part('run 2/a')}/force_N"
    assert list(got) == [key]
    np.testing.assert_array_equal(got[key][1], [1.0, 2.0, 3.0])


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
        write_recording(bad, sentinel, application_id=APP_ID, views=VIEWS)
    assert_untouched(sentinel)


def test_unknown_view_channel_raises(frame: pd.DataFrame, sentinel: Path) -> None:
    views = {**VIEWS, "Force (N)": ["force_N", "bogus_force_N"]}
    with pytest.raises(ValueError, match="bogus_force_N"):
        write_recording(frame, sentinel, application_id=APP_ID, views=views)
    assert_untouched(sentinel)


@pytest.mark.parametrize("column", ["test_id", "time_s"])
def test_missing_column_raises(frame: pd.DataFrame, sentinel: Path, column: str) -> None:
    with pytest.raises(ValueError, match=column):
        write_recording(frame.drop(columns=column), sentinel, application_id=APP_ID, views=VIEWS)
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
        write_recording(frame, sentinel, application_id=APP_ID, views=VIEWS)
    assert_untouched(sentinel)
