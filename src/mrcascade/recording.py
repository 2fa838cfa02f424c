"""Rerun recordings (``.rrd``) of experiment time series.

A recording holds one scalar series per (test, channel) pair at the entity path
``/{test_id}/{channel}`` on a duration timeline ``"time"``, the test conditions as static values and text,
and an embedded default blueprint of one tab per scenario with one view per quantity
(:func:`write_recording`; :mod:`.recording_layout`, :mod:`.recording_blueprint`); :func:`read_recording`
reads the series back.  Written against rerun-sdk 0.41.

See ``docs/recording.md`` for the layout and the order of the rerun-sdk calls.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
import uuid
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from .data import remove_stale_temporaries
from .recording_blueprint import LAYOUT_PROPERTY, blueprint_of
from .recording_layout import build_layout, leaf_tabs, notes_markdown

__all__ = ["TIMELINE", "read_recording", "write_recording"]

TIMELINE = "time"
"""Name of the duration timeline every series is logged on."""

_SCALARS_COMPONENT = "Scalars:scalars"
# Namespace for the deterministic recording id (uuid5 of the application id).
_RECORDING_ID_NAMESPACE = uuid.uuid5(uuid.NAMESPACE_URL, "mrcascade/recording")


# ---------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------


def write_recording(
    frame: pd.DataFrame,
    path: str | os.PathLike[str],
    *,
    application_id: str,
    units: Mapping[str, str],
    views: Mapping[str, Sequence[str]] | None = None,
    conditions: Sequence[str] = (),
    group_column: str = "test_id",
    time_column: str = "time_s",
) -> Path:
    """Write long-format time series to a Rerun ``.rrd`` file.

    Every numeric channel column of every test becomes one scalar series at
    the entity path ``/{test_id}/{channel}`` on the duration timeline
    ``"time"``. A default blueprint is embedded in the file: one tab per
    scenario (the test id without its last ``/`` part), in each one
    time-series view per entry of `views` with every run of the scenario,
    a hidden view per channel no view names, and a notes panel with the
    test conditions (:func:`mrcascade.recording_layout.build_layout`).

    Parameters
    ----------
    frame : pandas.DataFrame
        Long-format samples, one row per sample. Must contain `group_column`
        (test id, converted with ``str``) and `time_column` (time since the
        start of the test, in s). Every other numeric column is a channel in
        its own unit, e.g. ``force_N`` (N), ``displacement_m`` (m),
        ``velocity_m_s`` (m/s), ``current_cmd_A`` (A), ``temperature_C``
        (degC). Values are stored as float64 without conversion.
        Non-numeric columns are ignored unless they are `conditions`. Within
        a test, NaN samples of a channel are dropped for that channel only,
        and a channel that is all-NaN is not recorded at all.
    path : str or os.PathLike
        Destination file, conventionally ``*.rrd``. The parent folder is
        created if missing. The file is written to a temporary file in the
        same folder and moved into place with :func:`os.replace`, so `path`
        is either left as it was or holds a complete recording.
    application_id : str
        Rerun application id. The viewer associates the embedded blueprint
        with it. The recording id is derived from it deterministically
        (UUID5), so two files written with the same application id are
        treated by the viewer as parts of the same recording.
    units : Mapping[str, str]
        Channel -> unit, e.g. ``{"force_N": "N"}``; every channel needs one,
        and a view never mixes two.
    views : Mapping[str, Sequence[str]], optional
        Quantity title -> channel column names shown in that view, e.g.
        ``{"Force": ["force_N", "force_true_N"]}``; the unit is added to the
        title. Columns absent from `frame` are skipped.
    conditions : Sequence[str], default ()
        Columns that are test conditions (e.g. ``frequency_Hz``). One that
        is present and constant within every test is not plotted: its value
        is stored as a static value of the test's entity and shown in the
        scenario's notes. One that varies within a test is a channel.
    group_column : str, default "test_id"
        Column holding the test id.
    time_column : str, default "time_s"
        Column holding the sample time within the test, in s. Must be finite
        and strictly increasing within each test. It is stored with a
        resolution of 1 ns.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    ValueError
        If `group_column` or `time_column` is missing, the time column is not
        numeric, not finite or not strictly increasing within a test, a test
        id is missing or empty, the column names are not unique, a channel
        has no unit, a view mixes units or names a column of `frame` that is
        not a numeric channel. Validation happens before anything is
        written, so `path` is left untouched.
    TypeError
        If `frame` is not a DataFrame or a `views` entry is a bare string
        instead of a list of column names.
    RuntimeError
        If Rerun logging is disabled (e.g. environment variable ``RERUN=off``).

    Notes
    -----
    Test ids and channel names are escaped with
    :func:`rerun.escape_entity_path_part`; ids made only of letters,
    digits, ``_``, ``-`` and ``.`` are used verbatim. The recording name
    property is set to ``path.stem`` and the layout is stored as the
    property ``layout`` (JSON); no wall-clock start time is stored, so
    writing the same frame to the same path gives the same logical contents.
    """
    path = Path(path)
    views = {} if views is None else views
    channels, condition_columns = _validate(
        frame, views=views, conditions=conditions, group_column=group_column, time_column=time_column
    )
    series = _collect_series(frame, channels, group_column=group_column, time_column=time_column)
    tests = list(dict.fromkeys(frame[group_column].astype(str)))
    layout = build_layout(series, tests=tests, channels=channels, units=units, views=views,
                          escape=rr.escape_entity_path_part, timeline=TIMELINE)  # fmt: skip
    test_conditions = _test_conditions(frame, condition_columns, group_column)

    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    tmp_path = Path(tmp_name)
    try:
        with _file_stream(tmp_path, application_id, blueprint_of(layout)) as rec:
            rec.send_recording_name(path.stem)
            _send_layout(rec, layout, test_conditions, units)
            _send_series(rec, series)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)  # mkstemp creates 0600; give the usual permissions
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    return path


def _validate(
    frame: pd.DataFrame,
    *,
    views: Mapping[str, Sequence[str]],
    conditions: Sequence[str],
    group_column: str,
    time_column: str,
) -> tuple[list[str], list[str]]:
    """Check the inputs; return the channel columns and the condition columns, in frame order."""
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"frame must be a pandas DataFrame, got {type(frame).__name__}")
    if not frame.columns.is_unique:
        dupes = sorted({str(c) for c in frame.columns[frame.columns.duplicated()]})
        raise ValueError(f"frame has duplicated column names: {dupes}")
    for role, col in (("group_column", group_column), ("time_column", time_column)):
        if col not in frame.columns:
            raise ValueError(f"{role} {col!r} is not a column of frame (columns: {list(frame.columns)})")
    if group_column == time_column:
        raise ValueError(f"group_column and time_column are the same column {group_column!r}")

    groups = frame[group_column]
    if groups.isna().any():
        raise ValueError(f"group column {group_column!r} has missing test ids")
    if (groups.astype(str) == "").any():
        raise ValueError(f"group column {group_column!r} has empty test ids")
    _check_time(frame, group_column, time_column)

    constant = _constant_within_tests(frame, [c for c in conditions if c in frame.columns], group_column)
    skip = {group_column, time_column, *constant}
    channels = [str(c) for c in frame.columns if c not in skip and _is_channel_dtype(frame[c])]
    for title, cols in views.items():
        if isinstance(cols, str):
            raise TypeError(f"view {title!r}: channels must be a list of column names, got the string {cols!r}")
        for col in cols:
            if col in frame.columns and str(col) not in channels and col not in constant:
                raise ValueError(
                    f"view {title!r} names column {col!r}, which is not a numeric channel "
                    f"(dtype {frame[col].dtype}; group/time columns cannot be plotted)"
                )
    return channels, constant


def _check_time(frame: pd.DataFrame, group_column: str, time_column: str) -> None:
    time = frame[time_column]
    if not _is_channel_dtype(time):
        raise ValueError(f"time column {time_column!r} must be numeric (s), got dtype {time.dtype}")
    t = time.to_numpy(dtype=np.float64, na_value=np.nan)
    if not np.all(np.isfinite(t)):
        raise ValueError(f"time column {time_column!r} has NaN or infinite values")
    t_ns = _seconds_to_ns(t)
    for test_id, idx in _group_indices(frame, group_column).items():
        steps = np.diff(t[idx])
        steps_ns = np.diff(t_ns[idx])
        bad = np.flatnonzero((steps <= 0) | (steps_ns <= 0))
        if bad.size:
            row = frame.index[idx[bad[0] + 1]]
            raise ValueError(
                f"time column {time_column!r} is not strictly increasing (at 1 ns resolution) "
                f"within test {test_id!r}: row {row!r} has t = {t[idx[bad[0] + 1]]!r} s "
                f"after t = {t[idx[bad[0]]]!r} s"
            )


def _constant_within_tests(frame: pd.DataFrame, columns: list, group_column: str) -> list[str]:
    """The `columns` with at most one distinct value (NaN aside) within every test."""
    if not columns:
        return []
    distinct = frame.groupby(frame[group_column].astype(str), sort=False)[columns].nunique(dropna=True)
    return [str(c) for c in columns if (distinct[c] <= 1).all()]


def _test_conditions(frame: pd.DataFrame, columns: list[str], group_column: str) -> dict[str, dict[str, object]]:
    """``{test_id: {column: value}}`` of the condition columns (NaN left out), numbers as float."""
    out: dict[str, dict[str, object]] = {}
    for test_id, rows in frame.groupby(frame[group_column].astype(str), sort=False):
        values: dict[str, object] = {}
        for col in columns:
            present = rows[col].dropna()
            if len(present):
                v = present.iloc[0]
                values[col] = float(v) if _is_channel_dtype(rows[col]) else str(v)
        out[str(test_id)] = values
    return out


def _is_channel_dtype(column: pd.Series) -> bool:
    dtype = column.dtype
    return pd.api.types.is_numeric_dtype(dtype) and not pd.api.types.is_complex_dtype(dtype)


def _seconds_to_ns(t_s: np.ndarray) -> np.ndarray:
    """Round times in s to integer ns (rerun truncates float input instead)."""
    return np.round(t_s * 1e9).astype(np.int64)


def _group_indices(frame: pd.DataFrame, group_column: str) -> dict[str, np.ndarray]:
    """Positional row indices per test id, tests sorted, rows in frame order."""
    keys = frame[group_column].astype(str).to_numpy()
    order = np.argsort(keys, kind="stable")
    uniq, starts = np.unique(keys[order], return_index=True)
    bounds = [*starts[1:], len(order)]
    return {str(k): order[s:e] for k, s, e in zip(uniq, starts, bounds, strict=True)}


def _entity_path(test_id: str, channel: str) -> str:
    return f"/{rr.escape_entity_path_part(test_id)}/{rr.escape_entity_path_part(channel)}"


def _collect_series(
    frame: pd.DataFrame,
    channels: list[str],
    *,
    group_column: str,
    time_column: str,
) -> dict[tuple[str, str], tuple[np.ndarray, np.ndarray]]:
    """Return ``{(test_id, channel): (time_ns, values)}`` without NaN samples."""
    t_ns = _seconds_to_ns(frame[time_column].to_numpy(dtype=np.float64))
    columns = {str(c): c for c in frame.columns}
    values = {ch: frame[columns[ch]].to_numpy(dtype=np.float64, na_value=np.nan) for ch in channels}
    series: dict[tuple[str, str], tuple[np.ndarray, np.ndarray]] = {}
    for test_id, idx in _group_indices(frame, group_column).items():
        for ch in channels:
            v = values[ch][idx]
            keep = ~np.isnan(v)
            if keep.any():
                series[(test_id, ch)] = (t_ns[idx][keep], v[keep])
    return series


@contextlib.contextmanager
def _file_stream(path: Path, application_id: str, blueprint: rrb.Blueprint) -> Iterator[rr.RecordingStream]:
    """A non-global recording stream whose file sink is `path`, flushed and closed on leaving."""
    recording_id = str(uuid.uuid5(_RECORDING_ID_NAMESPACE, application_id))
    # send_properties=False: the automatic properties carry the wall-clock start time.
    rec = rr.RecordingStream(application_id, recording_id=recording_id, send_properties=False)
    if not rec.is_enabled():
        raise RuntimeError("Rerun logging is disabled (environment variable RERUN=off?); no recording written")
    # save() installs the file sink; anything sent before it would stay in the old (buffered) sink.
    rec.save(path, default_blueprint=blueprint)
    try:
        yield rec
        rec.flush()
    finally:
        # Dropping the file sink writes the footer and closes the file.
        rec.disconnect()


def _send_layout(rec: rr.RecordingStream, layout: dict, conditions: Mapping, units: Mapping[str, str]) -> None:
    """The layout property, every line's label, colour and width, the notes of every scenario and the test
    conditions, all static."""
    rec.send_property(LAYOUT_PROPERTY, rr.AnyValues(json=json.dumps(layout, separators=(",", ":"))))
    for tab in leaf_tabs(layout):
        for view in tab["views"]:
            for line in view["series"]:
                rec.log(line["entity"], rr.SeriesLines(colors=[line["color"]], widths=[line["width"]],
                                                       names=[line["label"]]), static=True)  # fmt: skip
        text = notes_markdown(tab, conditions, units)
        rec.log(tab["notes"], rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    for test_id, values in conditions.items():
        if values:
            rec.log(f"/{rr.escape_entity_path_part(test_id)}", rr.AnyValues(**values), static=True)


def _send_series(rec: rr.RecordingStream, series: Mapping[tuple[str, str], tuple[np.ndarray, np.ndarray]]) -> None:
    for (test_id, channel), (t_ns, values) in series.items():
        rec.send_columns(
            _entity_path(test_id, channel),
            indexes=[rr.TimeColumn(TIMELINE, duration=t_ns.astype("timedelta64[ns]"))],
            columns=rr.Scalars.columns(scalars=values),
            strict=True,
        )


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------


def read_recording(path: str | os.PathLike[str]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Read the scalar series of an ``.rrd`` file.

    Parameters
    ----------
    path : str or os.PathLike
        An ``.rrd`` file, e.g. one written by :func:`write_recording`. Only
        its first recording store is read; blueprint stores are ignored.

    Returns
    -------
    dict[str, tuple[numpy.ndarray, numpy.ndarray]]
        ``{"/test_id/channel": (times_s, values)}`` sorted by entity path,
        for every entity with scalar data on the ``"time"`` timeline.
        `times_s` (float64, s) is sorted ascending (stable, so samples keep
        their logged order at equal times) and `values` (float64, in the
        channel's unit) is aligned with it. Series split over several chunks
        are concatenated. Static chunks and entities whose path has a part
        starting with ``__`` (e.g. ``/__properties``) are skipped.

    Raises
    ------
    FileNotFoundError
        If `path` does not exist.
    ValueError
        If the file holds no recording store, or a series has more than one
        scalar per time point.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such recording: {path}")
    reader = RrdReader(path)
    stores = reader.recordings()
    if not stores:
        raise ValueError(f"{path} contains no recording store")

    parts: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for chunk in reader.stream(store=stores[0]):
        entity = chunk.entity_path
        if chunk.is_static or chunk.is_empty or TIMELINE not in chunk.timeline_names:
            continue
        if any(part.startswith("__") for part in entity.strip("/").split("/")):
            continue
        batch = chunk.to_record_batch()
        scalars = _scalars_column(batch)
        if scalars is None:
            continue
        t_ns = batch.column(TIMELINE).cast(pa.int64()).to_numpy()
        lengths = _list_lengths(scalars)
        if np.any(lengths > 1):
            raise ValueError(f"{path}: entity {entity!r} has more than one scalar per time point")
        keep = lengths == 1  # null or empty rows carry no sample
        values = scalars.filter(pa.array(keep)).flatten().to_numpy(zero_copy_only=False)
        parts.setdefault(entity, []).append((t_ns[keep], np.asarray(values, dtype=np.float64)))

    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for entity in sorted(parts):
        t_ns = np.concatenate([p[0] for p in parts[entity]])
        values = np.concatenate([p[1] for p in parts[entity]])
        order = np.argsort(t_ns, kind="stable")
        out[entity] = (t_ns[order].astype(np.float64) / 1e9, values[order])
    return out


def _scalars_column(batch: pa.RecordBatch) -> pa.Array | None:
    """The ``Scalars:scalars`` component column of a chunk's record batch, if any."""
    for i, field in enumerate(batch.schema):
        meta = field.metadata or {}
        if meta.get(b"rerun:component") == _SCALARS_COMPONENT.encode() or field.name == _SCALARS_COMPONENT:
            return batch.column(i)
    return None


def _list_lengths(column: pa.Array) -> np.ndarray:
    """Per-row list lengths, 0 for null rows."""
    return pc.fill_null(pc.list_value_length(column), 0).to_numpy(zero_copy_only=False)
