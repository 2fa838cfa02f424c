"""Ride comfort of the seat: ISO 2631-1:1997 frequency weighting Wk and whole-body vibration measures.

The weighting Wk (ISO 2631-1:1997 Annex A, parameters as in ISO 8041) is the product of four analog
sections (:func:`wk_analog`), mapped to second-order sections by prewarped bilinear transforms
(:func:`wk_sos`, :func:`wk_filter`); the measures are the weighted RMS, the vibration dose value and the
crest factor of the seat's dynamic vertical acceleration [m/s^2] (gravity excluded), sampled uniformly
(:func:`ride_comfort`).

See ``docs/comfort.md`` for the weighting's transfer functions and the measures.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import signal

from mrcascade.metrics import rms

WK_F1_HZ = 0.4
WK_F2_HZ = 100.0
WK_Q1 = WK_Q2 = 1 / math.sqrt(2)
WK_F3_HZ = 12.5
WK_F4_HZ = 12.5
WK_Q4 = 0.63
WK_F5_HZ = 2.37
WK_Q5 = 0.91
WK_F6_HZ = 3.35
WK_Q6 = 0.91

#: Lowest sample rate accepted by :func:`wk_filter` [Hz]: the Nyquist frequency must be at least
#: twice the band limit ``f2``.
WK_MIN_RATE_HZ = 4 * WK_F2_HZ


@dataclass(frozen=True)
class AnalogWeighting:
    """Analog transfer function ``W(s) = gain prod(s - zeros) / prod(s - poles)``, ``s`` in [rad/s].

    Attributes
    ----------
    zeros_rad_s, poles_rad_s : numpy.ndarray
        Zeros and poles [rad/s] (complex).
    gain : float
        Gain of the factored form [(rad/s)^(n_poles - n_zeros)].
    """

    zeros_rad_s: np.ndarray
    poles_rad_s: np.ndarray
    gain: float

    @property
    def numerator(self) -> np.ndarray:
        """Numerator polynomial in ``s``, descending powers."""
        return self.gain * np.real(np.poly(self.zeros_rad_s))

    @property
    def denominator(self) -> np.ndarray:
        """Denominator polynomial in ``s``, descending powers, monic."""
        return np.real(np.poly(self.poles_rad_s))

    def response(self, f_Hz) -> np.ndarray:
        """Complex frequency response ``W(j 2 pi f)`` [-] at the frequencies ``f_Hz`` [Hz]."""
        _, h = signal.freqs_zpk(self.zeros_rad_s, self.poles_rad_s, self.gain, worN=2 * np.pi * np.asarray(f_Hz))
        return h


@dataclass(frozen=True)
class _Section:
    zeros: np.ndarray
    poles: np.ndarray
    gain: float
    prewarp_Hz: float


def _quadratic_roots(w: float, q: float) -> np.ndarray:
    """Roots of ``s**2 + w s / q + w**2``."""
    return np.roots([1.0, w / q, w**2])


def _wk_sections() -> tuple[_Section, ...]:
    w1, w2, w3, w4, w5, w6 = (2 * math.pi * f for f in (WK_F1_HZ, WK_F2_HZ, WK_F3_HZ, WK_F4_HZ, WK_F5_HZ, WK_F6_HZ))
    none = np.array([], dtype=complex)
    return (
        _Section(np.zeros(2, dtype=complex), _quadratic_roots(w1, WK_Q1), 1.0, WK_F1_HZ),
        _Section(none, _quadratic_roots(w2, WK_Q2), w2**2, WK_F2_HZ),
        _Section(np.array([-w3], dtype=complex), _quadratic_roots(w4, WK_Q4), w4**2 / w3, WK_F4_HZ),
        # (1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2) * (w5/w6)^2 is the ratio of the monic quadratics
        _Section(_quadratic_roots(w5, WK_Q5), _quadratic_roots(w6, WK_Q6), 1.0, math.sqrt(WK_F5_HZ * WK_F6_HZ)),
    )


def wk_analog() -> AnalogWeighting:
    """The analog ISO 2631-1 weighting Wk as zeros, poles and gain (``docs/comfort.md``)."""
    sections = _wk_sections()
    return AnalogWeighting(
        np.concatenate([s.zeros for s in sections]),
        np.concatenate([s.poles for s in sections]),
        float(np.prod([s.gain for s in sections])),
    )


def wk_magnitude(f_Hz):
    """Modulus of the analog weighting ``|Wk(j 2 pi f)|`` [-].

    Parameters
    ----------
    f_Hz : float or array_like
        Frequencies [Hz], non-negative.

    Returns
    -------
    float or numpy.ndarray
        Weighting factor [-], a float for a scalar input.
    """
    f = np.asarray(f_Hz, dtype=float)
    if np.any(~np.isfinite(f)) or np.any(f < 0):
        raise ValueError("frequencies must be non-negative and finite")
    out = np.abs(wk_analog().response(np.atleast_1d(f))).reshape(f.shape)
    return float(out) if out.ndim == 0 else out


def _require_rate(rate_Hz: float, minimum_Hz: float = 0.0) -> None:
    if not (math.isfinite(rate_Hz) and rate_Hz > 0):
        raise ValueError(f"rate_Hz must be positive and finite, got {rate_Hz}")
    if rate_Hz < minimum_Hz:
        raise ValueError(
            f"rate_Hz = {rate_Hz:g} Hz is below {minimum_Hz:g} Hz, the lowest rate at which the Wk band limit "
            f"f2 = {WK_F2_HZ:g} Hz is realised; resample the signal (e.g. scipy.signal.resample_poly)"
        )


def _series(x, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D series, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} has non-finite values")
    return a


def wk_sos(rate_Hz: float) -> np.ndarray:
    """Digital Wk at the sample rate ``rate_Hz`` [Hz], as second-order sections for :func:`scipy.signal.sosfilt`.

    Each of the four analog sections is mapped by the bilinear transform prewarped at its own
    characteristic frequency (``f1``, ``f2``, ``f4`` and ``sqrt(f5 f6)``), where its digital gain
    then equals the analog one.  The rate must be at least :data:`WK_MIN_RATE_HZ` (400 Hz), so
    that the Nyquist frequency is at least twice ``f2``.  The digital ``|Wk|`` is then within
    0.2 % of the analog one up to 16 Hz and within 1.5 % up to 31.5 Hz; at 1000 Hz it is within
    1.5 % up to 80 Hz.  The error is a loss of gain that grows towards the Nyquist frequency,
    where the bilinear transform compresses the 100 Hz band limit.

    Returns
    -------
    numpy.ndarray
        Array of shape ``(4, 6)``, one row ``[b0, b1, b2, 1, a1, a2]`` per section.
    """
    _require_rate(rate_Hz, WK_MIN_RATE_HZ)
    rows = []
    for s in _wk_sections():
        # bilinear s = (w_p / tan(w_p T / 2)) (z - 1) / (z + 1) is scipy's 2 fs (z - 1) / (z + 1) with this fs
        fs_prewarped = math.pi * s.prewarp_Hz / math.tan(math.pi * s.prewarp_Hz / rate_Hz)
        z, p, k = signal.bilinear_zpk(s.zeros, s.poles, s.gain, fs_prewarped)
        rows.append(signal.zpk2sos(z, p, k))
    return np.vstack(rows)


def wk_filter(accel_m_s2, rate_Hz: float) -> np.ndarray:
    """Wk-weighted acceleration ``a_w`` [m/s^2] of a uniformly sampled acceleration.

    The filter is causal, as in a vibration meter (:func:`scipy.signal.sosfilt` of
    :func:`wk_sos`), and starts at rest: the signal is taken as zero before its first sample, so
    a non-zero start or mean excites the 0.4 Hz high-pass for a few seconds.

    Parameters
    ----------
    accel_m_s2 : array_like
        Acceleration [m/s^2], 1-D.
    rate_Hz : float
        Sample rate [Hz], at least :data:`WK_MIN_RATE_HZ`.

    Returns
    -------
    numpy.ndarray
        Weighted acceleration [m/s^2], same length.
    """
    a = _series(accel_m_s2, "accel_m_s2")
    return signal.sosfilt(wk_sos(rate_Hz), a)


def weighted_rms(accel_m_s2, rate_Hz: float) -> float:
    """Frequency-weighted RMS acceleration ``a_w = sqrt(mean(a_w(t)**2))`` [m/s^2] (ISO 2631-1 6.1)."""
    return rms(wk_filter(accel_m_s2, rate_Hz))


def vdv(accel_m_s2, rate_Hz: float, weighted: bool = True) -> float:
    """Fourth-power vibration dose value ``(integral of a(t)**4 dt)**(1/4)`` [m/s^1.75] (ISO 2631-1 6.3.2).

    Parameters
    ----------
    accel_m_s2 : array_like
        Acceleration [m/s^2], 1-D, uniformly sampled.
    rate_Hz : float
        Sample rate [Hz]; the integral is the sum of the samples times ``1 / rate_Hz``.
    weighted : bool
        Apply :func:`wk_filter` first (the ISO 2631-1 VDV); ``False`` uses the signal as given.
    """
    _require_rate(rate_Hz)
    a = wk_filter(accel_m_s2, rate_Hz) if weighted else _series(accel_m_s2, "accel_m_s2")
    return float((np.sum(a**4) / rate_Hz) ** 0.25)


def crest_factor(accel_m_s2, rate_Hz: float, weighted: bool = True) -> float:
    """Crest factor ``max |a(t)| / rms(a)`` [-] (ISO 2631-1 6.2.1: of the weighted acceleration).

    Parameters
    ----------
    accel_m_s2 : array_like
        Acceleration [m/s^2], 1-D, uniformly sampled, not identically zero.
    rate_Hz : float
        Sample rate [Hz].
    weighted : bool
        Apply :func:`wk_filter` first; ``False`` uses the signal as given.
    """
    _require_rate(rate_Hz)
    a = wk_filter(accel_m_s2, rate_Hz) if weighted else _series(accel_m_s2, "accel_m_s2")
    r = rms(a)
    if r == 0:
        raise ValueError("the crest factor of an identically zero signal is undefined")
    return float(np.max(np.abs(a)) / r)


@dataclass(frozen=True)
class RideComfort:
    """Ride-comfort measures of one seat-suspension run.

    Attributes
    ----------
    rms_accel_m_s2 : float
        Unweighted RMS seat acceleration [m/s^2].
    wk_rms_accel_m_s2 : float
        Wk-weighted RMS seat acceleration [m/s^2].
    vdv_m_s175 : float
        Wk-weighted vibration dose value [m/s^1.75].
    wk_crest_factor : float
        Crest factor of the weighted acceleration [-] (NaN if it is zero); above 9 ISO 2631-1
        asks for the VDV.
    peak_stroke_m : float
        Largest absolute suspension stroke [m], about the stroke's zero.
    rms_stroke_m : float
        RMS suspension stroke [m], about the stroke's zero.
    """

    rms_accel_m_s2: float
    wk_rms_accel_m_s2: float
    vdv_m_s175: float
    wk_crest_factor: float
    peak_stroke_m: float
    rms_stroke_m: float

    def as_dict(self) -> dict[str, float]:
        """The measures by attribute name, in their units."""
        return asdict(self)


def ride_comfort(time_s, seat_accel_m_s2, stroke_m) -> RideComfort:
    """Ride-comfort measures from a uniformly sampled run.

    Parameters
    ----------
    time_s : array_like
        Sample instants [s], increasing at a constant step (relative spread below 1e-6); the
        rate ``1 / step`` must be at least :data:`WK_MIN_RATE_HZ`.
    seat_accel_m_s2 : array_like
        Seat vertical acceleration [m/s^2], gravity excluded.
    stroke_m : array_like
        Suspension stroke (seat relative to base) [m], zero at static equilibrium.

    Returns
    -------
    RideComfort
    """
    t = _series(time_s, "time_s")
    a = _series(seat_accel_m_s2, "seat_accel_m_s2")
    x = _series(stroke_m, "stroke_m")
    if not (t.size == a.size == x.size):
        raise ValueError(f"time_s, seat_accel_m_s2 and stroke_m have {t.size}, {a.size} and {x.size} samples")
    if t.size < 2:
        raise ValueError("a run needs at least 2 samples")
    dt = np.diff(t)
    step = (t[-1] - t[0]) / (t.size - 1)
    if not (step > 0 and np.max(np.abs(dt - step)) <= 1e-6 * step):
        raise ValueError("time_s must increase at a constant step")
    return RideComfort(**{k: float(v[0]) for k, v in ride_comfort_batch(1.0 / step, a[None, :], x[None, :]).items()})


def ride_comfort_batch(rate_Hz: float, seat_accel_m_s2: np.ndarray, stroke_m: np.ndarray) -> dict[str, np.ndarray]:
    """:class:`RideComfort`'s measures of many runs at once: one value per row of the (runs, n) arrays.

    Parameters
    ----------
    rate_Hz : float
        Sample rate [Hz], at least :data:`WK_MIN_RATE_HZ`.
    seat_accel_m_s2, stroke_m : numpy.ndarray, shape (runs, n)
        Seat acceleration [m/s^2] and suspension stroke [m] of each run, finite.

    Returns
    -------
    dict
        The fields of :class:`RideComfort`, each an array of shape (runs,).
    """
    a = np.asarray(seat_accel_m_s2, dtype=float)
    x = np.asarray(stroke_m, dtype=float)
    if a.ndim != 2 or a.shape != x.shape or a.shape[1] < 2:
        raise ValueError(f"seat_accel_m_s2 and stroke_m must be (runs, n >= 2) arrays of one shape, got {a.shape}, "
                         f"{x.shape}")  # fmt: skip
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(x))):
        raise ValueError("seat_accel_m_s2 and stroke_m must be finite")
    aw = signal.sosfilt(wk_sos(rate_Hz), a, axis=1)
    aw_rms = np.sqrt(np.mean(aw * aw, axis=1))
    peak = np.max(np.abs(aw), axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        crest = np.where(aw_rms > 0, peak / aw_rms, math.nan)
    return {
        "rms_accel_m_s2": np.sqrt(np.mean(a * a, axis=1)), "wk_rms_accel_m_s2": aw_rms,
        "vdv_m_s175": (np.sum(aw**4, axis=1) / rate_Hz) ** 0.25, "wk_crest_factor": crest,
        "peak_stroke_m": np.max(np.abs(x), axis=1), "rms_stroke_m": np.sqrt(np.mean(x * x, axis=1)),
    }  # fmt: skip
