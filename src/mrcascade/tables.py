"""Tables of the replication: computed from pipeline outputs, written as CSV and Markdown.

Every number in a table is computed here from data the pipeline produced;
the paper's and the literature's numbers are read from
``resources/reference_values.csv`` and printed beside ours, never used to
compute anything.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pandas as pd

from .data import DamperData, atomic_write
from .metrics import nrmse
from .protocol import sine_amplitude_m
from .signals import sine_stroke
from .testbed.calibration import excitations_from_measured
from .testbed.rig import Testbed

FLOAT_FORMAT = "%.6g"


def read_reference_values(path: str | os.PathLike) -> pd.DataFrame:
    """The paper's and literature's numbers, indexed by ``id``."""
    ref = pd.read_csv(path)
    required = {"id", "source", "location", "quantity", "unit", "value"}
    missing = required - set(ref.columns)
    if missing:
        raise ValueError(f"{path}: missing column(s) {sorted(missing)}")
    if ref["id"].duplicated().any():
        raise ValueError(f"{path}: duplicated id(s) {sorted(ref.loc[ref['id'].duplicated(), 'id'])}")
    return ref.set_index("id")


def reference(ref: pd.DataFrame, key: str) -> float:
    """One reference value, NaN when the reference file has no such row."""
    return float(ref.loc[key, "value"]) if key in ref.index else math.nan


def to_markdown(df: pd.DataFrame, title: str | None = None, notes: str | None = None) -> str:
    """A GitHub-flavoured Markdown table with the same number formatting as the CSV."""

    def fmt(v) -> str:
        if isinstance(v, float | np.floating):
            return "" if math.isnan(v) else FLOAT_FORMAT % v
        return str(v)

    lines = []
    if title:
        lines += [f"# {title}", ""]
    lines.append("| " + " | ".join(map(str, df.columns)) + " |")
    lines.append("|" + "|".join(" --- " for _ in df.columns) + "|")
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(fmt(v) for v in row) + " |")
    if notes:
        lines += ["", notes]
    return "\n".join(lines) + "\n"


def write_table(
    df: pd.DataFrame, csv_path: str | os.PathLike, md_path: str | os.PathLike | None = None,
    title: str | None = None, notes: str | None = None,
) -> None:  # fmt: skip
    """Write ``df`` as CSV (fixed float format) and optionally Markdown, each atomically."""
    with atomic_write(csv_path) as tmp:
        df.to_csv(tmp, index=False, float_format=FLOAT_FORMAT, lineterminator="\n")
    if md_path is not None:
        with atomic_write(md_path) as tmp:
            tmp.write_text(to_markdown(df, title, notes))


# --------------------------------------------------------------------------- Table 1


def sine_fit(t: np.ndarray, x: np.ndarray, frequency_Hz: float) -> float:
    """Amplitude of the least-squares fit ``a sin(wt) + b cos(wt) + c`` to ``x`` (unit of ``x``)."""
    w = 2 * math.pi * frequency_Hz
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, x, rcond=None)
    return float(math.hypot(a, b))


def table1(room: DamperData, ref: pd.DataFrame, ramp_cycles: float) -> pd.DataFrame:
    """Per stroke frequency: amplitude and maximum piston speed measured on the generated
    sinusoidal tests after their ramp-in (median over the currents), beside Table 1.

    ``amplitude_mm``: half the peak-to-peak measured (encoder) displacement.
    ``max_speed_m_s``: largest |measured velocity|, the filtered derivative of
    the encoder, as the rig reports it (encoder steps add a few mm/s of ripple).
    ``fitted_speed_m_s``: ``2 pi f`` times the amplitude of a sine fitted to the
    measured displacement, the speed of the stroke itself.
    """
    sine = room.frame[room.frame["kind"] == "sine"]
    rows = []
    for f, group in sine.groupby("frequency_Hz", sort=True):
        amps, speeds, fitted = [], [], []
        for _, test in group.groupby("test_id", sort=False):
            test = test[test["time_s"] >= ramp_cycles / f]
            t, x = test["time_s"].to_numpy(), test["displacement_m"].to_numpy()
            amps.append(0.5 * (x.max() - x.min()) * 1e3)
            speeds.append(np.abs(test["velocity_m_s"].to_numpy()).max())
            fitted.append(2 * math.pi * f * sine_fit(t, x, f))
        key = f"f{f:.2f}"
        rows.append(
            {
                "frequency_Hz": f,
                "amplitude_mm": float(np.median(amps)),
                "amplitude_mm_paper": reference(ref, f"table1_amplitude_{key}"),
                "max_speed_m_s": float(np.median(speeds)),
                "fitted_speed_m_s": float(np.median(fitted)),
                "max_speed_m_s_paper": reference(ref, f"table1_speed_{key}"),
                "tests": len(amps),
            }
        )
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- measured validation


def measured_validation(testbed: Testbed, data: DamperData, calibration_files: list[str]) -> pd.DataFrame:
    """Free-run NRMSE of the testbed's force on every measured file (whole records)."""
    calibrated = {Path(f).name for f in calibration_files}
    excitations = excitations_from_measured(data)
    sim = testbed.respond(excitations).frame
    rows = []
    for exc in excitations:
        model = sim.loc[sim["test_id"] == exc.test_id, "force_true_N"].to_numpy()
        measured = data.test(exc.test_id)["force_N"].to_numpy()
        rows.append(
            {
                "file": f"{exc.test_id}.txt",
                "amplitude_mm": exc.meta["amplitude_m"] * 1e3,
                "frequency_Hz": exc.meta["frequency_Hz"],
                "current_A": exc.meta["current_level_A"],
                "nrmse_testbed": nrmse(model, measured),
                "in_calibration": f"{exc.test_id}.txt" in calibrated,
            }
        )
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- testbed characteristics


def _last_cycle_peaks(testbed: Testbed, cfg: dict, temperature_C: float) -> tuple[float, float]:
    f = cfg["frequency_Hz"]
    amp = sine_amplitude_m(f, cfg["peak_speed_m_s"], None)
    exc = sine_stroke("characteristic", f, amp, cfg["current_A"], cfg["cycles"], testbed.sensors.rate_Hz)
    frame = testbed.respond([exc], temperature_C).frame
    last = frame[frame["time_s"] >= frame["time_s"].iloc[-1] - 1.0 / f]
    force = last["force_true_N"].to_numpy()
    return float(force.max()), float(force.min())


def testbed_characteristics(
    testbed: Testbed, heating: dict, room: DamperData, cfg: dict, ref: pd.DataFrame
) -> pd.DataFrame:
    """Operating-point figures of the calibrated testbed beside the paper and the literature.

    ``heating`` is the hot state written by the heating rule (``final_temperature_C``...).
    Peak forces are noise-free, over the last stroke cycle, each test starting at
    the stated temperature; force drops are relative falls of the positive peak.
    """
    f, v, i = cfg["frequency_Hz"], cfg["peak_speed_m_s"], cfg["current_A"]
    T_room = testbed.thermal.ambient_C
    T_hot = float(heating["final_temperature_C"])
    T_ref = float(cfg["hot_reference_C"])
    room_pos, room_neg = _last_cycle_peaks(testbed, cfg, T_room)
    hot_pos, _ = _last_cycle_peaks(testbed, cfg, T_hot)
    ref_pos, _ = _last_cycle_peaks(testbed, cfg, T_ref)
    generated = room.frame[
        (room.frame["kind"] == "sine")
        & np.isclose(room.frame["frequency_Hz"], f)
        & np.isclose(room.frame["current_level_A"], i)
    ]
    at = f"{v:g} m/s ({f:g} Hz), {i:g} A"
    peak_ref = reference(ref, "remark3_peak_force")
    rows = [
        ("peak force, positive", at + ", room", "N", room_pos, peak_ref, "paper: Remark 3, Fig. 2"),
        ("peak force, negative", at + ", room", "N", room_neg, -peak_ref, "paper: Remark 3, Fig. 2"),
        ("peak |measured force| in the generated data", at + ", room", "N",
         float(np.abs(generated["force_N"]).max()) if len(generated) else math.nan, math.nan, "sensor noise included"),
        ("temperature after heating", f"{heating['current_A']:g} A for {heating['duration_s']:g} s", "degC",
         T_hot, math.nan, "paper: 'felt by touch', not measured"),
        ("force drop when hot", at + f", {T_hot:.1f} degC", "-", 1 - hot_pos / room_pos, math.nan, ""),
        ("force drop at the literature temperature", at + f", {T_ref:g} degC", "-", 1 - ref_pos / room_pos,
         reference(ref, "lit_force_drop_125C"), "Kariganaur, Kumar, Arun 2022: about 66 %"),
    ]  # fmt: skip
    return pd.DataFrame(rows, columns=["quantity", "condition", "unit", "ours", "reference", "reference_source"])


def linear_block(ident, truth, ref: pd.DataFrame) -> pd.DataFrame:
    """The identified linear block beside the paper's G(s) and the testbed's true force dynamics.

    ``ident`` is a :class:`~mrcascade.identification.linear_block.LinearBlockIdentification`,
    ``truth`` the testbed's :class:`~mrcascade.testbed.params.ForceDynamicsParams`.  Columns:
    ``numerator`` [1/s^2], ``den_s1`` [1/s], ``den_s0`` [1/s^2] of ``num / (s^2 + den_s1 s + den_s0)``;
    ``natural_frequency_rad_s``, ``damping_ratio``, ``dc_gain``; the paper's state-space form (2)
    built with python-control, ``x1' = x2, x2' = ss_a x1 + ss_b x2 + u, y = ss_c x1``; and the
    relative errors of ``wn`` and ``zeta`` against the testbed's true values.
    """
    from .identification.linear_block import SecondOrder

    num, s1, s0 = (reference(ref, k) for k in ("eq1_numerator", "eq1_den_s1", "eq1_den_s0"))
    paper = SecondOrder(math.sqrt(s0), s1 / (2 * math.sqrt(s0)), num / s0)
    models = [
        ("paper, Eq. (1)", paper),
        ("testbed (true)", SecondOrder(truth.natural_frequency_rad_s, truth.damping_ratio, truth.dc_gain)),
        ("ARX order 2, ZOH inverse", ident.arx_second_order),
        ("output error, order 2 (used)", ident.model),
    ]
    rows = []
    for name, m in models:
        ss = m.paper_state_space()
        A, C = np.asarray(ss.A), np.asarray(ss.C)
        rows.append({
            "model": name, "numerator": float(C[0, 0]), "den_s1": float(-A[1, 1]), "den_s0": float(-A[1, 0]),
            "natural_frequency_rad_s": m.natural_frequency_rad_s, "damping_ratio": m.damping_ratio,
            "dc_gain": m.dc_gain, "ss_a": float(A[1, 0]), "ss_b": float(A[1, 1]), "ss_c": float(C[0, 0]),
            "wn_rel_error_vs_testbed": m.natural_frequency_rad_s / truth.natural_frequency_rad_s - 1,
            "zeta_rel_error_vs_testbed": m.damping_ratio / truth.damping_ratio - 1,
        })  # fmt: skip
    return pd.DataFrame(rows)


def linear_block_orders(ident) -> pd.DataFrame:
    """ARX order trial: errors on the test legs [N], free-run fit [%] and AIC (dimensionless)."""
    best = ident.preferred_order
    return pd.DataFrame([{
        "order": tr.order, "n_parameters": tr.model.n_parameters, "one_step_rmse_N": tr.one_step_rmse_N,
        "free_run_rmse_N": tr.free_run_rmse_N, "fit_percent": tr.fit_percent, "aic": tr.aic,
        "preferred": tr.order == best,
    } for tr in ident.trials])  # fmt: skip


def hammerstein_nrmse(model, frame: pd.DataFrame) -> pd.DataFrame:
    """One-step and free-run NRMSE (dimensionless) of a Hammerstein model on every test of ``frame``.

    One step: the network on the measured previous force, then the linear block; free run: the
    network on its own previous output, then the linear block.  Column ``file`` is ``{test_id}.txt``.
    """
    from .identification.features import forward_features
    from .identification.hammerstein import sample_time, segment_starts

    ids = frame["test_id"].to_numpy()
    one = model.linear.response(model.static.predict(forward_features(frame)), sample_time(frame), segment_starts(ids))
    free = model.simulate(frame).force_N
    y = frame["force_N"].to_numpy()
    rows = [{"file": f"{tid}.txt", "nrmse_hammerstein_one_step": nrmse(one[idx], y[idx]),
             "nrmse_hammerstein_free_run": nrmse(free[idx], y[idx])}
            for tid, idx in frame.groupby("test_id", sort=False).indices.items()]  # fmt: skip
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- paper against us


_AGGREGATES = ("value", "max", "min")
KINDS = ("measured", "by_construction", "erratum")


def read_comparison_map(path: str | os.PathLike) -> pd.DataFrame:
    """The map from each paper number (``id`` of the reference values) to the cell of our tables that
    answers it: ``table`` (a file in ``results/tables``), ``query`` (a pandas query selecting the
    rows), ``column``, ``aggregate`` (``value``: exactly one row; ``max`` or ``min`` over the rows),
    ``kind`` (``measured``: a result; ``by_construction``: agreement put in, e.g. a protocol setting or
    a coefficient the testbed is built on; ``erratum``: a printed value the paper contradicts), ``band``
    and ``tolerance_factor`` (the band ``paper / f <= ours <= paper f``)."""
    cmap = pd.read_csv(path, keep_default_na=False)
    required = {"id", "table", "query", "column", "aggregate", "kind", "band", "tolerance_factor"}
    missing = required - set(cmap.columns)
    if missing:
        raise ValueError(f"{path}: missing column(s) {sorted(missing)}")
    bad = cmap.loc[~cmap["aggregate"].isin(_AGGREGATES), "id"].tolist()
    if bad:
        raise ValueError(f"{path}: column 'aggregate' must be one of {_AGGREGATES} (rows {bad})")
    bad = cmap.loc[~cmap["kind"].isin(KINDS), "id"].tolist()
    if bad:
        raise ValueError(f"{path}: column 'kind' must be one of {KINDS} (rows {bad})")
    bad = cmap.loc[~cmap["band"].isin(("factor", "upper_bound")), "id"].tolist()
    if bad:
        raise ValueError(f"{path}: column 'band' must be factor or upper_bound (rows {bad})")
    factors = pd.to_numeric(cmap["tolerance_factor"], errors="coerce")
    if factors.isna().any() or (factors < 1).any():
        raise ValueError(f"{path}: column 'tolerance_factor' must be a number >= 1")
    if cmap["id"].duplicated().any():
        raise ValueError(f"{path}: duplicated id(s) {sorted(cmap.loc[cmap['id'].duplicated(), 'id'])}")
    return cmap.assign(tolerance_factor=factors)


def _within(ratio: float, band: str, f: float) -> bool:
    low = 0.0 if band == "upper_bound" else 1.0 / f
    return bool(math.isfinite(ratio) and low <= ratio <= f)


def paper_comparison(ref: pd.DataFrame, cmap: pd.DataFrame, table_dir: str | os.PathLike) -> pd.DataFrame:
    """One row per paper number: ``id, source, quantity, unit, paper, ours, ratio, measure, kind, band,
    tolerance_factor, within_tolerance, within_2x, within_3x, table, note``; ``ours`` read from the mapped
    cell of our tables, NaN where the query selects no row (the configuration did not produce that case);
    ``measure``: the column of our table it is read from; ``within_Nx``: ``paper / N <= ours <= paper N``
    (``ours <= paper N`` for an upper bound)."""
    rows, cache = [], {}
    for m in cmap.itertuples(index=False):
        if m.id not in ref.index:
            raise ValueError(f"comparison map: id {m.id!r} is not in the reference values")
        path = Path(table_dir) / m.table
        if path not in cache:
            cache[path] = pd.read_csv(path)
        sel = cache[path].query(m.query)
        if m.column not in sel.columns:
            raise ValueError(f"{path}: no column {m.column!r} (comparison map, id {m.id})")
        if m.aggregate == "value" and len(sel) > 1:
            raise ValueError(f"{path}: query {m.query!r} selects {len(sel)} rows, expected 1 (id {m.id})")
        vals = sel[m.column].astype(float)
        if sel.empty:  # the configuration did not produce this case (e.g. a reduced protocol): not compared
            ours = math.nan
        else:
            ours = float(vals.iloc[0] if m.aggregate == "value" else getattr(vals, m.aggregate)())
        r = ref.loc[m.id]
        paper = float(r["value"])
        ratio = ours / paper if paper != 0 else math.nan
        f = float(m.tolerance_factor)
        rows.append({
            "id": m.id, "source": r["location"], "quantity": r["quantity"], "unit": r["unit"], "paper": paper,
            "ours": ours, "ratio": ratio, "measure": m.column, "kind": m.kind, "band": m.band, "tolerance_factor": f,
            "within_tolerance": _within(ratio, m.band, f), "within_2x": _within(ratio, m.band, 2.0),
            "within_3x": _within(ratio, m.band, 3.0), "table": m.table, "note": getattr(m, "note", ""),
        })  # fmt: skip
    return pd.DataFrame(rows)
