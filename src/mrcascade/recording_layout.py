"""The layout of a recording as plain data: one tab per scenario, in each one view per quantity.

:func:`build_layout` turns the series a recording holds into tabs (a scenario is a test id without its last
``/`` part, e.g. ``room/sine`` of ``room/sine/cascade``), views (a configured channel group, or a channel the
configuration does not name, hidden at first) and the label, colour and width of every line.  Units come
from one channel -> unit mapping, and :func:`check_views` refuses a view that would mix two.  No rerun
import: the configuration checks use this module too.  See ``docs/recording.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence

import numpy as np

__all__ = [
    "MAX_TABS",
    "NOTES_ROOT",
    "build_layout",
    "check_views",
    "find_tab",
    "leaf_tabs",
    "notes_markdown",
    "split_test_id",
]

MAX_TABS = 12
"""Above this many scenarios the tabs are grouped by the scenario id up to its last ``_`` (two levels)."""

NOTES_ROOT = "_scenarios"
"""Entity folder of the scenario notes (one text document per scenario, ``/_scenarios/{scenario}``)."""

# Line colours on the viewer's dark background, by run (controller) or by channel in order of appearance.
PALETTE = ((78, 161, 255), (255, 159, 64), (80, 200, 120), (240, 84, 84), (186, 128, 255),
           (236, 200, 64), (64, 208, 208), (255, 128, 192), (160, 160, 96), (176, 120, 80))  # fmt: skip
SHARED_COLORS = ((235, 235, 235), (150, 150, 150))  # lines drawn once (the same in every run): white, then grey
SECONDARY_WHITE = (0.0, 0.5, 0.7)  # share of white in a run's 1st, 2nd, 3rd channel of one view
WIDTHS = (1.5, 1.0, 1.0)

# The legend sits right of the data: a view's time axis runs on past the data by the legend's estimated
# width, from the view's plotting width (a 1600 px window less the blueprint panel and the notes column,
# shared by the grid's columns, less the value axis) and a width per character of the longest label.
_PLOT_PX = 1040.0
_AXIS_PX = 70.0
_CHAR_PX = 7.0
_LEGEND_PX = 40.0
_MAX_LEGEND_PAD = 0.6
_VALUE_MARGIN = 0.04


def split_test_id(test_id: str) -> tuple[str, str]:
    """``(scenario, run)`` of a test id: ``room/sine/cascade`` -> ``("room/sine", "cascade")``; an id without
    ``/`` is a scenario of one run, ``""``."""
    scenario, sep, run = test_id.rpartition("/")
    return (scenario, run) if sep else (test_id, "")


def check_views(views: Mapping[str, Sequence[str]], units: Mapping[str, str], where: str = "views") -> None:
    """Refuse views that name a channel without a unit, mix two units or share a channel.

    Raises
    ------
    TypeError
        If a view's channels are a bare string instead of a list.
    ValueError
        If a channel has no entry in `units`, the channels of a view have different units, or a channel is in
        two views.  The message names `where`, the view and the channels.
    """
    seen: dict[str, str] = {}
    for title, cols in views.items():
        if isinstance(cols, str):
            raise TypeError(f"{where}: view {title!r}: channels must be a list of column names, got the string "
                            f"{cols!r}")  # fmt: skip
        missing = [c for c in cols if c not in units]
        if missing:
            raise ValueError(f"{where}: view {title!r} names {missing}, which have no unit")
        found = sorted({units[c] for c in cols})
        if len(found) > 1:
            by_unit = {u: [c for c in cols if units[c] == u] for u in found}
            raise ValueError(f"{where}: view {title!r} mixes units: {by_unit}")
        for c in cols:
            if c in seen:
                raise ValueError(f"{where}: channel {c!r} is in the views {seen[c]!r} and {title!r}")
            seen[c] = title


def build_layout(
    series: Mapping[tuple[str, str], tuple[np.ndarray, np.ndarray]],
    *,
    tests: Sequence[str],
    channels: Sequence[str],
    units: Mapping[str, str],
    views: Mapping[str, Sequence[str]],
    escape: Callable[[str], str],
    timeline: str,
) -> dict:
    """The layout of the recording of `series` (plain data, JSON-ready).

    Parameters
    ----------
    series : Mapping[tuple[str, str], tuple[numpy.ndarray, numpy.ndarray]]
        ``{(test_id, channel): (time_ns, values)}``, the series the recording holds.
    tests, channels : Sequence[str]
        Test ids and channels in the order to show them (scenarios, runs and unnamed channels keep it).
    units : Mapping[str, str]
        Channel -> unit; every channel of `series` needs one.
    views : Mapping[str, Sequence[str]]
        Quantity title -> channels (one unit, :func:`check_views`).  Channels absent from `series` are
        skipped; a channel that no view names gets a view of its own, hidden at first.
    escape : Callable[[str], str]
        Escapes an entity-path part (``rerun.escape_entity_path_part``): a series is at the entity
        ``/{test_id}/{channel}``, the notes of a scenario at ``/_scenarios/{scenario}``, each part escaped.
    timeline : str
        The timeline the series are on.

    Returns
    -------
    dict
        ``{"timeline", "tabs"}``.  A tab is ``{"name", "scenario", "tests", "runs", "notes", "overlap",
        "shared", "columns", "views"}``, or a group ``{"name", "tabs"}`` of them; a view ``{"name", "quantity",
        "unit", "visible", "legend", "range_s", "range_y", "primary", "lighter", "series"}``; a line
        ``{"entity", "test", "channel", "run", "label", "color", "width"}``.

    Raises
    ------
    TypeError, ValueError
        If the views break :func:`check_views` or a channel of `series` has no unit.
    """
    check_views(views, units)
    missing = sorted({ch for _, ch in series} - set(units))
    if missing:
        raise ValueError(f"no unit for the channel(s) {missing}: every recorded channel needs one")
    recorded = {t for t, _ in series}
    scenarios: dict[str, list[str]] = {}
    for test_id in (t for t in tests if t in recorded):
        scenarios.setdefault(split_test_id(test_id)[0], []).append(test_id)
    named = {c for cols in views.values() for c in cols}
    groups = [(title, list(cols), True) for title, cols in views.items()]
    groups += [(ch, [ch], False) for ch in channels if ch not in named]
    context = {"series": series, "units": units, "escape": escape,
               "run_labels": list(dict.fromkeys(split_test_id(t)[1] for t in tests if t in recorded))}  # fmt: skip
    tabs = [_tab(name, runs, groups, context) for name, runs in scenarios.items()]
    return {"timeline": timeline, "tabs": _group_tabs(tabs)}


def _tab(scenario: str, tests: list[str], groups: list, context: dict) -> dict:
    """One scenario: the channels that are the same in every run, then its views in configuration order."""
    series = context["series"]
    spans = [_span(series, t) for t in tests]
    overlap = len(tests) > 1 and max(s[0] for s in spans) < min(s[1] for s in spans)
    present = [(title, [c for c in cols if any((t, c) in series for t in tests)], visible)
               for title, cols, visible in groups]  # fmt: skip
    present = [g for g in present if g[1]]
    shared = [c for _, cols, _ in present for c in cols if overlap and _same_in_every_run(series, tests, c)]
    columns = grid_columns(sum(visible for *_, visible in present))
    views = [_view(title, cols, tests, shared, overlap, visible, columns, context)
             for title, cols, visible in present]  # fmt: skip
    return {"name": scenario, "scenario": scenario, "tests": tests, "runs": [split_test_id(t)[1] for t in tests],
            "notes": f"/{NOTES_ROOT}/{context['escape'](scenario)}", "overlap": overlap, "shared": shared,
            "columns": columns, "views": views}  # fmt: skip


def _view(title: str, cols: list[str], tests: list[str], shared: list[str], overlap: bool, visible: bool,
          columns: int, context: dict) -> dict:  # fmt: skip
    """The lines of one view: a shared channel once (white, then grey); the others once per run, in the run's
    colour (lighter and thinner for its 2nd and 3rd channel, whose legend entry is the part of the channel
    name that tells it from the first, e.g. ``desired`` of ``force_desired_N`` beside ``force_N``) or, where
    the runs do not overlap in time, in the channel's colour."""
    series, run_labels = context["series"], context["run_labels"]
    lines = [_line(context, tests[0], ch, "", ch, SHARED_COLORS[min(k, 1)], WIDTHS[0])
             for k, ch in enumerate(c for c in cols if c in shared)]  # fmt: skip
    own = [c for c in cols if c not in shared]
    short = _distinct_parts(own)
    for k, ch in enumerate(own):
        for test_id in (t for t in tests if (t, ch) in series):
            run = split_test_id(test_id)[1]
            if overlap:
                label = run if k == 0 else short[k]
                color = _mix(PALETTE[run_labels.index(run) % len(PALETTE)], SECONDARY_WHITE[min(k, 2)])
                lines.append(_line(context, test_id, ch, run, label, color, WIDTHS[min(k, 2)]))
            else:
                lines.append(_line(context, test_id, ch, run, ch, PALETTE[cols.index(ch) % len(PALETTE)], WIDTHS[0]))
    t0 = min(int(series[(line["test"], line["channel"])][0][0]) for line in lines) / 1e9
    t1 = max(int(series[(line["test"], line["channel"])][0][-1]) for line in lines) / 1e9
    labels = list(dict.fromkeys(line["label"] for line in lines))
    legend = len(labels) > 1
    pad = _legend_pad(labels, columns) if legend else 0.0
    unit = context["units"][cols[0]]
    values = [series[(line["test"], line["channel"])][1] for line in lines]
    lighter = {short[k]: ch for k, ch in enumerate(own) if k and overlap}
    return {"name": f"{title} ({unit})", "quantity": title, "unit": unit, "visible": visible, "legend": legend,
            "range_s": [t0, t1 + (t1 - t0) * pad], "range_y": _value_range(values), "primary": own[0] if own else "",
            "lighter": lighter, "series": lines}  # fmt: skip


def _line(context: dict, test_id: str, channel: str, run: str, label: str, color, width: float) -> dict:
    escape = context["escape"]
    return {"entity": f"/{escape(test_id)}/{escape(channel)}", "test": test_id, "channel": channel, "run": run,
            "label": label, "color": [int(c) for c in color], "width": float(width)}  # fmt: skip


def _span(series, test_id: str) -> tuple[int, int]:
    times = [tv[0] for (t, _), tv in series.items() if t == test_id]
    return min(int(t[0]) for t in times), max(int(t[-1]) for t in times)


def _same_in_every_run(series, tests: list[str], channel: str) -> bool:
    if any((t, channel) not in series for t in tests):
        return False
    t_ref, v_ref = series[(tests[0], channel)]
    return all(np.array_equal(series[(t, channel)][0], t_ref) and np.array_equal(series[(t, channel)][1], v_ref)
               for t in tests[1:])  # fmt: skip


def _mix(color: Sequence[int], white: float) -> tuple[int, ...]:
    return tuple(round(c + (255 - c) * white) for c in color)


def _distinct_parts(channels: list[str]) -> list[str]:
    """What is left of each name without the ``_``-separated words all of `channels` start and end with
    (``force_N``, ``force_desired_N`` -> ``""``, ``desired``); the names themselves where two would be alike."""
    if len(channels) < 2:
        return list(channels)
    words = [c.split("_") for c in channels]
    head = 0
    while all(len(w) > head for w in words) and len({w[head] for w in words}) == 1:
        head += 1
    tail = 0
    while all(len(w) > head + tail for w in words) and len({w[-1 - tail] for w in words}) == 1:
        tail += 1
    parts = ["_".join(w[head : len(w) - tail]) for w in words]
    return parts if len(set(parts)) == len(parts) else list(channels)


def _value_range(values: list[np.ndarray]) -> list[float] | None:
    """The value axis: the data's range widened to multiples of the power of ten below its span, so that the
    viewer (whose ticks are powers of ten) labels at least the two ends; None without finite data."""
    finite = [v[np.isfinite(v)] for v in values]
    finite = [v for v in finite if v.size]
    if not finite:
        return None
    lo, hi = min(float(v.min()) for v in finite), max(float(v.max()) for v in finite)
    if hi - lo <= 0:
        half = abs(hi) * 0.1 or 1.0
        lo, hi = lo - half, hi + half
    step = 10.0 ** math.floor(math.log10(hi - lo))
    lo, hi = math.floor(lo / step) * step, math.ceil(hi / step) * step
    margin = _VALUE_MARGIN * (hi - lo)  # the end labels inside the plot
    return [lo - margin, hi + margin]


def grid_columns(visible_views: int) -> int:
    """Columns of a tab's grid of views: one for up to two views, two for up to eight, else three."""
    return 1 if visible_views <= 2 else 2 if visible_views <= 8 else 3


def _legend_pad(labels: list[str], columns: int) -> float:
    """How far past the data the time axis runs, as a share of the data's duration, to hold the legend."""
    legend = _LEGEND_PX + _CHAR_PX * max(len(s) for s in labels)
    plot = _PLOT_PX / columns - _AXIS_PX
    return min(_MAX_LEGEND_PAD, legend / max(plot - legend, 1.0))


def _group_tabs(tabs: list[dict]) -> list[dict]:
    """Tabs as they are, or (above :data:`MAX_TABS`) grouped by the scenario id up to its last ``_``, when
    that gives more than one group and fewer groups than tabs; a tab alone in its group stays ungrouped."""
    if len(tabs) <= MAX_TABS:
        return tabs
    groups: dict[str, list[dict]] = {}
    for tab in tabs:
        groups.setdefault(tab["scenario"].rpartition("_")[0] or tab["scenario"], []).append(tab)
    if not 1 < len(groups) < len(tabs):
        return tabs
    out = []
    for key, members in groups.items():
        if len(members) == 1:
            out.append(members[0])
            continue
        for tab in members:
            tab["name"] = tab["scenario"].removeprefix(key).lstrip("_") or tab["scenario"]
        out.append({"name": key, "tabs": members})
    return out


def leaf_tabs(layout: Mapping) -> Iterator[dict]:
    """Every scenario tab of `layout`, in order (groups flattened)."""
    for tab in layout["tabs"]:
        yield from tab["tabs"] if "tabs" in tab else (tab,)


def find_tab(layout: Mapping, scenario: str) -> list[int]:
    """The tab indices, outer level first, of the tab of `scenario`.

    Raises
    ------
    KeyError
        If no tab shows `scenario`; the message lists the scenarios.
    """
    for i, tab in enumerate(layout["tabs"]):
        if tab.get("scenario") == scenario:
            return [i]
        for j, leaf in enumerate(tab.get("tabs", ())):
            if leaf["scenario"] == scenario:
                return [i, j]
    names = ", ".join(leaf["scenario"] for leaf in leaf_tabs(layout))
    raise KeyError(f"no scenario {scenario!r}; the scenarios are: {names}")


def notes_markdown(tab: Mapping, conditions: Mapping[str, Mapping[str, object]], units: Mapping[str, str]) -> str:
    """The text of a scenario's notes panel: its runs, test conditions, lines drawn once, hidden views."""
    runs = [r for r in tab["runs"] if r]
    text = [f"### {tab['scenario']}", ""]
    if runs and tab["overlap"]:
        text += [f"**Runs** ({len(runs)}, colours as in the legends): " + ", ".join(runs), ""]
    elif runs:
        text += [f"**Parts** ({len(runs)}, one after another in time, coloured by channel): " + ", ".join(runs), ""]
    rows = _condition_rows(tab["tests"], conditions, units)
    if rows:
        text += ["**Test conditions**", "", *rows, ""]
    if tab["shared"]:
        text += ["**Drawn once** (the same in every run): " + ", ".join(tab["shared"]), ""]
    for view in (v for v in tab["views"] if v["lighter"]):
        lighter = ", ".join(f"{ch} (legend: {label})" for label, ch in view["lighter"].items())
        text += [f"**{view['name']}**: a run's colour is {view['primary']}; lighter, thinner: {lighter}", ""]
    hidden = [v["name"] for v in tab["views"] if not v["visible"]]
    if hidden:
        text += ["**Hidden views** (the eye icon in the blueprint panel shows one): " + ", ".join(hidden), ""]
    return "\n".join(text)


def _condition_rows(tests: list[str], conditions: Mapping, units: Mapping[str, str]) -> list[str]:
    """A Markdown table of the test conditions: one value column, or one column per run where they differ."""
    names = list(dict.fromkeys(c for t in tests for c in conditions.get(t, {})))
    if not names:
        return []
    values = [[_format(conditions.get(t, {}).get(c), units.get(c, "")) for t in tests] for c in names]
    if all(len(set(v)) == 1 for v in values):
        return [
            "| column | value |",
            "| --- | --- |",
            *(f"| {c} | {v[0]} |" for c, v in zip(names, values, strict=True)),
        ]
    head = [split_test_id(t)[1] or t for t in tests]
    return [f"| column | {' | '.join(head)} |", "|" + " --- |" * (len(head) + 1),
            *(f"| {c} | {' | '.join(v)} |" for c, v in zip(names, values, strict=True))]  # fmt: skip


def _format(value: object, unit: str) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.6g} {unit}".strip()
    return f"{value} {unit}".strip() if not isinstance(value, str) else value
