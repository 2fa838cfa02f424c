"""The virtual testbed: damper, driver, force dynamics, thermal model and sensors composed."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import signal

from ..config import schema_problem
from ..data import DamperData, atomic_write, conform
from ..signals import Excitation
from . import kernel
from .params import (
    KERNEL_LAYOUT,
    DamperParams,
    DriverParams,
    ForceDynamicsParams,
    IntegrationParams,
    SensorParams,
    ThermalParams,
    as_dict,
)


@dataclass(frozen=True)
class TestbedResponse:
    """True (noise-free) response of the testbed to a list of excitations.

    ``frame`` is a long table with ``test_id``, ``time_s`` and the true
    channels ``displacement_true_m``, ``velocity_true_m_s``, ``current_cmd_A``,
    ``current_eff_A``, ``force_damper_N``, ``force_true_N``, ``temperature_C``,
    ``z_m`` and ``y_m``.
    """

    __test__ = False  # a name starting with "Test" is not a pytest test class

    frame: pd.DataFrame
    excitations: tuple[Excitation, ...]

    def test(self, test_id: str) -> pd.DataFrame:
        return self.frame[self.frame["test_id"] == test_id]


@dataclass(frozen=True)
class Testbed:
    """A virtual MR damper test bench.

    Compose with :meth:`from_config`; simulate noise-free with :meth:`respond`
    and with the data-acquisition chain with :meth:`run`.
    """

    __test__ = False  # a name starting with "Test" is not a pytest test class

    damper: DamperParams
    driver: DriverParams
    force_dynamics: ForceDynamicsParams
    thermal: ThermalParams
    sensors: SensorParams
    integration: IntegrationParams

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_config(cls, testbed_cfg: dict, damper: dict | None = None) -> Testbed:
        """Build from the ``testbed`` section of the config; ``damper`` overrides its damper block."""
        return cls(
            DamperParams.from_mapping(damper if damper is not None else testbed_cfg["damper"]),
            DriverParams.from_mapping(testbed_cfg["driver"]),
            ForceDynamicsParams.from_mapping(testbed_cfg["force_dynamics"]),
            ThermalParams.from_mapping(testbed_cfg["thermal"]),
            SensorParams.from_mapping(testbed_cfg["sensors"]),
            IntegrationParams.from_mapping(testbed_cfg["integration"]),
        )

    @classmethod
    def from_settings(cls, settings) -> Testbed:
        """Build from the typed ``testbed`` section (:class:`~mrcascade.settings.TestbedSettings`)."""
        return cls(settings.damper, settings.driver, settings.force_dynamics, settings.thermal, settings.sensors,
                   settings.integration)  # fmt: skip

    def replace(self, **changes) -> Testbed:
        """A copy with whole blocks replaced, e.g. ``replace(damper=new_params)``."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        return {f.name: as_dict(getattr(self, f.name)) for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, d: dict) -> Testbed:
        return cls.from_config(d)

    def save(self, path: str | os.PathLike, extra: dict | None = None) -> Path:
        """Write the testbed as JSON (atomically); ``extra`` entries are stored beside it."""
        path = Path(path)
        payload = {"testbed": self.to_dict(), "units": {"damper": DamperParams.UNITS}, **(extra or {})}
        with atomic_write(path) as tmp:
            tmp.write_text(json.dumps(payload, indent=2, sort_keys=True) + "\n")
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> Testbed:
        """Read a testbed written by :meth:`save`.

        Raises
        ------
        ValueError
            Naming the file, and the key where there is one, when the file is not JSON, has no
            ``testbed``, or its parameters miss one, have an unknown one or one outside the range the
            config schema allows for the same key of ``testbed`` (NaN and infinity included).
        """
        path = Path(path)
        try:
            payload = json.loads(path.read_bytes())
        except (OSError, ValueError) as exc:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
            raise ValueError(f"{path}: not a testbed file ({exc})") from exc
        if not isinstance(payload, dict) or "testbed" not in payload:
            raise ValueError(f"{path}: not a testbed file (no key testbed)")
        problem = schema_problem(payload["testbed"], section="testbed")
        if problem is not None:
            raise ValueError(f"{path}: key {problem}")
        return cls.from_dict(payload["testbed"])

    # ------------------------------------------------------------------ kernel interface
    def kernel_vector(self) -> np.ndarray:
        """Flat parameter vector in :data:`KERNEL_LAYOUT` order (SI units)."""
        d, th = self.damper, self.thermal
        values = {
            **as_dict(d),
            "tau_driver": self.driver.time_constant_s,
            "omega_n": self.force_dynamics.natural_frequency_rad_s,
            "zeta": self.force_dynamics.damping_ratio,
            "dc_gain": self.force_dynamics.dc_gain,
            "heat_capacity": th.heat_capacity_J_K,
            "thermal_resistance": th.thermal_resistance_K_W,
            "coil_resistance": th.coil_resistance_ohm,
            "coil_temp_coeff": th.coil_temp_coeff_1_K,
            "ambient": th.ambient_C,
            "reference": th.reference_C,
            "yield_temp_coeff": th.yield_temp_coeff_1_K,
            "viscous_temp_coeff": th.viscous_temp_coeff_1_K,
            "yield_floor": th.yield_floor,
            "max_step": self.integration.max_step_s,
            "max_travel": self.integration.max_travel_m,
        }
        return np.array([values[k] for k in KERNEL_LAYOUT], dtype=float)

    # ------------------------------------------------------------------ simulation
    def respond(
        self,
        excitations: Sequence[Excitation],
        initial_temperature_C: float | Sequence[float] | None = None,
    ) -> TestbedResponse:
        """Noise-free response to each excitation (all tests in one compiled, parallel call).

        Parameters
        ----------
        excitations : sequence of Excitation
            Imposed motions and current commands.
        initial_temperature_C : float or sequence, optional
            Damper temperature at the start of each test [degC]; default ambient.
        """
        if not excitations:
            raise ValueError("no excitations")
        ids = [e.test_id for e in excitations]
        if len(set(ids)) != len(ids):
            raise ValueError(f"duplicated test id(s): {sorted({i for i in ids if ids.count(i) > 1})}")
        n = len(excitations)
        if initial_temperature_C is None:
            initial_temperature_C = self.thermal.ambient_C
        T0 = np.broadcast_to(np.asarray(initial_temperature_C, dtype=float), (n,)).copy()
        lengths = np.array([len(e.time_s) for e in excitations])
        offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
        cat = {k: np.concatenate([getattr(e, k) for e in excitations]).astype(float)
               for k in ("time_s", "displacement_m", "velocity_m_s", "current_cmd_A")}  # fmt: skip
        P = np.tile(self.kernel_vector(), (n, 1))
        out = np.empty((offsets[-1], kernel.N_OUT))
        kernel.simulate_batch(
            offsets, cat["time_s"], cat["displacement_m"], cat["velocity_m_s"], cat["current_cmd_A"], P, T0, out
        )
        frame = pd.DataFrame(
            {
                "test_id": np.repeat([e.test_id for e in excitations], lengths),
                "time_s": cat["time_s"],
                "displacement_true_m": cat["displacement_m"],
                "velocity_true_m_s": cat["velocity_m_s"],
                "current_cmd_A": cat["current_cmd_A"],
                "current_eff_A": out[:, 2],
                "force_damper_N": out[:, 0],
                "force_true_N": out[:, 1],
                "temperature_C": out[:, 3],
                "z_m": out[:, 4],
                "y_m": out[:, 5],
            }
        )
        return TestbedResponse(frame, tuple(excitations))

    def measure(self, response: TestbedResponse, condition: str, seed: int) -> DamperData:
        """Pass a true response through the data-acquisition chain.

        Force: true force plus offset and white noise.  Displacement: encoder
        quantization.  Velocity: backward difference of the quantized
        displacement through a causal 2nd-order Butterworth low-pass (what a
        real-time DAQ computes).  The noise of each test is seeded from ``seed``
        and the test id, so a test's noise does not depend on which other tests
        are generated with it.
        """
        s = self.sensors
        frames = []
        for exc in response.excitations:
            rows = response.test(exc.test_id)
            rng = np.random.default_rng([seed, zlib.crc32(exc.test_id.encode())])
            t = rows["time_s"].to_numpy()
            x = rows["displacement_true_m"].to_numpy()
            xq = quantize(x, s.encoder_resolution_m)
            vel = filtered_derivative(xq, t, s.velocity_cutoff_Hz, initial_velocity=exc.velocity_m_s[0])
            force = rows["force_true_N"].to_numpy() + s.force_offset_N + rng.normal(0.0, s.force_noise_N, len(t))
            meta = {"frequency_Hz": math.nan, "amplitude_m": math.nan, "current_level_A": math.nan, **exc.meta}
            frames.append(
                pd.DataFrame(
                    {
                        "test_id": exc.test_id,
                        "condition": condition,
                        "kind": exc.kind,
                        **{k: float(v) for k, v in meta.items()},
                        "time_s": t,
                        "displacement_m": xq,
                        "velocity_m_s": vel,
                        "current_cmd_A": rows["current_cmd_A"].to_numpy(),
                        "current_eff_A": rows["current_eff_A"].to_numpy(),
                        "force_N": force,
                        "force_true_N": rows["force_true_N"].to_numpy(),
                        "force_damper_N": rows["force_damper_N"].to_numpy(),
                        "temperature_C": rows["temperature_C"].to_numpy(),
                        "displacement_true_m": x,
                        "velocity_true_m_s": rows["velocity_true_m_s"].to_numpy(),
                    }
                )
            )
        return DamperData(conform(pd.concat(frames, ignore_index=True)), f"testbed[{condition}]")

    def run(
        self,
        excitations: Sequence[Excitation],
        condition: str,
        seed: int,
        initial_temperature_C: float | Sequence[float] | None = None,
    ) -> DamperData:
        """Simulate and measure: testbed-like data in the project's data type."""
        return self.measure(self.respond(excitations, initial_temperature_C), condition, seed)


def quantize(x: np.ndarray, step: float) -> np.ndarray:
    """Round ``x`` to multiples of ``step`` (same unit); ``step = 0`` returns ``x``."""
    return x.copy() if step <= 0 else np.round(x / step) * step


def filtered_derivative(x: np.ndarray, t: np.ndarray, cutoff_Hz: float, initial_velocity: float = 0.0) -> np.ndarray:
    """Causal velocity estimate: backward difference through a 2nd-order Butterworth low-pass.

    Parameters
    ----------
    x : numpy.ndarray
        Displacement [m] sampled at uniform ``t`` [s].
    cutoff_Hz : float
        Filter cut-off [Hz], below the Nyquist frequency.
    initial_velocity : float
        Velocity before the first sample [m/s]; the filter starts settled on it.
    """
    dt = float(np.median(np.diff(t)))
    d = np.empty_like(x)
    d[1:] = np.diff(x) / dt
    d[0] = initial_velocity
    b, a = signal.butter(2, cutoff_Hz, fs=1.0 / dt)
    zi = signal.lfilter_zi(b, a) * initial_velocity
    return signal.lfilter(b, a, d, zi=zi)[0]
