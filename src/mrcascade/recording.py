"""Rerun recordings (``.rrd``) of experiment time series.

A recording holds one scalar series per (test, channel) pair at the entity path
``/{test_id}/{channel}`` on a duration timeline ``"time"``, with an embedded default blueprint of one
time-series view per channel group (:func:`write_recording`); :func:`read_recording` reads the series
back.  Written against rerun-sdk 0.41.

See ``docs/recording.md`` for the layout and the order of the rerun-sdk calls.
"""

from __future__ import annotations

import os
import tempfile
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from .data import remove_stale_temporaries

__all__ = ["TIMELINE", "read_recording", "write_recording"]

TIMELINE = "time"
"""Name of the duration timeline every series is logged on."""

_SCALARS_COMPONENT = "Scalars:scalars"
_OTHER_VIEW = "Other"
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
    views: Mapping[str, Sequence[str]],
    group_column: str = "test_id",
    time_column: str = "time_s",
) -> Path:
    """Write long-format time series to a Rerun ``.rrd`` file.

    Every numeric channel column of every test becomes one scalar series at
    the entity path ``/{test_id}/{channel}`` on the duration timeline
    ``"time"``. A default blueprint is embedded in the file: one
    time-series view per entry of `views` (stacked vertically) plus an
    ``"Other"`` view holding the channels not named in any view.

    Parameters
    ----------
    frame : pandas.DataFrame
        Long-format samples, one row per sample. Must contain `group_column`
        (test id, converted with ``str``) and `time_column` (time since the
        start of the test, in s). Every other numeric column is a channel in
        its own unit, e.g. ``force_N`` (N), ``displacement_m`` (m),
        ``velocity_m_s`` (m/s), ``current_cmd_A`` (A), ``temperature_C``
        (degC). Values are stored as float64 without conversion.
        Non-numeric columns are ignored. Within a test, NaN samples of a
        channel are dropped for that channel only, and a channel that is
        all-NaN is not recorded at all.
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
    views : Mapping[str, Sequence[str]]
        View title -> channel column names shown in that view, e.g.
        ``{"Force (N)": ["force_N", "force_true_N"]}``. Every view shows the
        named channels of all tests.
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
        id is missing or empty, the column names are not unique, or `views`
        names a column that is not a numeric channel of `frame`. Validation
        happens before anything is written, so `path` is left untouched.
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
    property is set to ``path.stem``; no wall-clock start time is stored, so
    writing the same frame to the same path gives the same logical contents.
    """
    path = Path(path)
    channels = _validate(frame, views=views, group_column=group_column, time_column=time_column)
    series = _collect_series(frame, channels, group_column=group_column, time_column=time_column)
    blueprint = _build_blueprint(series, channels, views)

    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    tmp_path = Path(tmp_name)
    try:
        _write_rrd(tmp_path, series, application_id=application_id, name=path.stem, blueprint=blueprint)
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
    group_column: str,
    time_column: str,
) -> list[str]:
    """Check the inputs and return the channel columns in frame order."""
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

    channels = [str(c) for c in frame.columns if c not in (group_column, time_column) and _is_channel_dtype(frame[c])]
    for title, cols in views.items():
        if isinstance(cols, str):
            raise TypeError(f"view {title!r}: channels must be a list of column names, got the string {cols!r}")
        for col in cols:
            if col not in frame.columns:
                raise ValueError(f"view {title!r} names column {col!r}, which is not in frame")
            if str(col) not in channels:
                raise ValueError(
                    f"view {title!r} names column {col!r}, which is not a numeric channel "
                    f"(dtype {frame[col].dtype}; group/time columns cannot be plotted)"
                )
    return channels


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


def _build_blueprint(
    series: Mapping[tuple[str, str], object],
    channels: list[str],
    views: Mapping[str, Sequence[str]],
) -> rrb.Blueprint:
    """One time-series view per `views` entry (plus "Other"), stacked vertically."""
    tests = sorted({test_id for test_id, _ in series})
    assigned = {str(ch) for cols in views.values() for ch in cols}
    groups = [(title, [str(ch) for ch in cols]) for title, cols in views.items()]
    other = [ch for ch in channels if ch not in assigned and any((t, ch) in series for t in tests)]
    if other:
        title = _OTHER_VIEW
        while title in views:
            title += " channels"
        groups.append((title, other))

    ts_views = [
        rrb.TimeSeriesView(
            name=title,
            origin="/",
            contents=[_entity_path(t, ch) for ch in cols for t in tests if (t, ch) in series],
        )
        for title, cols in groups
    ]
    return rrb.Blueprint(
        rrb.Vertical(*ts_views),
        rrb.TimePanel(timeline=TIMELINE),
        collapse_panels=False,
    )


def _write_rrd(
    path: Path,
    series: Mapping[tuple[str, str], tuple[np.ndarray, np.ndarray]],
    *,
    application_id: str,
    name: str,
    blueprint: rrb.Blueprint,
) -> None:
    recording_id = str(uuid.uuid5(_RECORDING_ID_NAMESPACE, application_id))
    # send_properties=False: the automatic properties carry the wall-clock start time.
    rec = rr.RecordingStream(application_id, recording_id=recording_id, send_properties=False)
    if not rec.is_enabled():
        raise RuntimeError("Rerun logging is disabled (environment variable RERUN=off?); no recording written")
    # save() installs the file sink; anything sent before it would stay in the old (buffered) sink.
    rec.save(path, default_blueprint=blueprint)
    try:
        rec.send_recording_name(name)
        for (test_id, channel), (t_ns, values) in series.items():
            rec.send_columns(
                _entity_path(test_id, channel),
                indexes=[rr.TimeColumn(TIMELINE, duration=t_ns.astype("timedelta64[ns]"))],
                columns=rr.Scalars.columns(scalars=values),
                strict=True,
            )
        rec.flush()
    finally:
        # Dropping the file sink writes the footer and closes the file.
        rec.disconnect()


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


def present_views(views: dict, frame) -> dict:
    """The views with only the channels ``frame`` has (a views list names every model's channels); empty
    views dropped."""
    present = {title: [c for c in cols if c in frame.columns] for title, cols in views.items()}
    return {title: cols for title, cols in present.items() if cols}
