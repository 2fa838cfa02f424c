"""Typed, frozen settings: one dataclass per config section, built once from the validated configuration.

:meth:`Settings.from_config` builds every section, runs the rules between keys that a schema cannot state
(:mod:`.checks`) and offers the derived quantities as properties (the model sample time, the control/model
rate ratio, the recordings' sample times).  A rule's ``params`` carry plain subsets of the config (Snakemake
tracks them); its stage entry point turns them into these objects with :func:`from_mapping`, and the
science takes the objects, never a raw dict.
"""

from __future__ import annotations

import typing
from collections.abc import Mapping
from dataclasses import dataclass

from ..control.rates import model_rate_factor
from .builder import SettingsError, as_params, from_mapping, pick
from .sections import (
    CharacteristicsSettings,
    ControllerSettings,
    ControlSettings,
    CurrentStepsProtocol,
    FiguresSettings,
    FiveFrequencySettings,
    ForwardNetwork,
    ForwardTraining,
    HeatingSettings,
    HiddenStudySettings,
    IdentificationSettings,
    IdentificationStudySettings,
    InformativeProtocolSettings,
    InverseNetwork,
    LawSettings,
    LinearBlockSettings,
    LoopSettings,
    MeasuredSettings,
    MonteCarloSettings,
    MotionSettings,
    PassiveSettings,
    ProtocolSettings,
    RateStudySettings,
    RecordingSettings,
    ReferenceSettings,
    RoadSettings,
    SeatRigSettings,
    SeatSettings,
    SimulationSettings,
    SineProtocol,
    SMCSettings,
    SplitSettings,
    StructureSettings,
    TemperatureSweepSettings,
    TestbedSettings,
)

__all__ = [
    "CharacteristicsSettings",
    "ControlSettings",
    "ControllerSettings",
    "CurrentStepsProtocol",
    "FiguresSettings",
    "FiveFrequencySettings",
    "ForwardNetwork",
    "ForwardTraining",
    "HeatingSettings",
    "HiddenStudySettings",
    "IdentificationSettings",
    "IdentificationStudySettings",
    "InformativeProtocolSettings",
    "InverseNetwork",
    "LawSettings",
    "LinearBlockSettings",
    "LoopSettings",
    "MeasuredSettings",
    "MonteCarloSettings",
    "MotionSettings",
    "PassiveSettings",
    "ProtocolSettings",
    "RateStudySettings",
    "RecordingSettings",
    "ReferenceSettings",
    "RoadSettings",
    "SMCSettings",
    "SeatRigSettings",
    "SeatSettings",
    "Settings",
    "SettingsError",
    "SimulationSettings",
    "SineProtocol",
    "SplitSettings",
    "StructureSettings",
    "TemperatureSweepSettings",
    "TestbedSettings",
    "as_params",
    "from_mapping",
    "pick",
]


@dataclass(frozen=True)
class Settings:
    """Every section of the configuration, typed; :meth:`from_config` also checks the rules between keys."""

    seed: int
    measured: MeasuredSettings
    testbed: TestbedSettings
    calibration: Mapping[str, typing.Any]  # typed by mrcascade.testbed.calibration.CalibrationSettings
    protocol: ProtocolSettings
    characteristics: CharacteristicsSettings
    figures: FiguresSettings
    identification: IdentificationSettings
    identification_study: IdentificationStudySettings
    control: ControlSettings
    simulation: SimulationSettings
    seat: SeatSettings
    monte_carlo: MonteCarloSettings
    recordings: RecordingSettings

    @classmethod
    def from_config(cls, config: Mapping) -> Settings:
        """The settings of a (schema-valid) configuration; :class:`SettingsError` names the key of the first
        rule between keys that it breaks (:mod:`.checks`)."""
        from .checks import check

        settings = from_mapping(cls, config)
        check(settings)
        return settings

    @property
    def daq_rate_Hz(self) -> float:
        """The testbed's data-acquisition rate [Hz]."""
        return self.testbed.sensors.rate_Hz

    @property
    def model_sample_time_s(self) -> float:
        """The networks' sample time: ``identification.decimate`` DAQ samples [s] (ERRATA.md E14)."""
        return self.identification.decimate / self.daq_rate_Hz

    @property
    def model_rate_factor(self) -> int:
        """Control steps per model sample [-]."""
        return model_rate_factor(self.model_sample_time_s, self.control.rate_Hz)

    @property
    def simulation_recording_sample_time_s(self) -> float:
        """Sample time of the Section 4 recordings: ``simulation.record_every`` control steps [s]."""
        return self.simulation.record_every / self.control.rate_Hz

    @property
    def seat_recording_sample_time_s(self) -> float:
        """Sample time of the seat recordings: ``seat.record_every`` control steps [s]."""
        return self.seat.record_every / self.control.rate_Hz
