"""The sections of the configuration as frozen dataclasses (field names are the config keys), and the views a
computation reads: a view holds exactly the keys a rule's params carry (its rerun triggers)."""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field

from ..testbed.params import (
    DamperParams,
    DriverParams,
    ForceDynamicsParams,
    IntegrationParams,
    SensorParams,
    ThermalParams,
)
from .builder import as_params

# Subsections that a science module types itself, from this mapping (its ``from_mapping``), are kept as
# mappings here so that reading the configuration imports no solver: Levenberg-Marquardt settings
# (mrcascade.identification.lm.Numbers), the law's and the SMC's gains, the seat and the vehicle.
Numbers = Mapping[str, typing.Any]


@dataclass(frozen=True)
class MeasuredSettings:
    calibration_dir: str
    validation_dir: str
    pattern: str


@dataclass(frozen=True)
class TestbedSettings:
    damper: DamperParams
    driver: DriverParams
    force_dynamics: ForceDynamicsParams
    thermal: ThermalParams
    sensors: SensorParams
    integration: IntegrationParams


@dataclass(frozen=True)
class SineProtocol:
    frequencies_Hz: tuple[float, ...]
    peak_speeds_m_s: tuple[float, ...]
    amplitude_mm: float | None
    currents_A: tuple[float, ...]
    cycles: float
    ramp_cycles: float

    @property
    def test_ids(self) -> set[str]:
        """The ids of the sinusoidal tests (:func:`mrcascade.protocol.sine_test_id`)."""
        return {f"sine_f{f:.2f}Hz_i{i:.2f}A" for f in self.frequencies_Hz for i in self.currents_A}

    @property
    def speeds_m_s(self) -> tuple[float, ...]:
        """The peak speed of each frequency's tests [m/s] (with a fixed amplitude: ``2 pi f a``)."""
        if self.amplitude_mm is None:
            return self.peak_speeds_m_s
        return tuple(2 * math.pi * f * self.amplitude_mm * 1e-3 for f in self.frequencies_Hz)


@dataclass(frozen=True)
class CurrentStepsProtocol:
    speeds_m_s: tuple[float, ...]
    amplitude_mm: float
    reversal_s: float
    duration_s: float
    levels_A: tuple[float, ...]
    hold_s: tuple[float, float]


@dataclass(frozen=True)
class HeatingSettings:
    current_A: float
    duration_s: float
    frequency_Hz: float
    peak_speed_m_s: float


@dataclass(frozen=True)
class ProtocolSettings:
    sine: SineProtocol
    current_steps: CurrentStepsProtocol
    heating: HeatingSettings
    conditions: tuple[str, ...]


@dataclass(frozen=True)
class CharacteristicsSettings:
    frequency_Hz: float
    peak_speed_m_s: float
    current_A: float
    cycles: float
    hot_reference_C: float


@dataclass(frozen=True)
class FiguresSettings:
    fig02_currents_A: tuple[float, ...]
    fig02_frequency_Hz: float
    fig05_currents_A: tuple[float, ...]
    fig05_frequency_Hz: float
    fig06_frequency_Hz: float
    fig06_current_A: float
    fig09_test: str
    titles: Mapping[str, str]


@dataclass(frozen=True)
class ForwardNetwork:
    n_hidden: int
    seed: int
    one_step: Numbers
    free_run: Numbers
    free_run_start: str = "static"


@dataclass(frozen=True)
class SplitSettings:
    """The contiguous split of every test (ERRATA.md E15, E32)."""

    train_fraction: float
    validation_fraction: float
    split_blocks: int


@dataclass(frozen=True)
class ForwardTraining:
    """What the forward network's training reads (a view of ``identification``)."""

    decimate: int
    train_fraction: float
    validation_fraction: float
    split_blocks: int
    forward: ForwardNetwork
    training_kinds: tuple[str, ...] = ("sine",)

    @property
    def split(self) -> SplitSettings:
        return SplitSettings(self.train_fraction, self.validation_fraction, self.split_blocks)


@dataclass(frozen=True)
class HiddenStudySettings:
    sizes: tuple[int, ...]
    decimate: int
    free_run: Numbers
    seeds: tuple[int, ...] = ()  # weight-initialisation seeds of the repeated trial (its own target)


@dataclass(frozen=True)
class LinearBlockSettings:
    settle_s: float
    reversal_skip_s: float
    speed_fraction: float
    degree: int
    orders: tuple[int, ...]

    @property
    def quasi_static(self) -> dict[str, float]:
        """The keys of :class:`~mrcascade.identification.linear_block.QuasiStaticSettings`."""
        return {"settle_s": self.settle_s, "reversal_skip_s": self.reversal_skip_s,
                "speed_fraction": self.speed_fraction, "degree": self.degree}  # fmt: skip


@dataclass(frozen=True)
class InverseNetwork:
    n_hidden: int
    seed: int
    profile_seed: int
    levels_A: tuple[float, float]
    hold_s: tuple[float, float]
    one_step: Numbers
    free_run: Numbers


@dataclass(frozen=True)
class IdentificationSettings:
    data: str
    decimate: int
    training_kinds: tuple[str, ...]
    train_fraction: float
    validation_fraction: float
    split_blocks: int
    withheld_frequency_Hz: float
    forward: ForwardNetwork
    hidden_study: HiddenStudySettings
    linear_block: LinearBlockSettings
    inverse: InverseNetwork
    measured: Mapping[str, float]
    validation: Mapping[str, float]

    @property
    def split(self) -> SplitSettings:
        return SplitSettings(self.train_fraction, self.validation_fraction, self.split_blocks)


@dataclass(frozen=True)
class InformativeProtocolSettings:
    """The informative protocol (``identification_study.protocol``; :mod:`mrcascade.informative` types the
    strokes and the current programmes)."""

    duration_s: float
    ramp_s: float
    strokes: Mapping[str, Numbers]
    currents: Mapping[str, Numbers]

    STROKE_NEEDED: typing.ClassVar[dict[str, tuple[str, ...]]] = {
        "sine": ("amplitude_mm", "frequency_Hz"), "constant_speed": ("amplitude_mm", "speed_m_s"),
        "random": ("rms_mm", "band_Hz"),
    }  # fmt: skip
    CURRENT_NEEDED: typing.ClassVar[dict[str, tuple[str, ...]]] = {"steps": ("hold_s",), "multisine": ("band_Hz",)}


@dataclass(frozen=True)
class NarxGrid:
    exogenous_lags: tuple[int, ...]
    output_lags: tuple[int, ...]
    n_hidden: tuple[int, ...]


@dataclass(frozen=True)
class LatentGrid:
    exogenous_lags: tuple[int, ...]
    latent_states: tuple[int, ...]
    n_hidden: tuple[int, ...]


@dataclass(frozen=True)
class GruGrid:
    hidden: tuple[int, ...]
    window: int
    epochs: int
    learning_rate: float
    check_every: int


@dataclass(frozen=True)
class StructureSettings:
    """The model-structure study (``identification_study.structures``): its model rate, seed, training and
    the candidates of each family."""

    decimate: int
    seed: int
    weighted: bool
    one_step: Numbers
    free_run: Numbers
    narx: NarxGrid
    latent: LatentGrid
    gru: GruGrid


@dataclass(frozen=True)
class IdentificationStudySettings:
    protocol: InformativeProtocolSettings
    training_kinds: tuple[str, ...]
    structures: StructureSettings


@dataclass(frozen=True)
class LawSettings:
    form: str
    output_gain: str


@dataclass(frozen=True)
class RateStudySettings:
    rates_Hz: tuple[float, ...]
    reference_amplitude_N: float
    reference_frequency_Hz: float
    duration_s: float
    settle_s: float


@dataclass(frozen=True)
class ControllerSettings:
    """The lower level's law and rate and the baselines' settings (a view of ``control``)."""

    gains: Numbers
    law: LawSettings
    rate_Hz: float
    lower_levels: Mapping[str, Mapping[str, float]] = field(default_factory=dict)


@dataclass(frozen=True)
class ControlSettings(ControllerSettings):
    rate_study: RateStudySettings | None = None


@dataclass(frozen=True)
class LoopSettings:
    """What both closed loops (Section 4 and the seat rig) share (a view of ``simulation``)."""

    band_limit: bool
    current_range_A: tuple[float, float]
    observer_pole_factor: float


@dataclass(frozen=True)
class MotionSettings:
    peak_speed_m_s: float
    max_stroke_m: float
    leads_ms: tuple[float, ...]


@dataclass(frozen=True)
class FiveFrequencySettings:
    frequencies_Hz: tuple[float, ...]
    amplitude_N: float
    cycles: float
    settle_cycles: float


@dataclass(frozen=True)
class ReferenceSettings:
    """A reference force of Section 4: ``sine`` (amplitude, frequency) or ``composite`` (offset, amplitude,
    two frequencies), its run length and the start of its measures [s]."""

    kind: str
    amplitude_N: float
    duration_s: float
    settle_s: float
    frequency_Hz: float | None = None
    offset_N: float | None = None
    frequencies_Hz: tuple[float, ...] | None = None

    def spec(self) -> dict:
        """The reference as :func:`mrcascade.control.section4.reference_signal` reads it."""
        return {k: v for k, v in as_params(self).items() if v is not None}


@dataclass(frozen=True)
class SimulationSettings:
    network_update: str
    band_limit: bool
    observer_pole_factor: float
    current_range_A: tuple[float, float]
    percent_base_N: float
    noise_N: float
    record_every: int
    motion: MotionSettings
    references: Mapping[str, ReferenceSettings]
    five_frequency: FiveFrequencySettings

    @property
    def loop(self) -> LoopSettings:
        return LoopSettings(self.band_limit, self.current_range_A, self.observer_pole_factor)


@dataclass(frozen=True)
class SMCSettings:
    gains: Numbers
    f_max_N: float
    surface: str
    switching: str


@dataclass(frozen=True)
class RoadSettings:
    """A road of the seat experiments: ``sine``, ``iso8608`` or ``bumps``, with the keys of its kind."""

    kind: str
    duration_s: float
    settle_s: float
    frequency_Hz: float | None = None
    amplitude_m: float | None = None
    ramp_s: float = 0.0
    speed_m_s: float | None = None
    gd_n0_m3: float | None = None
    speed_km_h: float | None = None
    heights_m: tuple[float, ...] | None = None
    length_m: float | None = None
    spacing_m: float | None = None
    start_m: float | None = None

    NEEDED: typing.ClassVar[dict[str, tuple[str, ...]]] = {
        "sine": ("frequency_Hz", "amplitude_m"), "iso8608": ("speed_m_s", "gd_n0_m3"),
        "bumps": ("speed_km_h", "heights_m", "length_m", "spacing_m", "start_m"),
    }  # fmt: skip


@dataclass(frozen=True)
class SeatRigSettings:
    """The rig, its base motion, the upper level and what the models see (a view of ``seat``)."""

    rig: Numbers
    base_motion: str
    vehicle: Numbers
    smc: SMCSettings
    sensors: str
    project_desired: bool
    reference_filter_Hz: float
    desired_lag_s: float


@dataclass(frozen=True)
class PassiveSettings:
    """The passive sweep's currents [A] and the criterion of the fixed passive setting."""

    sweep_currents_A: tuple[float, ...]
    fixed_criterion: str


@dataclass(frozen=True)
class TemperatureSweepSettings:
    road: str
    steps: int


@dataclass(frozen=True)
class SeatSettings(SeatRigSettings):
    demand_definition: str = "shaped"
    passive: PassiveSettings | None = None
    record_every: int = 1
    roads: Mapping[str, RoadSettings] = field(default_factory=dict)
    table_roads: tuple[str, ...] = ()
    fig16_road: str = ""
    fig17_road: str = ""
    temperature_sweep: TemperatureSweepSettings | None = None

    @property
    def rig_settings(self) -> SeatRigSettings:
        return SeatRigSettings(**{f.name: getattr(self, f.name) for f in dataclasses.fields(SeatRigSettings)})


@dataclass(frozen=True)
class MonteCarloSettings:
    """The repetitions over seeds (``monte_carlo``)."""

    seeds: int
    seeds_per_shard: int
    batch_runs: int
    parameter_inflation: str
    confidence: float

    @property
    def shards(self) -> int:
        """Number of shard jobs: ``ceil(seeds / seeds_per_shard)``."""
        return -(-self.seeds // self.seeds_per_shard)

    def shard_seeds(self, shard: int) -> list[int]:
        """The seeds of shard ``shard`` (0-based)."""
        if not 0 <= shard < self.shards:
            raise ValueError(f"shard {shard} out of range: monte_carlo has {self.shards} shards")
        return list(range(shard * self.seeds_per_shard, min(self.seeds, (shard + 1) * self.seeds_per_shard)))


@dataclass(frozen=True)
class RecordingSettings:
    units: Mapping[str, str]
    conditions: tuple[str, ...]
    views: Mapping[str, tuple[str, ...]]
    identification_views: Mapping[str, tuple[str, ...]]
    simulation_views: Mapping[str, tuple[str, ...]]
    seat_views: Mapping[str, tuple[str, ...]]
