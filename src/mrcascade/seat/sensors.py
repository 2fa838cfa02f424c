"""What the models in the seat rig's loop see: the testbed's data acquisition, sample by sample.

The networks were identified on the DAQ's signals (:meth:`mrcascade.testbed.rig.Testbed.measure`): the
encoder-quantised displacement and the velocity from its backward difference through a causal
second-order Butterworth low-pass, at the DAQ rate.  :class:`DaqChain` holds that chain's constants and
:func:`daq_sample` runs one DAQ sample of it in compiled code, so that the rig feeds its models the signals
they were trained on (``docs/seat_rig.md``); ``DaqChain.ideal`` is the variant that feeds them the true motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy import signal

from ..testbed.params import SensorParams

__all__ = ["DaqChain", "daq_sample"]


@dataclass(frozen=True, eq=False)
class DaqChain:
    """The DAQ's displacement and velocity channels.

    Parameters
    ----------
    measured : bool
        True: the models get the DAQ's signals; False (ideal sensors): the true piston motion at every
        control step.
    rate_Hz : float
        DAQ rate [Hz].
    resolution_m : float
        Encoder quantisation step [m] (0: none).
    b, a : numpy.ndarray, shape (3,)
        The Butterworth low-pass at the DAQ rate (:func:`scipy.signal.butter`, ``a[0] = 1``).
    zi : numpy.ndarray, shape (2,)
        Its state settled on a unit input (:func:`scipy.signal.lfilter_zi`), scaled by the first velocity.
    """

    measured: bool
    rate_Hz: float
    resolution_m: float
    b: np.ndarray
    a: np.ndarray
    zi: np.ndarray

    @classmethod
    def from_sensors(cls, sensors: SensorParams, measured: bool = True) -> DaqChain:
        """The chain of the testbed's ``sensors`` (rate, encoder step, velocity cut-off)."""
        rate = float(sensors.rate_Hz)
        b, a = signal.butter(2, float(sensors.velocity_cutoff_Hz), fs=rate)
        return cls(
            bool(measured),
            rate,
            float(sensors.encoder_resolution_m),
            np.ascontiguousarray(b, dtype=float),
            np.ascontiguousarray(a, dtype=float),
            np.ascontiguousarray(signal.lfilter_zi(b, a), dtype=float),
        )

    def constants(self) -> np.ndarray:
        """``[resolution, 1/rate, b0, b1, b2, a1, a2, zi0, zi1]`` for :func:`daq_sample` and the rig kernel."""
        return np.array([self.resolution_m, 1.0 / self.rate_Hz, *self.b, self.a[1], self.a[2], *self.zi])

    def __post_init__(self):
        if not (math.isfinite(self.rate_Hz) and self.rate_Hz > 0 and self.resolution_m >= 0):
            raise ValueError(f"a DAQ needs a positive rate and a non-negative encoder step, got {self}")


(D_RES, D_DT, D_B0, D_B1, D_B2, D_A1, D_A2, D_ZI0, D_ZI1) = range(9)


@njit(cache=True, inline="always")
def daq_sample(c, x, x_prev_q, z1, z2):
    """One DAQ sample of the true displacement ``x`` [m]: ``(x_q, v_f, z1, z2)``, the quantised displacement
    [m], the filtered velocity [m/s] and the filter's next state (transposed direct form II, as
    :func:`scipy.signal.lfilter`), from the previous quantised displacement ``x_prev_q`` [m]."""
    res = c[D_RES]
    xq = round(x / res) * res if res > 0 else x
    d = (xq - x_prev_q) / c[D_DT]
    vf = c[D_B0] * d + z1
    z1 = c[D_B1] * d - c[D_A1] * vf + z2
    z2 = c[D_B2] * d - c[D_A2] * vf
    return xq, vf, z1, z2
