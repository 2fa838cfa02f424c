"""Road excitations for the seat-suspension experiments, as time signals.

A :class:`RoadProfile` is the road height under the tyre at each sample instant and its time
derivative, for a vehicle travelling at a constant speed ``V``: a position ``s`` [m] along the road
is reached at ``t = s / V``, so a spatial frequency ``n`` [cycles/m] appears at the temporal
frequency ``f = n V`` [Hz].  Three kinds are provided, all pure functions of their arguments (the
random one of its ``seed``):

* :func:`sinusoidal_road`, a time-domain sinusoid (no speed);
* :func:`iso8608_road`, a random profile with the ISO 8608 displacement spectrum;
* :func:`bump_road`, isolated bumps of given heights.

Spectral conventions (ISO 8608): ``Gd(n)`` [m^3] is the one-sided spatial displacement power
spectral density, so the profile variance is ``integral of Gd(n) dn`` over ``n > 0``; the
temporal one-sided PSD of the time signal is ``Gz(f) = Gd(f / V) / V`` [m^2/Hz].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import fft, signal

from mrcascade.signals import ramped_sine, sample_times

#: ISO 8608 road classes: the geometric mean of each class's range of ``Gd(n0)`` [m^3] at
#: ``n0 = 0.1`` cycles/m (waviness 2).
ISO8608_CLASS_GD_N0_M3 = {
    "A": 16e-6,
    "B": 64e-6,
    "C": 256e-6,
    "D": 1024e-6,
    "E": 4096e-6,
    "F": 16384e-6,
    "G": 65536e-6,
    "H": 262144e-6,
}

#: Spectral lines per ``n_min`` in the synthesis of :func:`iso8608_road`: the synthesis period
#: is at least ``32 / n_min`` metres of road, longer than the record when the record is short.
_LINES_PER_N_MIN = 32


@dataclass(frozen=True)
class RoadProfile:
    """Road height under the tyre, sampled in time.

    Attributes
    ----------
    name : str
        ``"sinusoid"``, ``"iso8608"`` or ``"bumps"``.
    time_s : numpy.ndarray
        Sample instants [s], from 0 at the sample rate.
    elevation_m : numpy.ndarray
        Road height under the tyre at each instant [m].
    velocity_m_s : numpy.ndarray
        Time derivative of ``elevation_m`` [m/s].
    speed_m_s : float
        Vehicle speed [m/s]; NaN for the time-domain sinusoid.
    meta : dict
        The generating parameters, per kind (see each function).
    """

    name: str
    time_s: np.ndarray
    elevation_m: np.ndarray
    velocity_m_s: np.ndarray
    speed_m_s: float
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.time_s)
        if n < 2:
            raise ValueError(f"{self.name}: a road profile needs at least 2 samples, got {n}")
        for name in ("elevation_m", "velocity_m_s"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{self.name}: {name} has {len(getattr(self, name))} samples, time has {n}")


def _require_positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be positive and finite, got {value}")


def _times(duration_s: float, rate_Hz: float) -> np.ndarray:
    _require_positive("duration_s", duration_s)
    _require_positive("rate_Hz", rate_Hz)
    if round(duration_s * rate_Hz) < 1:
        raise ValueError(f"duration_s = {duration_s} s is shorter than one sample period at {rate_Hz} Hz")
    return sample_times(duration_s, rate_Hz)


def sinusoidal_road(
    duration_s: float,
    rate_Hz: float,
    *,
    frequency_Hz: float = 2.5,
    amplitude_m: float = 0.05,
    ramp_s: float = 0.0,
) -> RoadProfile:
    """Sinusoidal base motion ``z = A e(t) sin(2 pi f t)``, defined in time (no vehicle speed).

    The envelope ``e`` rises as ``sin(pi t / (2 T_r))**2`` over the first ``ramp_s`` seconds
    ``T_r`` and is 1 afterwards, so the road starts at rest (zero height and velocity);
    ``ramp_s = 0`` starts at full amplitude.  The velocity is the exact derivative
    ``A (e' sin(2 pi f t) + 2 pi f e cos(2 pi f t))``.

    Parameters
    ----------
    duration_s : float
        Record length [s]; samples at ``0, 1/rate, ...`` up to and including ``duration_s``.
    rate_Hz : float
        Sample rate [Hz]; must exceed ``2 frequency_Hz``.
    frequency_Hz : float
        Excitation frequency [Hz].
    amplitude_m : float
        Full amplitude ``A`` [m].
    ramp_s : float
        Duration of the amplitude ramp-in [s], ``0 <= ramp_s <= duration_s``.

    Returns
    -------
    RoadProfile
        ``name = "sinusoid"``, ``speed_m_s = NaN``; ``meta`` holds ``frequency_Hz``,
        ``amplitude_m`` and ``ramp_s``.
    """
    t = _times(duration_s, rate_Hz)
    _require_positive("frequency_Hz", frequency_Hz)
    _require_positive("amplitude_m", amplitude_m)
    if frequency_Hz >= rate_Hz / 2:
        raise ValueError(f"frequency_Hz = {frequency_Hz} Hz is not below the Nyquist frequency {rate_Hz / 2} Hz")
    if not (math.isfinite(ramp_s) and 0 <= ramp_s <= duration_s):
        raise ValueError(f"ramp_s must lie in [0, duration_s = {duration_s}] s, got {ramp_s}")
    z, dz = ramped_sine(t, amplitude_m, frequency_Hz, ramp_s)
    return RoadProfile(
        "sinusoid",
        t,
        z,
        dz,
        math.nan,
        {"frequency_Hz": frequency_Hz, "amplitude_m": amplitude_m, "ramp_s": ramp_s},
    )


def iso8608_psd(n_cycles_m, *, gd_n0_m3: float = 256e-6, n0_cycles_m: float = 0.1, waviness: float = 2.0) -> np.ndarray:
    """ISO 8608 one-sided spatial displacement PSD ``Gd(n) = Gd(n0) (n / n0)**(-w)`` [m^3].

    Parameters
    ----------
    n_cycles_m : array_like
        Spatial frequencies ``n`` [cycles/m], positive.
    gd_n0_m3 : float
        ``Gd(n0)`` [m^3]; 256e-6 is the middle of class C (:data:`ISO8608_CLASS_GD_N0_M3`).
    n0_cycles_m : float
        Reference spatial frequency ``n0`` [cycles/m].
    waviness : float
        Exponent ``w`` [-].
    """
    n = np.asarray(n_cycles_m, dtype=float)
    if np.any(~np.isfinite(n)) or np.any(n <= 0):
        raise ValueError("spatial frequencies must be positive and finite")
    return gd_n0_m3 * (n / n0_cycles_m) ** (-waviness)


def _psd_integral(lo, hi, gd_n0_m3: float, n0_cycles_m: float, waviness: float) -> np.ndarray:
    """Integral of ``Gd`` from ``lo`` to ``hi`` [m^2] (both positive, ``lo <= hi``)."""
    c = gd_n0_m3 * n0_cycles_m**waviness
    if waviness == 1.0:
        return c * np.log(hi / lo)
    return c * (hi ** (1 - waviness) - lo ** (1 - waviness)) / (1 - waviness)


def iso8608_road(
    duration_s: float,
    rate_Hz: float,
    *,
    speed_m_s: float,
    seed: int,
    gd_n0_m3: float = 256e-6,
    n0_cycles_m: float = 0.1,
    waviness: float = 2.0,
    n_min_cycles_m: float = 0.011,
    n_max_cycles_m: float = 2.83,
    method: str = "spectral",
) -> RoadProfile:
    """Random road profile with the ISO 8608 spectrum, seen by a vehicle at constant speed.

    ``method="spectral"`` (default) synthesises ``z(s) = sum_k A_k cos(2 pi n_k s + phi_k)`` with
    the vehicle's position ``s = V t``, phases ``phi_k`` uniform on ``[0, 2 pi)`` and lines
    ``n_k = k dn`` [cycles/m] with ``dn <= n_min / 32``.  A cosine of amplitude ``A`` has
    variance ``A**2 / 2``; for the one-sided PSD the variance of the band
    ``[n_k - dn/2, n_k + dn/2]`` is ``integral of Gd(n) dn`` over that band (clipped to
    ``[n_min, n_max]``), so ``A_k = sqrt(2 * integral)``, which is ``sqrt(2 Gd(n_k) dn)`` for a
    narrow band.  The variance over one period of the sum is thus exactly ``integral of Gd over
    [n_min, n_max]``, and the lines have the PSD ``Gd(n_k)``.  The sum is evaluated by an inverse
    real FFT on the time grid, over a period of at least the record and of ``32 / n_min`` metres
    of road; the record is the start of that period, so the sample variance of a short record
    scatters about the model variance.  The velocity is the exact derivative
    ``-sum_k A_k 2 pi n_k V sin(...)``.

    ``method="filter"`` integrates the first-order shaping filter
    ``dz/dt = -a z + b w(t)`` with ``a = 2 pi n_min V``, driven by unit white noise ``w``
    (``E[w(t) w(t + tau)] = delta(tau)``, a two-sided PSD of 1, i.e. one-sided 2).  Its one-sided
    temporal PSD is ``Gz(f) = 2 b**2 / (a**2 + (2 pi f)**2)``, so the spatial PSD
    ``Gd(n) = V Gz(n V) = 2 b**2 / (V (2 pi)**2 (n_min**2 + n**2))``.  Matching
    ``Gd(n0) (n0 / n)**2`` for ``n >> n_min`` gives ``b**2 = 2 pi**2 n0**2 Gd(n0) V``, i.e.
    ``b = 2 pi n0 sqrt(Gd(n0) V / 2)``: the often-quoted ``2 pi n0 sqrt(Gd(n0) V)`` is right
    only for noise of one-sided PSD 1 and doubles the spectrum with unit white noise.  The
    resulting spectrum is ``Gd(n) = Gd(n0) n0**2 / (n**2 + n_min**2)`` for all ``n > 0``
    (``n_max`` does not enter) with the variance ``pi Gd(n0) n0**2 / (2 n_min)``.  The filter is
    discretised exactly (the sampled Ornstein-Uhlenbeck process, started from its stationary
    distribution); its samples alias the ``1/f**2`` tail near the Nyquist frequency.  The path
    has no derivative: ``velocity_m_s`` is the central difference of the samples
    (:func:`numpy.gradient`) and depends on the sample rate.  Only ``waviness = 2``.

    Parameters
    ----------
    duration_s : float
        Record length [s].
    rate_Hz : float
        Sample rate [Hz].
    speed_m_s : float
        Vehicle speed ``V`` [m/s].
    seed : int
        Seed of :func:`numpy.random.default_rng`; equal seeds give identical profiles.
    gd_n0_m3 : float
        ``Gd(n0)`` [m^3]; 256e-6 is ISO 8608 class C (:data:`ISO8608_CLASS_GD_N0_M3`).
    n0_cycles_m : float
        Reference spatial frequency ``n0`` [cycles/m].
    waviness : float
        Exponent ``w`` of ``Gd(n) = Gd(n0) (n / n0)**(-w)`` [-].
    n_min_cycles_m, n_max_cycles_m : float
        Spatial band of the profile [cycles/m] (ISO 8608: 0.011 to 2.83, wavelengths 91 m to
        0.35 m); ``n_max V`` must be below the Nyquist frequency ``rate / 2``.
    method : str
        ``"spectral"`` or ``"filter"``.

    Returns
    -------
    RoadProfile
        ``name = "iso8608"``; ``meta`` holds the spectral parameters, ``seed``, ``method`` and
        ``variance_m2``, the variance of the model spectrum [m^2].
    """
    t = _times(duration_s, rate_Hz)
    for name, value in (
        ("speed_m_s", speed_m_s),
        ("gd_n0_m3", gd_n0_m3),
        ("n0_cycles_m", n0_cycles_m),
        ("waviness", waviness),
        ("n_min_cycles_m", n_min_cycles_m),
        ("n_max_cycles_m", n_max_cycles_m),
    ):
        _require_positive(name, value)
    if n_min_cycles_m >= n_max_cycles_m:
        raise ValueError(f"n_min_cycles_m = {n_min_cycles_m} must be below n_max_cycles_m = {n_max_cycles_m}")
    if n_max_cycles_m * speed_m_s >= rate_Hz / 2:
        raise ValueError(
            f"n_max_cycles_m * speed_m_s = {n_max_cycles_m * speed_m_s:g} Hz is not below the Nyquist frequency "
            f"{rate_Hz / 2:g} Hz: raise rate_Hz or lower n_max_cycles_m"
        )
    if method not in ("spectral", "filter"):
        raise ValueError(f"method must be 'spectral' or 'filter', got {method!r}")
    if method == "filter" and waviness != 2.0:
        raise ValueError(f"the filter method has waviness 2 only, got {waviness}")
    if seed is None:
        raise ValueError("seed is required: road profiles are reproducible")
    rng = np.random.default_rng(seed)
    if method == "spectral":
        z, v = _spectral_profile(
            len(t), rate_Hz, speed_m_s, rng, gd_n0_m3, n0_cycles_m, waviness, n_min_cycles_m, n_max_cycles_m
        )
        variance = float(_psd_integral(n_min_cycles_m, n_max_cycles_m, gd_n0_m3, n0_cycles_m, waviness))
    else:
        z = _filtered_noise_profile(len(t), rate_Hz, speed_m_s, rng, gd_n0_m3, n0_cycles_m, n_min_cycles_m)
        v = np.gradient(z, t)
        variance = math.pi * gd_n0_m3 * n0_cycles_m**2 / (2 * n_min_cycles_m)
    meta = {
        "gd_n0_m3": gd_n0_m3,
        "n0_cycles_m": n0_cycles_m,
        "waviness": waviness,
        "n_min_cycles_m": n_min_cycles_m,
        "n_max_cycles_m": n_max_cycles_m,
        "seed": seed,
        "method": method,
        "variance_m2": variance,
    }
    return RoadProfile("iso8608", t, z, v, float(speed_m_s), meta)


def _spectral_profile(n_samples, rate_Hz, speed_m_s, rng, gd_n0_m3, n0_cycles_m, waviness, n_min, n_max):
    n_fft = fft.next_fast_len(max(n_samples, math.ceil(_LINES_PER_N_MIN * rate_Hz / (n_min * speed_m_s))), real=True)
    dn = rate_Hz / (n_fft * speed_m_s)
    n_k = np.arange(n_fft // 2 + 1) * dn
    lo = np.clip(n_k - dn / 2, n_min, n_max)
    hi = np.clip(n_k + dn / 2, n_min, n_max)
    variance_k = _psd_integral(lo, hi, gd_n0_m3, n0_cycles_m, waviness)
    if n_fft % 2 == 0:
        variance_k[-1] = 0.0  # the Nyquist line cannot carry a phase
    phase = rng.uniform(0.0, 2 * math.pi, size=n_k.size)
    # irfft(X)[j] = (2/N) sum_k Re(X_k exp(2 pi i k j / N)) for 0 < k < N/2, so X_k = N A_k exp(i phi_k) / 2.
    spectrum = 0.5 * n_fft * np.sqrt(2 * variance_k) * np.exp(1j * phase)
    z = fft.irfft(spectrum, n_fft)[:n_samples]
    v = fft.irfft(2j * math.pi * n_k * speed_m_s * spectrum, n_fft)[:n_samples]
    return z, v


def _filtered_noise_profile(n_samples, rate_Hz, speed_m_s, rng, gd_n0_m3, n0_cycles_m, n_min):
    a = 2 * math.pi * n_min * speed_m_s
    b2 = 2 * math.pi**2 * n0_cycles_m**2 * gd_n0_m3 * speed_m_s
    variance = b2 / (2 * a)
    phi = math.exp(-a / rate_Hz)
    e = rng.standard_normal(n_samples)
    e[0] *= math.sqrt(variance)
    e[1:] *= math.sqrt(variance * (1 - phi**2))
    return signal.lfilter([1.0], [1.0, -phi], e)


def bump_road(
    duration_s: float,
    rate_Hz: float,
    *,
    speed_m_s: float,
    heights_m=(0.04, 0.06),
    length_m: float = 1.0,
    spacing_m: float = 10.0,
    start_m: float = 5.0,
    shape: str = "cosine",
) -> RoadProfile:
    """Isolated bumps, exactly the listed ones, crossed at constant speed.

    Bump ``i`` (height ``h_i``, in the order given) starts ``start_m + i spacing_m`` metres
    along the road and is ``length_m`` long; the road is flat (zero) elsewhere.  With
    ``u`` the distance into a bump and ``L`` its length, ``shape="cosine"`` is
    ``z = h (1 - cos(2 pi u / L)) / 2`` (height and slope continuous) and ``shape="half_sine"``
    is ``z = h sin(pi u / L)`` (slope jumps at the edges).  The velocity is the exact derivative
    ``V dz/du``.  The defaults (1 m bumps 10 m apart, the first 5 m ahead) bring the first bump
    at 1.8 s at 10 km/h and at 0.6 s at 30 km/h; the second follows 3.6 s or 1.2 s later.

    Parameters
    ----------
    duration_s : float
        Record length [s]; the last bump must end within it.
    rate_Hz : float
        Sample rate [Hz].
    speed_m_s : float
        Vehicle speed ``V`` [m/s].
    heights_m : sequence of float
        Bump heights [m], one bump each; negative values are dips.
    length_m : float
        Base length of each bump ``L`` [m].
    spacing_m : float
        Distance between the starts of consecutive bumps [m], at least ``length_m``.
    start_m : float
        Distance travelled when the first bump starts [m], non-negative.
    shape : str
        ``"cosine"`` or ``"half_sine"``.

    Returns
    -------
    RoadProfile
        ``name = "bumps"``; ``meta`` holds the arguments and ``arrival_times_s``, the instants
        the tyre reaches each bump [s].
    """
    t = _times(duration_s, rate_Hz)
    _require_positive("speed_m_s", speed_m_s)
    _require_positive("length_m", length_m)
    heights = tuple(float(h) for h in np.atleast_1d(np.asarray(heights_m, dtype=float)))
    if not heights or not all(math.isfinite(h) for h in heights):
        raise ValueError(f"heights_m must be a non-empty sequence of finite heights, got {heights_m}")
    if not (math.isfinite(spacing_m) and spacing_m >= length_m):
        raise ValueError(f"spacing_m = {spacing_m} must be at least length_m = {length_m} (bumps may not overlap)")
    if not (math.isfinite(start_m) and start_m >= 0):
        raise ValueError(f"start_m must be non-negative and finite, got {start_m}")
    if shape not in ("cosine", "half_sine"):
        raise ValueError(f"shape must be 'cosine' or 'half_sine', got {shape!r}")
    end_m = start_m + (len(heights) - 1) * spacing_m + length_m
    travelled_m = speed_m_s * t[-1]
    if end_m > travelled_m:
        raise ValueError(
            f"the last bump ends {end_m:g} m along the road but the record covers {travelled_m:g} m: "
            f"duration_s must be at least {end_m / speed_m_s:g} s"
        )
    s = speed_m_s * t
    z, v = np.zeros_like(t), np.zeros_like(t)
    for i, h in enumerate(heights):
        u = s - (start_m + i * spacing_m)
        m = (u >= 0) & (u <= length_m)
        if shape == "cosine":
            z[m] = 0.5 * h * (1 - np.cos(2 * math.pi * u[m] / length_m))
            v[m] = h * math.pi * speed_m_s / length_m * np.sin(2 * math.pi * u[m] / length_m)
        else:
            z[m] = h * np.sin(math.pi * u[m] / length_m)
            v[m] = h * math.pi * speed_m_s / length_m * np.cos(math.pi * u[m] / length_m)
    meta = {
        "heights_m": heights,
        "length_m": length_m,
        "spacing_m": spacing_m,
        "start_m": start_m,
        "shape": shape,
        "arrival_times_s": tuple((start_m + i * spacing_m) / speed_m_s for i in range(len(heights))),
    }
    return RoadProfile("bumps", t, z, v, float(speed_m_s), meta)
