"""The data type, its schema, and the measured-file reader's errors."""

from __future__ import annotations

import shutil

import numpy as np
import pandas as pd
import pytest

from mrcascade.data import (
    SCHEMA,
    DamperData,
    DataError,
    atomic_write,
    conform,
    parse_measured_name,
    read_measured_dir,
    read_measured_file,
    read_parquet,
    write_parquet,
)

from .conftest import MEASURED, ROOT

GOOD = MEASURED / "calibration" / "5mm3Hz1A.txt"


def write_lines(path, arr):
    path.write_text("".join(" ".join(f"{v:.7e}" for v in row) + "\n" for row in arr))
    return path


@pytest.fixture
def good_rows():
    return np.loadtxt(GOOD)[:500]


def test_measured_file_is_read_in_si_units():
    data = read_measured_file(GOOD)
    raw = np.loadtxt(GOOD)
    f = data.frame
    assert data.test_ids == ["5mm3Hz1A"]
    np.testing.assert_allclose(f["displacement_m"], raw[:, 1] * 1e-3)
    np.testing.assert_allclose(f["velocity_m_s"], raw[:, 2] * 1e-3)
    np.testing.assert_allclose(f["force_N"], raw[:, 3])
    assert (f["current_cmd_A"] == 1.0).all() and (f["frequency_Hz"] == 3.0).all()
    assert f["amplitude_m"].iloc[0] == pytest.approx(5e-3)
    assert f["force_true_N"].isna().all()  # truths exist only for generated data


def test_file_names_are_parsed():
    info = parse_measured_name("25mm0x5Hz0x75A.txt")
    assert (info.amplitude_mm, info.frequency_Hz, info.current_A) == (25.0, 0.5, 0.75)
    with pytest.raises(DataError, match="file name does not follow"):
        parse_measured_name("damper_test_1.txt")
    with pytest.raises(DataError, match="file name does not follow"):  # the whole stem, a final newline too
        parse_measured_name("5mm3Hz1A\n.txt")
    with pytest.raises(DataError, match=r"outside \[0, 2\] A"):
        parse_measured_name("5mm3Hz2x5A.txt")


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda a: a[:, :3], r"line 1 has 3 column\(s\), expected 4"),
        (lambda a: np.where(np.arange(len(a))[:, None] == 7, np.nan, a), r"column 1 'time \[s\]' has NaN"),
        (lambda a: np.column_stack([a[:, :3], np.where(np.arange(len(a)) == 9, np.nan, a[:, 3])]),
         r"column 4 'force \[N\]' has NaN or infinite value\(s\) \(first at line 10\)"),
        (lambda a: np.vstack([a[:100], a[99:100], a[101:]]), r"column 1 'time \[s\]' is not strictly increasing"),
        (lambda a: np.column_stack([a[:, 0], a[:, 1] * 1e-3, a[:, 2] * 1e-3, a[:, 3]]),
         r"column 2 'displacement \[mm\]' peaks at .*\(wrong units\?\)"),
        (lambda a: np.column_stack([a[:, :3], a[:, 3] * 1e-3]), r"column 4 'force \[N\]' peaks at .*\(wrong units\?\)"),
        (lambda a: np.column_stack([a[:, :2], a[:, 2] * 1e-3, a[:, 3]]),
         r"column 3 'velocity \[mm/s\]' is 0\.00\d+ times the derivative of column 2"),
    ],
)  # fmt: skip
def test_malformed_measured_files_name_file_and_column(tmp_path, good_rows, mutate, message):
    path = write_lines(tmp_path / "5mm3Hz1A.txt", mutate(good_rows))
    with pytest.raises(DataError, match=message) as err:
        read_measured_file(path)
    assert str(path) in str(err.value)


def test_empty_and_non_numeric_files(tmp_path, good_rows):
    empty = tmp_path / "5mm3Hz1A.txt"
    empty.write_text("\n  \n")
    with pytest.raises(DataError, match="empty file"):
        read_measured_file(empty)
    text = GOOD.read_text().splitlines()
    text[3] = "0.003 abc 1.0 2.0"
    bad = tmp_path / "5mm3Hz0A.txt"
    bad.write_text("\n".join(text))
    with pytest.raises(DataError, match="line 4 has a non-numeric entry"):
        read_measured_file(bad)


def test_measured_dir_reads_every_file_and_rejects_empty_folders(tmp_path):
    data = read_measured_dir(MEASURED / "validation")
    assert len(data.test_ids) == 5
    with pytest.raises(DataError, match="no files matching"):
        read_measured_dir(tmp_path)
    with pytest.raises(DataError, match="does not exist"):
        read_measured_dir(tmp_path / "nowhere")


def test_vendored_data_is_the_published_data():
    # The copy in resources/ must stay byte-identical to the shared originals, when those are at hand.
    shared = ROOT.parent / "shared" / "data" / "mr-damper-measured"
    if not shared.is_dir():
        pytest.skip("the shared original data is not beside this clone")
    for f in sorted(shared.glob("*.txt")):
        copies = list(MEASURED.glob(f"*/{f.name}"))
        assert len(copies) == 1, f.name
        assert copies[0].read_bytes() == f.read_bytes(), f.name
    assert (MEASURED / "LICENSE").read_bytes() == (shared / "LICENSE").read_bytes()


def small_frame(n=50) -> pd.DataFrame:
    t = np.arange(n) * 1e-3
    return pd.DataFrame(
        {"test_id": "a", "condition": "room", "kind": "sine", "time_s": t, "displacement_m": np.sin(t),
         "velocity_m_s": np.cos(t), "current_cmd_A": 0.5, "force_N": 100 * np.sin(t)}
    )  # fmt: skip


def test_schema_checks():
    DamperData(conform(small_frame()))
    with pytest.raises(DataError, match=r"missing required column 'force_N'"):
        conform(small_frame().drop(columns="force_N"))
    bad = conform(small_frame())
    bad.loc[3, "force_N"] = np.nan
    with pytest.raises(DataError, match=r"column 'force_N' has 1 NaN"):
        DamperData(bad)
    bad = conform(small_frame())
    bad.loc[10, "time_s"] = 0.0
    with pytest.raises(DataError, match=r"'time_s' is not strictly increasing in test 'a'"):
        DamperData(bad)
    bad = conform(small_frame()).assign(extra=1.0)
    with pytest.raises(DataError, match=r"unknown column\(s\) \['extra'\]"):
        DamperData(bad)
    assert [c.name for c in SCHEMA] == list(conform(small_frame()).columns)


def test_parquet_round_trip_and_damaged_file(tmp_path):
    data = DamperData(conform(small_frame()))
    path = write_parquet(data, tmp_path / "d.parquet")
    back = read_parquet(path)
    pd.testing.assert_frame_equal(back.frame, data.frame)
    assert not list(tmp_path.glob(".*tmp*"))  # the temporary file was renamed away
    damaged = tmp_path / "damaged.parquet"
    shutil.copy(path, damaged)
    damaged.write_bytes(damaged.read_bytes()[:100])
    with pytest.raises(DataError, match="not a readable Parquet file"):
        read_parquet(damaged)


def test_a_failed_write_leaves_the_previous_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("previous complete output\n")
    with pytest.raises(RuntimeError, match="interrupted"), atomic_write(target) as tmp:
        tmp.write_text("half of a new fi")
        raise RuntimeError("interrupted")
    assert target.read_text() == "previous complete output\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]
    with atomic_write(target) as tmp:
        tmp.write_text("new\n")
    assert target.read_text() == "new\n"


def test_a_write_removes_temporaries_left_by_a_killed_writer(tmp_path):
    target = tmp_path / "table.csv"
    stale = [tmp_path / ".table.csv.tmp-99999", tmp_path / ".table.csv.k3j2.tmp"]
    other = tmp_path / ".other.csv.tmp-99999"
    for p in [*stale, other]:
        p.write_text("half a table")
    with atomic_write(target) as tmp:
        tmp.write_text("a,b\n1,2\n")
    assert target.read_text() == "a,b\n1,2\n"
    assert not any(p.exists() for p in stale)
    assert other.exists()  # another output's temporary is not this writer's business
