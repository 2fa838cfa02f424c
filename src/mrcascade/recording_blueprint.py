"""The rerun blueprint of a recording's layout, and a blueprint file that opens one scenario's tab.

:func:`blueprint_of` turns a layout (:func:`mrcascade.recording_layout.build_layout`) into an
``rerun.blueprint.Blueprint``: tabs (two levels where the scenarios are grouped), in each tab a grid of
time-series views beside a notes panel, playback paused at the start.  The layout travels in the recording
as the property ``layout`` (:func:`read_layout`), so :func:`save_scenario_blueprint` rebuilds the same
blueprint from the file alone with another tab active::

    python -m mrcascade.recording_blueprint results/recordings/seat_experiments.rrd room/random OUT.rbl

Written against rerun-sdk 0.41; see ``docs/recording.md``.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Mapping
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from .recording_layout import find_tab, leaf_tabs

__all__ = ["LAYOUT_PROPERTY", "blueprint_of", "main", "read_layout", "save_scenario_blueprint"]

LAYOUT_PROPERTY = "layout"
"""Recording property holding the layout as JSON (entity ``/__properties/layout``, component ``json``)."""

_LAYOUT_ENTITY = f"/__properties/{LAYOUT_PROPERTY}"
_NOTES_SHARE = (4.0, 1.0)  # column shares of a tab: the grid of views, the notes panel


def blueprint_of(layout: Mapping, active: str | None = None) -> rrb.Blueprint:
    """The blueprint of `layout`, the tab of scenario `active` (default: the first) open.

    Raises
    ------
    KeyError
        If `active` is not a scenario of `layout`; the message lists them.
    """
    path = find_tab(layout, active) if active is not None else [0, 0]
    return rrb.Blueprint(
        _tabs(layout["tabs"], path),
        rrb.BlueprintPanel(state="expanded"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=layout["timeline"], play_state="paused", state="collapsed"),
        auto_layout=False,
        auto_views=False,
        collapse_panels=False,
    )


def _tabs(tabs: list, path: list[int], name: str | None = None) -> rrb.Tabs:
    """One level of tabs, ``path[0]`` active; a group becomes a nested level."""
    active = path[0] if path else 0
    contents = [
        _tabs(tab["tabs"], path[1:] if i == active else [], tab["name"]) if "tabs" in tab else _tab(tab)
        for i, tab in enumerate(tabs)
    ]
    return rrb.Tabs(*contents, active_tab=active, name=name)


def _tab(tab: Mapping) -> rrb.Horizontal:
    views = [_view(v) for v in tab["views"]]
    notes = rrb.TextDocumentView(origin=tab["notes"], name="Notes")
    grid = rrb.Grid(*views, grid_columns=tab["columns"])
    return rrb.Horizontal(grid, notes, column_shares=list(_NOTES_SHARE), name=tab["name"])


def _view(view: Mapping) -> rrb.TimeSeriesView:
    t0, t1 = view["range_s"]
    return rrb.TimeSeriesView(
        name=view["name"],
        origin="/",
        contents=[line["entity"] for line in view["series"]],
        visible=view["visible"],
        plot_legend=rrb.PlotLegend(corner="RightTop", visible=view["legend"]),
        axis_y=rrb.ScalarAxis(range=view["range_y"], zoom_lock=False) if view["range_y"] else None,
        axis_x=rrb.TimeAxis(
            link="Independent",
            view_range=rr.TimeRange(
                start=rr.TimeRangeBoundary.absolute(seconds=t0), end=rr.TimeRangeBoundary.absolute(seconds=t1)
            ),
        ),
    )


def read_layout(path: str | os.PathLike[str]) -> tuple[str, dict]:
    """The application id and the layout stored in a recording written by
    :func:`mrcascade.recording.write_recording`.

    Raises
    ------
    FileNotFoundError
        If `path` does not exist.
    ValueError
        If the file holds no recording store or no layout property.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such recording: {path}")
    reader = RrdReader(path)
    stores = reader.recordings()
    if not stores:
        raise ValueError(f"{path} contains no recording store")
    for chunk in reader.stream(store=stores[0]):
        if chunk.entity_path == _LAYOUT_ENTITY:
            cols = chunk.to_record_batch().to_pydict()
            if "json" in cols:
                return stores[0].application_id, json.loads(cols["json"][-1][0])
    raise ValueError(f"{path} holds no layout property (written before recordings had one? rebuild it)")


def save_scenario_blueprint(recording: str | os.PathLike[str], scenario: str, out: str | os.PathLike[str]) -> Path:
    """Write a blueprint file (``.rbl``) of `recording`'s layout with the tab of `scenario` open; opened
    beside the recording (``rerun FILE.rrd OUT.rbl``) it becomes the viewer's active blueprint.

    Raises
    ------
    KeyError
        If `scenario` is not one of the recording's scenarios; the message lists them.
    """
    application_id, layout = read_layout(recording)
    blueprint = blueprint_of(layout, active=scenario)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    blueprint.save(application_id, out)
    return out


def scenarios(recording: str | os.PathLike[str]) -> list[str]:
    """The scenarios of a recording, in tab order."""
    return [tab["scenario"] for tab in leaf_tabs(read_layout(recording)[1])]


def main(argv: list[str] | None = None) -> int:
    """``python -m mrcascade.recording_blueprint RECORDING SCENARIO OUT.rbl``: write the blueprint file;
    with only ``RECORDING``, list its scenarios."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) == 1:
        print("\n".join(scenarios(args[0])))
        return 0
    if len(args) != 3:
        print(main.__doc__, file=sys.stderr)
        return 2
    try:
        print(save_scenario_blueprint(*args))
    except (KeyError, ValueError, FileNotFoundError) as err:
        print(f"error: {err.args[0] if err.args else err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
