"""The Section 4 simulations: force tracking on the identified Hammerstein model.

The plant is the Hammerstein model (forward network, then the identified linear block), as in the paper's
Simulink study; the controllers are the cascade (triple-step law, then the inverse network) and the
open-loop inverse model (OLC-IM: the inverse network fed the desired force).  Everything runs through
:func:`~mrcascade.control.engine.simulate_closed_loop`.

An MR damper only produces force that opposes the piston's motion, and how much depends on the piston
velocity: the paper's Simulink study does not say how the piston moved.  :func:`piston_motion` moves it
with a velocity proportional to the reference, shifted earlier by a lead (so the damper's hysteresis has
flipped its force by the time the reference changes sign) and scaled so that the net travel over the run
is zero and the stroke stays inside the trained range.  :func:`achievable_band` is the force the plant
produces along that motion at the lowest and at the highest current; :func:`choose_motion` takes the lead
whose band contains the reference most often (ERRATA.md, E23).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..identification.bpnet import BPNetwork
from ..identification.linear_block import SecondOrder
from ..settings import FiveFrequencySettings, LoopSettings, MotionSettings, ReferenceSettings
from .engine import ClosedLoopResponse, simulate_closed_loop
from .lower import ControllerContext, tracking_controllers
from .triple_step import TripleStepLaw

__all__ = [
    "REFERENCE_KINDS",
    "PistonMotion",
    "achievable_band",
    "choose_motion",
    "outside_band_fraction",
    "piston_motion",
    "reference_signal",
    "run_tracking",
    "tracking_metrics",
]

REFERENCE_KINDS: tuple[str, ...] = ("sine", "composite")


# --------------------------------------------------------------------------- references


def reference_signal(spec: Mapping, t) -> np.ndarray:
    """A reference force and its first two derivatives, shape (3, n) [N, N/s, N/s^2].

    Parameters
    ----------
    spec : mapping
        ``kind: sine`` with ``amplitude_N`` [N] and ``frequency_Hz`` [Hz]: ``y* = A sin(2 pi f t)``
        (Fig. 11); or ``kind: composite`` with ``offset_N``, ``amplitude_N`` [N] and ``frequencies_Hz``
        ``[f1, f2]`` [Hz]: ``y* = y0 - A sin(2 - cos(2 pi f1 t) - cos(2 pi f2 t))`` (Fig. 12).
    t : array_like
        Time [s].
    """
    t = np.asarray(t, dtype=float)
    kind = spec.get("kind")
    if kind == "sine":
        A, w = float(spec["amplitude_N"]), 2 * math.pi * float(spec["frequency_Hz"])
        return np.vstack([A * np.sin(w * t), A * w * np.cos(w * t), -A * w * w * np.sin(w * t)])
    if kind == "composite":
        y0, A = float(spec["offset_N"]), float(spec["amplitude_N"])
        w1, w2 = (2 * math.pi * float(f) for f in spec["frequencies_Hz"])
        phi = 2.0 - np.cos(w1 * t) - np.cos(w2 * t)
        dphi = w1 * np.sin(w1 * t) + w2 * np.sin(w2 * t)
        ddphi = w1 * w1 * np.cos(w1 * t) + w2 * w2 * np.cos(w2 * t)
        return np.vstack([
            y0 - A * np.sin(phi), -A * np.cos(phi) * dphi, A * np.sin(phi) * dphi**2 - A * np.cos(phi) * ddphi,
        ])  # fmt: skip
    raise ValueError(f"reference kind must be one of {REFERENCE_KINDS}, got {kind!r}")


# --------------------------------------------------------------------------- piston motion


@dataclass(frozen=True, eq=False)
class PistonMotion:
    """Piston motion of a simulation run, at the control rate.

    Parameters
    ----------
    displacement_m : numpy.ndarray
        Displacement [m], centred on its mean.
    velocity_m_s : numpy.ndarray
        Velocity [m/s].
    lead_s : float
        How much earlier than the reference the velocity changes [s].
    negative_scale : float
        Factor on the velocity while the (shifted) reference is negative, for zero net travel [-].
    stroke_scale : float
        Factor (<= 1) applied to keep the stroke within the limit [-].
    """

    displacement_m: np.ndarray
    velocity_m_s: np.ndarray
    lead_s: float
    negative_scale: float
    stroke_scale: float

    @property
    def peak_speed_m_s(self) -> float:
        """Largest ``|v|`` [m/s]."""
        return float(np.abs(self.velocity_m_s).max())

    @property
    def stroke_m(self) -> float:
        """Largest ``|x|`` [m]."""
        return float(np.abs(self.displacement_m).max())


def piston_motion(spec: Mapping, t, *, peak_speed_m_s: float, lead_s: float, max_stroke_m: float) -> PistonMotion:
    """Velocity proportional to the reference ``lead_s`` earlier, with zero net travel.

    ``v(t) = V g(y*(t + lead)) / max y*(t + lead)`` with ``g(y) = y`` for ``y >= 0`` and ``g(y) = s y``
    for ``y < 0``, where ``s`` makes the mean velocity over the run zero (1 for a sinusoid over whole
    periods); the displacement is the running integral, centred on its mean.  If its largest magnitude
    exceeds ``max_stroke_m``, the whole motion is scaled down to that stroke.

    Parameters
    ----------
    spec : mapping
        The reference (:func:`reference_signal`).
    t : array_like
        Uniform time grid [s].
    peak_speed_m_s : float
        ``V`` [m/s], the speed at the largest positive reference.
    lead_s : float
        Lead of the velocity over the reference [s], >= 0.
    max_stroke_m : float
        Largest displacement magnitude [m] (the range the networks were trained on).
    """
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        raise ValueError("the time grid needs at least two samples")
    if not (peak_speed_m_s > 0 and max_stroke_m > 0 and lead_s >= 0):
        raise ValueError("peak_speed_m_s and max_stroke_m must be > 0 and lead_s >= 0")
    dt = float(t[1] - t[0])
    y = reference_signal(spec, t + lead_s)[0]
    pos, neg = np.clip(y, 0.0, None), np.clip(y, None, 0.0)
    if pos.max() <= 0.0 or neg.min() >= 0.0:
        raise ValueError("the reference must change sign: a damper force follows the sign of the velocity")
    scale_neg = float(pos.sum() / -neg.sum())
    v = peak_speed_m_s * (pos + scale_neg * neg) / pos.max()
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1])) * dt])
    x -= 0.5 * (x.max() + x.min())
    stroke = float(np.abs(x).max())
    stroke_scale = min(1.0, max_stroke_m / stroke) if stroke > 0 else 1.0
    return PistonMotion(x * stroke_scale, v * stroke_scale, float(lead_s), scale_neg, stroke_scale)


def achievable_band(
    forward_net: BPNetwork, linear: SecondOrder, law: TripleStepLaw, model_rate_factor: int, motion: PistonMotion, *,
    i_range_A: Sequence[float] = (0.0, 1.0), network_update: str = "delay_line",
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The plant's force along ``motion`` at the lowest and the highest current, as (low, high) [N].

    Each is the Hammerstein model's free-run force under a constant current (``i_range_A``), started at
    rest; at every sample the band is the interval between the two.
    """
    n = motion.velocity_m_s.size
    runs = [np.full(n, float(i)) for i in i_range_A]
    resp = simulate_closed_loop(
        forward_net, None, linear, law, model_rate_factor, displacement_m=np.vstack([motion.displacement_m] * 2),
        velocity_m_s=np.vstack([motion.velocity_m_s] * 2), y_ref_N=np.zeros((2, n)), current_A=np.vstack(runs),
        controller="olc_im", inverse="none", i_range_A=i_range_A, network_update=network_update,
    )  # fmt: skip
    return np.minimum(resp.y[0], resp.y[1]), np.maximum(resp.y[0], resp.y[1])


def outside_band_fraction(y_ref, low, high, mask=None) -> float:
    """Fraction [-] of the samples (``mask``) where the reference lies outside ``[low, high]``."""
    y_ref, low, high = (np.asarray(a, dtype=float) for a in (y_ref, low, high))
    out = (y_ref < low) | (y_ref > high)
    return float(out[mask].mean() if mask is not None else out.mean())


def choose_motion(
    spec: Mapping, t, forward_net: BPNetwork, linear: SecondOrder, law: TripleStepLaw, model_rate_factor: int, *,
    peak_speed_m_s: float, leads_s: Sequence[float], max_stroke_m: float, settle_s: float,
    i_range_A: Sequence[float] = (0.0, 1.0), network_update: str = "delay_line",
) -> tuple[PistonMotion, pd.DataFrame]:  # fmt: skip
    """The candidate lead whose achievable band contains the reference most often after ``settle_s``.

    Returns the chosen motion and a table of every candidate (``lead_ms``, ``outside_band_pct``,
    ``peak_speed_m_s``, ``stroke_mm``, ``chosen``); ties go to the smallest lead.
    """
    t = np.asarray(t, dtype=float)
    y = reference_signal(spec, t)[0]
    mask = t >= settle_s
    rows, motions = [], []
    for lead in leads_s:
        m = piston_motion(spec, t, peak_speed_m_s=peak_speed_m_s, lead_s=float(lead), max_stroke_m=max_stroke_m)
        lo, hi = achievable_band(forward_net, linear, law, model_rate_factor, m, i_range_A=i_range_A,
                                 network_update=network_update)  # fmt: skip
        motions.append(m)
        rows.append({
            "lead_ms": 1e3 * float(lead), "outside_band_pct": 100.0 * outside_band_fraction(y, lo, hi, mask),
            "peak_speed_m_s": m.peak_speed_m_s, "stroke_mm": 1e3 * m.stroke_m,
        })  # fmt: skip
    table = pd.DataFrame(rows)
    best = int(np.argmin(table["outside_band_pct"].to_numpy()))
    table["chosen"] = np.arange(len(table)) == best
    return motions[best], table


# --------------------------------------------------------------------------- metrics and runs


def tracking_metrics(y_ref_N, y_N, *, percent_base_N: float, mask=None) -> dict[str, float]:
    """Table 2's measures of a tracking run.

    Returns ``max_error_kN`` (largest ``|y* - y|`` [kN]), ``error_pct`` (that over ``percent_base_N``
    [%]; the paper divides by 2.5 kN) and ``mse_kN2`` (mean squared error [kN^2]) over the samples
    ``mask`` (all by default).
    """
    e = (np.asarray(y_ref_N, dtype=float) - np.asarray(y_N, dtype=float)) * 1e-3
    if mask is not None:
        e = e[mask]
    if e.size == 0:
        raise ValueError("no samples to measure")
    max_err = float(np.abs(e).max())
    return {"max_error_kN": max_err, "error_pct": 100.0 * max_err / (percent_base_N * 1e-3),
            "mse_kN2": float(np.mean(e * e))}  # fmt: skip


def run_tracking(
    forward_net: BPNetwork, inverse_net: BPNetwork, linear: SecondOrder, law: TripleStepLaw, model_rate_factor: int,
    spec: Mapping, t, motion: PistonMotion, *, controller: str, noise_N=None, i_range_A: Sequence[float] = (0.0, 1.0),
    network_update: str = "delay_line", band_limit: bool = True, observer_pole_factor: float = 2.0,
    observer: str = "model", context: ControllerContext | None = None,
) -> ClosedLoopResponse:  # fmt: skip
    """One closed-loop tracking run of ``spec`` along ``motion`` (one engine call).

    The plant starts in the steady state of the reference's initial force (the static block's previous
    output ``y*(0)``), the previous current at ``i_range_A[0]``."""
    ref = reference_signal(spec, t)
    return simulate_closed_loop(
        forward_net, inverse_net, linear, law, model_rate_factor, displacement_m=motion.displacement_m,
        velocity_m_s=motion.velocity_m_s, y_ref_N=ref[0], dy_ref_N_s=ref[1], ddy_ref_N_s2=ref[2], noise_N=noise_N,
        force0_N=float(ref[0][0]),
        controller=controller, i_range_A=i_range_A, network_update=network_update, band_limit=band_limit,
        observer_pole_factor=observer_pole_factor, observer=observer, context=context,
    )  # fmt: skip


# --------------------------------------------------------------------------- the studies

_VARIANTS: dict[str, dict] = {
    # variant -> engine options that differ from the default cascade (ERRATA.md, E22)
    "default": {},
    "exact states (no observer)": {"observer": "exact"},
    "sensor noise": {},  # noise_N from the settings
    "no band limit": {"band_limit": False},
    "networks held at the model rate": {"network_update": "hold"},
    "no error feedback (u2 = 0)": {"law": {"error_feedback": False}},  # u0 + u1 only (Section 3.2)
}


@dataclass(frozen=True)
class TrackingSetup:
    """Everything a tracking study needs besides the reference.

    Parameters
    ----------
    forward_net, inverse_net : BPNetwork
        The forward static block and the inverse network.
    linear : SecondOrder
        The identified linear block.
    law : TripleStepLaw
        The triple-step law at the control rate (``law.dt`` [s]).
    model_rate_factor : int
        Control steps per model sample [-].
    loop : LoopSettings
        Band limit, current range [A], observer pole factor of the loop.
    motion_settings : MotionSettings
        The piston motion's peak speed [m/s], stroke limit [m] and candidate leads [ms] (ERRATA.md E23).
    network_update : str
        ``delay_line`` or ``hold`` (ERRATA.md E22).
    percent_base_N : float
        Table 2's percentage base [N] (E24).
    lower_levels : mapping
        Per-controller settings (``control.lower_levels``).
    """

    forward_net: BPNetwork
    inverse_net: BPNetwork
    linear: SecondOrder
    law: TripleStepLaw
    model_rate_factor: int
    loop: LoopSettings
    motion_settings: MotionSettings
    network_update: str = "delay_line"
    percent_base_N: float = 2500.0
    lower_levels: Mapping = dataclasses.field(default_factory=dict)

    @property
    def context(self) -> ControllerContext:
        """What the controllers' parameters are built from."""
        return ControllerContext(self.law, self.engine_options["i_range_A"], 0.0, self.lower_levels)

    @property
    def engine_options(self) -> dict:
        s = self.loop
        return {"network_update": self.network_update, "band_limit": bool(s.band_limit),
                "observer_pole_factor": float(s.observer_pole_factor),
                "i_range_A": tuple(float(i) for i in s.current_range_A)}  # fmt: skip

    def motion(self, spec: Mapping, t, settle_s: float) -> tuple[PistonMotion, pd.DataFrame]:
        m = self.motion_settings
        opts = self.engine_options
        return choose_motion(
            spec, t, self.forward_net, self.linear, self.law, self.model_rate_factor,
            peak_speed_m_s=float(m.peak_speed_m_s), leads_s=[1e-3 * float(v) for v in m.leads_ms],
            max_stroke_m=float(m.max_stroke_m), settle_s=settle_s, i_range_A=opts["i_range_A"],
            network_update=opts["network_update"],
        )  # fmt: skip

    def run(self, spec: Mapping, t, motion: PistonMotion, controller: str, **overrides) -> ClosedLoopResponse:
        opts = {**self.engine_options, "context": self.context, **overrides}
        return run_tracking(self.forward_net, self.inverse_net, self.linear, self.law, self.model_rate_factor,
                            spec, t, motion, controller=controller, **opts)  # fmt: skip


@dataclass(frozen=True, eq=False)
class TrackingCase:
    """One reference tracked by one controller: its motion, band, response and measures."""

    signal: str
    controller: str
    time_s: np.ndarray
    motion: PistonMotion
    band_low_N: np.ndarray
    band_high_N: np.ndarray
    response: ClosedLoopResponse
    window: np.ndarray

    def metrics(self, percent_base_N: float, run: int = 0) -> dict[str, float]:
        """:func:`tracking_metrics` of run ``run`` over the window, plus ``outside_band_pct`` [%] and the largest
        error where the reference was inside the band, ``max_error_in_band_kN`` [kN]."""
        y_ref, y = self.response.y_ref[run], self.response.y[run]
        out = (y_ref < self.band_low_N) | (y_ref > self.band_high_N)
        row = tracking_metrics(y_ref, y, percent_base_N=percent_base_N, mask=self.window)
        inside = self.window & ~out
        row["max_error_in_band_kN"] = float(np.abs(y_ref - y)[inside].max() * 1e-3) if inside.any() else math.nan
        row["outside_band_pct"] = 100.0 * float(out[self.window].mean())
        return row

    def frame(self) -> pd.DataFrame:
        """The run as a long frame (``test_id`` = ``signal/controller``) with the motion and the band."""
        f = self.response.frame(0)
        f.insert(0, "test_id", f"{self.signal}/{self.controller}")
        f["displacement_m"] = self.motion.displacement_m
        f["velocity_m_s"] = self.motion.velocity_m_s
        f["band_low_N"] = self.band_low_N
        f["band_high_N"] = self.band_high_N
        return f


def track_reference(
    setup: TrackingSetup,
    signal: str,
    spec: Mapping,
    duration_s: float,
    settle_s: float,
    controllers: Sequence[str] = ("cascade", "olc_im"),
) -> tuple[list[TrackingCase], pd.DataFrame]:
    """Choose the motion of one reference and track it with each controller.

    Returns the cases and the motion candidates (:func:`choose_motion`) with a ``signal`` column.
    """
    t = np.arange(round(duration_s / setup.law.dt)) * setup.law.dt
    motion, candidates = setup.motion(spec, t, settle_s)
    lo, hi = achievable_band(setup.forward_net, setup.linear, setup.law, setup.model_rate_factor, motion,
                             i_range_A=setup.engine_options["i_range_A"],
                             network_update=setup.engine_options["network_update"])  # fmt: skip
    window = t >= settle_s
    cases = [TrackingCase(signal, c, t, motion, lo, hi, setup.run(spec, t, motion, c), window) for c in controllers]
    candidates.insert(0, "signal", signal)
    return cases, candidates


def variant_rows(setup: TrackingSetup, case: TrackingCase, spec: Mapping, noise_N: float, seed: int) -> list[dict]:
    """The cascade on ``case``'s reference and motion with one option changed at a time (:data:`_VARIANTS`)."""
    rows = []
    base = float(setup.percent_base_N)
    for k, (name, opts) in enumerate(_VARIANTS.items()):
        if name == "default":
            resp = case.response
        else:
            extra = dict(opts)
            law = extra.pop("law", None)
            run_setup = setup if law is None else dataclasses.replace(setup, law=dataclasses.replace(setup.law, **law))
            if name == "sensor noise":
                rng = np.random.default_rng([seed, 4, k])
                extra["noise_N"] = noise_N * rng.standard_normal(case.time_s.size)
            resp = run_setup.run(spec, case.time_s, case.motion, "cascade", **extra)
        variant = TrackingCase(case.signal, "cascade", case.time_s, case.motion, case.band_low_N, case.band_high_N,
                               resp, case.window)  # fmt: skip
        label = f"sensor noise {noise_N:g} N" if name == "sensor noise" else name
        finite = bool(np.all(np.isfinite(resp.y[0])))
        m = (
            variant.metrics(base)
            if finite
            else dict.fromkeys(
                ("max_error_kN", "error_pct", "mse_kN2", "max_error_in_band_kN", "outside_band_pct"), math.nan
            )
        )
        rows.append({"signal": case.signal, "variant": label, **m})
    return rows


# --------------------------------------------------------------------------- Table 2 and the five-frequency study

PAPER_ORDER = ("cascade", "olc_im")  # the paper's two lower levels first, then every other registered one


@dataclass(frozen=True, eq=False)
class Section4Result:
    """Table 2 (one row per reference and controller), the piston-motion candidates, the cascade's
    variants and every run's time series."""

    table2: pd.DataFrame
    motion: pd.DataFrame
    variants: pd.DataFrame
    series: pd.DataFrame


def table2_study(setup: TrackingSetup, references: Mapping[str, ReferenceSettings], ref: pd.DataFrame, noise_N: float,
                 seed: int, controllers: Sequence[str] | None = None) -> Section4Result:  # fmt: skip
    """Table 2: each reference of ``references`` (name -> reference) tracked by each controller on the
    Hammerstein model (every registered tracking controller unless ``controllers`` names some), with the
    paper's values (``ref``, :func:`~mrcascade.tables.read_reference_values`) beside the cascade and their
    ratios; the motion candidates and the cascade's variants."""
    from ..tables import reference

    controllers = tracking_controllers(PAPER_ORDER) if controllers is None else list(controllers)
    base = float(setup.percent_base_N)
    rows, candidates, variants, frames = [], [], [], []
    for signal, reference_settings in references.items():
        spec = reference_settings.spec()
        cases, cand = track_reference(setup, signal, spec, reference_settings.duration_s, reference_settings.settle_s,
                                      controllers)  # fmt: skip
        candidates.append(cand)
        for case in cases:
            row = {"signal": signal, "controller": case.controller, **case.metrics(base)}
            if case.controller == "cascade":
                paper = (("max_error_kN", "max_error"), ("error_pct", "error_pct"), ("mse_kN2", "mse"))
                row.update({f"paper_{q}": reference(ref, f"table2_{signal}_{k}") for q, k in paper})
            rows.append(row)
            frames.append(case.frame())
        cascade = [case for case in cases if case.controller == "cascade"]
        if cascade:
            variants += variant_rows(setup, cascade[0], spec, noise_N, seed)
    table = pd.DataFrame(rows)
    for q in ("max_error_kN", "mse_kN2"):
        table[f"ratio_{q}"] = table[q] / table[f"paper_{q}"]
    return Section4Result(table, pd.concat(candidates, ignore_index=True), pd.DataFrame(variants),
                          pd.concat(frames, ignore_index=True))  # fmt: skip


def five_frequency_study(setup: TrackingSetup, study: FiveFrequencySettings, record_every: int,
                         controllers: Sequence[str] | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:  # fmt: skip
    """The sinusoidal reference at each frequency of ``study``, tracked by each controller (every registered
    tracking controller by default); returns the table and the time series (every ``record_every``-th
    sample)."""
    controllers = tracking_controllers(PAPER_ORDER) if controllers is None else list(controllers)
    base = float(setup.percent_base_N)
    keep = int(record_every)
    rows, frames = [], []
    for f in study.frequencies_Hz:
        spec = {"kind": "sine", "amplitude_N": float(study.amplitude_N), "frequency_Hz": float(f)}
        cases, cand = track_reference(setup, f"sine_{f:g}Hz", spec, study.cycles / f, study.settle_cycles / f,
                                      controllers)  # fmt: skip
        chosen = cand[cand["chosen"]].iloc[0]
        for case in cases:
            rows.append({"frequency_Hz": float(f), "controller": case.controller, **case.metrics(base),
                         "lead_ms": chosen["lead_ms"], "peak_speed_m_s": case.motion.peak_speed_m_s,
                         "stroke_mm": 1e3 * case.motion.stroke_m})  # fmt: skip
            frames.append(case.frame().iloc[::keep])
    return pd.DataFrame(rows), pd.concat(frames, ignore_index=True)
