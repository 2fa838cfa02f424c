"""Inverse model of the forward static block (Section 3.1): its training data, identification and free run.

The inverse network is a BP network (:class:`~.bpnet.BPNetwork`) with the inputs displacement [m],
velocity [m/s], force at this sample [N] and current at the previous sample [A], and the current [A] as
output, ``i(k) = N_inv(x(k), v(k), F(k), i(k-1))``.  It is trained to invert the forward network, driven
in free run by a seeded random piecewise-constant current (:func:`inverse_dataset`), one step ahead and
then on the free-run residual (:func:`identify_inverse`); in free run it feeds back its own clipped
output (:func:`inverse_free_run`).  The force tracking through both networks is in :mod:`.inverse_tracking`.

See ``docs/inverse_network.md`` for the equations and the choice of training data.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numba import njit

from ..control.kernels import network4
from ..metrics import max_abs_error, nrmse, rms
from ..settings import InverseNetwork
from .bpnet import BPNetwork
from .features import free_run, previous
from .free_run_training import Trajectories, train_free_run
from .lm import LMSettings
from .segments import checked_column, checked_range, clip, per_test, segment_offsets
from .training import TrainingResult, train_lm

INVERSE_INPUTS = ("displacement_m", "velocity_m_s", "force_N", "current_prev_A")
INVERSE_OUTPUT = "current_A"

__all__ = [
    "INVERSE_INPUTS",
    "INVERSE_OUTPUT",
    "InverseDataset",
    "InverseIdentification",
    "forward_force",
    "identification_errors",
    "identify_inverse",
    "inverse_dataset",
    "inverse_errors",
    "inverse_free_run",
    "random_current_profile",
    "sample_time_s",
]


# --------------------------------------------------------------------------- helpers


def sample_time_s(frame: pd.DataFrame) -> float:
    """Sample time [s] of ``frame``: the median step of ``time_s`` within its tests.

    Parameters
    ----------
    frame : pandas.DataFrame
        Rows with ``test_id`` and ``time_s`` [s], tests in contiguous runs of rows.

    Raises
    ------
    ValueError
        If no test has two samples or the median step is not positive.
    """
    t = frame["time_s"].to_numpy(dtype=float)
    ids = frame["test_id"].to_numpy()
    same = ids[1:] == ids[:-1]
    steps = np.diff(t)[same]
    if steps.size == 0:
        raise ValueError("no test has two samples: the sample time is undefined")
    dt = float(np.median(steps))
    if not dt > 0:
        raise ValueError(f"median time step {dt!r} s is not positive")
    return dt


# --------------------------------------------------------------------------- training data


def random_current_profile(
    n_samples: int,
    dt_s: float,
    levels_A: Sequence[float] = (0.0, 1.0),
    hold_s: Sequence[float] = (0.02, 0.1),
    *,
    rng: np.random.Generator | int,
) -> np.ndarray:
    """Piecewise-constant random current: levels uniform in ``levels_A``, holds uniform in ``hold_s``.

    Parameters
    ----------
    n_samples : int
        Length of the profile [samples].
    dt_s : float
        Sample time [s].
    levels_A : (float, float)
        Range ``(low, high)`` the levels are drawn from, uniformly [A].
    hold_s : (float, float)
        Range ``(low, high)`` each hold time is drawn from, uniformly [s]; a hold
        lasts ``max(1, round(hold / dt_s))`` samples.
    rng : numpy.random.Generator or int
        Random generator, or the seed of a new one.

    Returns
    -------
    numpy.ndarray, shape (n_samples,)
        Current [A].  The last hold is cut at ``n_samples``.

    Notes
    -----
    Draws alternate level, hold, level, hold, ...; the profile depends only on
    the generator state, ``n_samples``, ``dt_s`` and the ranges.
    """
    n_samples = int(n_samples)
    if n_samples < 0:
        raise ValueError(f"n_samples must be non-negative, got {n_samples}")
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be positive, got {dt_s!r}")
    lo, hi = checked_range(levels_A, "levels_A")
    h_lo, h_hi = checked_range(hold_s, "hold_s")
    if h_lo <= 0:
        raise ValueError(f"hold times must be positive, got {hold_s!r}")
    rng = np.random.default_rng(rng)
    out = np.empty(n_samples)
    k = 0
    while k < n_samples:
        level = rng.uniform(lo, hi)
        n_hold = max(1, round(rng.uniform(h_lo, h_hi) / dt_s))
        out[k : k + n_hold] = level
        k += n_hold
    return out


def forward_force(forward_net: BPNetwork, frame: pd.DataFrame, current_A) -> np.ndarray:
    """Free-run force of the forward network on the motion of ``frame`` driven by ``current_A``.

    Parameters
    ----------
    forward_net : BPNetwork
        Forward static network, inputs (current [A], displacement [m], velocity [m/s],
        previous force [N]).
    frame : pandas.DataFrame
        Rows with ``test_id``, ``displacement_m`` [m], ``velocity_m_s`` [m/s] and
        ``force_N`` [N]; each test starts from its first ``force_N``.
    current_A : array_like, shape (n,)
        Current replacing the frame's ``current_cmd_A`` [A].

    Returns
    -------
    numpy.ndarray, shape (n,)
        Force [N], see :func:`.features.free_run`.
    """
    current = checked_column(current_A, len(frame), "current_A")
    return free_run(forward_net, frame.assign(current_cmd_A=current))


@dataclass(frozen=True, eq=False)
class InverseDataset:
    """Per-sample training or test data of the inverse network; tests are runs of equal ``test_id``.

    Parameters
    ----------
    test_id : numpy.ndarray, shape (n,)
        Test (segment) of every sample.
    time_s : numpy.ndarray, shape (n,)
        Time [s].
    displacement_m : numpy.ndarray, shape (n,)
        Piston displacement [m].
    velocity_m_s : numpy.ndarray, shape (n,)
        Piston velocity [m/s].
    force_N : numpy.ndarray, shape (n,)
        The forward network's free-run force under ``current_A`` [N].
    current_A : numpy.ndarray, shape (n,)
        The random current profile [A].
    """

    test_id: np.ndarray
    time_s: np.ndarray
    displacement_m: np.ndarray
    velocity_m_s: np.ndarray
    force_N: np.ndarray
    current_A: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.test_id)
        segment_offsets(self.test_id)
        for name in ("time_s", "displacement_m", "velocity_m_s", "force_N", "current_A"):
            a = checked_column(getattr(self, name), n, name)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        ids = np.array(self.test_id)
        ids.setflags(write=False)
        object.__setattr__(self, "test_id", ids)

    def __len__(self) -> int:
        return len(self.test_id)

    @property
    def offsets(self) -> np.ndarray:
        """Start row of every test and the number of rows, shape (n_tests + 1,)."""
        return segment_offsets(self.test_id)

    @property
    def current_prev_A(self) -> np.ndarray:
        """Current at the previous sample within each test [A] (a test's first sample repeats itself)."""
        return previous(self.current_A, self.test_id)

    def features(self) -> np.ndarray:
        """One-step inputs of the inverse network, shape (n, 4): ``x`` [m], ``v`` [m/s], ``F`` [N], previous
        ``i`` [A] (:attr:`current_prev_A`)."""
        return np.column_stack([self.displacement_m, self.velocity_m_s, self.force_N, self.current_prev_A])

    def trajectories(self) -> Trajectories:
        """The tests side by side for free-run training: ``U = (x, v, F)``, ``y = i``, ``y0`` = first current."""
        off = self.offsets
        lengths = np.diff(off)
        T, B = int(lengths.max()), len(lengths)
        Ux = np.column_stack([self.displacement_m, self.velocity_m_s, self.force_N])
        U = np.zeros((T, B, 3))
        y = np.zeros((T, B))
        mask = np.zeros((T, B), dtype=bool)
        for b in range(B):
            a, e = off[b], off[b + 1]
            n = e - a
            U[:n, b], y[:n, b], mask[:n, b] = Ux[a:e], self.current_A[a:e], True
            U[n:, b] = Ux[e - 1]  # padding repeats the last sample (masked out)
            y[n:, b] = self.current_A[e - 1]
        return Trajectories(U, y, mask, self.current_A[off[:-1]].copy())

    def frame(self) -> pd.DataFrame:
        """The data as a frame: ``test_id``, ``time_s``, ``displacement_m``, ``velocity_m_s``,
        ``current_cmd_A`` (the profile) and ``force_N`` (the forward network's force)."""
        return pd.DataFrame({
            "test_id": self.test_id, "time_s": self.time_s, "displacement_m": self.displacement_m,
            "velocity_m_s": self.velocity_m_s, "current_cmd_A": self.current_A, "force_N": self.force_N,
        })  # fmt: skip


def inverse_dataset(
    forward_net: BPNetwork,
    frame: pd.DataFrame,
    levels_A: Sequence[float] = (0.0, 1.0),
    hold_s: Sequence[float] = (0.02, 0.1),
    *,
    seed: int | Sequence[int],
) -> InverseDataset:
    """Data to train or test the inverse: the forward network driven by a random current on the frame's motion.

    Parameters
    ----------
    forward_net : BPNetwork
        Forward static network, inputs (current [A], displacement [m], velocity [m/s], previous force [N]).
    frame : pandas.DataFrame
        Segments with ``test_id``, ``time_s`` [s], ``displacement_m`` [m], ``velocity_m_s`` [m/s]
        and ``force_N`` [N] (the first force of each segment starts the forward free run),
        e.g. :meth:`.features.Split.segments`.
    levels_A : (float, float)
        Range of the current levels [A].
    hold_s : (float, float)
        Range of the hold times [s], converted to samples at :func:`sample_time_s`.
    seed : int or sequence of int
        Seed of the current profiles (:func:`numpy.random.default_rng`).

    Returns
    -------
    InverseDataset
        One profile per test, drawn test after test from one generator.
    """
    dt = sample_time_s(frame)
    off = segment_offsets(frame["test_id"].to_numpy())
    rng = np.random.default_rng(seed)
    current = np.concatenate([
        random_current_profile(int(off[j + 1] - off[j]), dt, levels_A, hold_s, rng=rng) for j in range(len(off) - 1)
    ])  # fmt: skip
    return InverseDataset(
        test_id=frame["test_id"].to_numpy(), time_s=frame["time_s"].to_numpy(dtype=float),
        displacement_m=frame["displacement_m"].to_numpy(dtype=float),
        velocity_m_s=frame["velocity_m_s"].to_numpy(dtype=float),
        force_N=forward_force(forward_net, frame, current), current_A=current,
    )  # fmt: skip


# --------------------------------------------------------------------------- identification


@dataclass(frozen=True, eq=False)
class InverseIdentification:
    """The two trained inverse networks and the data they were trained and tested on.

    Parameters
    ----------
    train, validation, test : InverseDataset
        Training, validation and held-out test data (each its own current profiles).
    one_step : TrainingResult
        One-step (true previous current) LM training, early-stopped on ``validation``.
    free_run : TrainingResult
        Free-run LM training continued from ``one_step.network``.
    current_range_A : (float, float)
        Admissible current ``(low, high)`` [A], the range of the training levels.
    """

    train: InverseDataset
    validation: InverseDataset
    test: InverseDataset
    one_step: TrainingResult
    free_run: TrainingResult
    current_range_A: tuple[float, float]

    @property
    def network(self) -> BPNetwork:
        """The model used downstream: the free-run-trained network."""
        return self.free_run.network


def identify_inverse(
    forward_net: BPNetwork,
    train_frame: pd.DataFrame,
    validation_frame: pd.DataFrame,
    test_frame: pd.DataFrame,
    cfg: InverseNetwork,
    *,
    profile_seed: int,
) -> InverseIdentification:
    """Train the inverse network on the forward network driven by random currents.

    Parameters
    ----------
    forward_net : BPNetwork
        Forward static network to invert.
    train_frame, validation_frame, test_frame : pandas.DataFrame
        Training, validation and test segments whose motion is used (columns as for
        :func:`inverse_dataset`).
    cfg : InverseNetwork
        ``n_hidden`` (hidden neurons), ``seed`` (initial weights), ``levels_A`` (current range [A]),
        ``hold_s`` (hold-time range [s]), ``one_step`` and ``free_run`` (:meth:`LMSettings.from_mapping`).
    profile_seed : int
        Seed of the current profiles; the training, test and validation profiles are drawn from
        the independent streams ``(profile_seed, 0)``, ``(profile_seed, 1)`` and ``(profile_seed, 2)``.

    Returns
    -------
    InverseIdentification

    Notes
    -----
    As for the forward network, the validation data early-stop the one-step
    training (``max_fail``) and the free-run training runs its ``max_epochs`` on
    the training data; the test data are only scored.  The free-run training feeds back the unclipped output;
    :func:`inverse_free_run` and :func:`.inverse_tracking.track_force` clip it to ``levels_A``.
    """
    levels = checked_range(cfg.levels_A, "levels_A")
    hold = checked_range(cfg.hold_s, "hold_s")
    train = inverse_dataset(forward_net, train_frame, levels, hold, seed=(int(profile_seed), 0))
    validation = inverse_dataset(forward_net, validation_frame, levels, hold, seed=(int(profile_seed), 2))
    test = inverse_dataset(forward_net, test_frame, levels, hold, seed=(int(profile_seed), 1))
    one = train_lm(
        train.features(), train.current_A, n_hidden=int(cfg.n_hidden), seed=int(cfg.seed),
        settings=LMSettings.from_mapping(cfg.one_step), X_val=validation.features(), y_val=validation.current_A,
        input_names=INVERSE_INPUTS, output_name=INVERSE_OUTPUT,
    )  # fmt: skip
    refined = train_free_run(one.network, train.trajectories(), LMSettings.from_mapping(cfg.free_run))
    return InverseIdentification(train, validation, test, one, refined, levels)


# --------------------------------------------------------------------------- free run of the inverse


@njit(cache=True)
def _inverse_free_run(offsets, x, v, F, i0, W1, b1, w2, b2, lo, hi, out):
    for j in range(offsets.shape[0] - 1):
        i_prev = clip(i0[j], lo, hi)
        for k in range(offsets[j], offsets[j + 1]):
            i_prev = clip(network4(W1, b1, w2, b2, x[k], v[k], F[k], i_prev), lo, hi)
            out[k] = i_prev


def inverse_free_run(
    inverse_net: BPNetwork,
    displacement_m,
    velocity_m_s,
    force_N,
    test_ids,
    current0_A,
    i_range: Sequence[float] = (0.0, 1.0),
) -> np.ndarray:
    """The inverse network in free run on a desired force, its clipped previous output fed back.

    ``i(k) = clip(N_inv(x(k), v(k), F(k), i(k-1)))`` with ``i(-1) = clip(current0_A)`` in every test.

    Parameters
    ----------
    inverse_net : BPNetwork
        Inverse network, inputs (displacement [m], velocity [m/s], force [N], previous current [A]).
    displacement_m : array_like, shape (n,)
        Piston displacement [m].
    velocity_m_s : array_like, shape (n,)
        Piston velocity [m/s].
    force_N : array_like, shape (n,)
        Desired force [N].
    test_ids : array_like, shape (n,)
        Test of every sample; each run of equal consecutive ids is simulated on its own.
    current0_A : float or array_like, shape (n_tests,)
        Current before the first sample of each test, ``i(-1)`` [A].
    i_range : (float, float)
        Admissible current ``(low, high)`` [A]; outputs and the fed-back current are clipped to it.

    Returns
    -------
    numpy.ndarray, shape (n,)
        Current [A].
    """
    off = segment_offsets(test_ids)
    n = int(off[-1])
    lo, hi = checked_range(i_range, "i_range")
    out = np.empty(n)
    _inverse_free_run(
        off, checked_column(displacement_m, n, "displacement_m"), checked_column(velocity_m_s, n, "velocity_m_s"),
        checked_column(force_N, n, "force_N"), per_test(current0_A, len(off) - 1, "current0_A"),
        *inverse_net.kernel_arrays(4, "inverse_net"), lo, hi, out,
    )  # fmt: skip
    return out


def inverse_errors(
    inverse_net: BPNetwork, dataset: InverseDataset, i_range: Sequence[float] = (0.0, 1.0)
) -> pd.DataFrame:
    """Current error of the inverse network on ``dataset``, one step ahead and in free run.

    Parameters
    ----------
    inverse_net : BPNetwork
        Inverse network.
    dataset : InverseDataset
        Motion, the forward network's force and the current that produced it.
    i_range : (float, float)
        Admissible current [A]; the free-run current is clipped to it (:func:`inverse_free_run`),
        each test starting from its true first current.

    Returns
    -------
    pandas.DataFrame
        Rows ``mode`` = ``one-step`` (true previous current, unclipped output) and ``free-run``;
        columns ``current_rmse_A`` [A], ``current_max_error_A`` [A] and ``nrmse`` (RMS error over
        RMS current, dimensionless).
    """
    i = dataset.current_A
    one = inverse_net.predict(dataset.features())
    fr = inverse_free_run(
        inverse_net, dataset.displacement_m, dataset.velocity_m_s, dataset.force_N, dataset.test_id,
        i[dataset.offsets[:-1]], i_range,
    )  # fmt: skip
    return pd.DataFrame([
        {"mode": mode, "current_rmse_A": rms(pred - i), "current_max_error_A": max_abs_error(pred, i),
         "nrmse": nrmse(pred, i)}
        for mode, pred in (("one-step", one), ("free-run", fr))
    ])  # fmt: skip


def identification_errors(ident: InverseIdentification) -> pd.DataFrame:
    """:func:`inverse_errors` of both trained networks on the training, validation and test data.

    Parameters
    ----------
    ident : InverseIdentification
        Trained networks, data and admissible current range [A].

    Returns
    -------
    pandas.DataFrame
        Columns ``network`` (one-step trained or free-run trained), ``part`` (train, validation or test),
        then those of :func:`inverse_errors`.
    """
    frames = []
    for label, result in (("one-step trained", ident.one_step), ("free-run trained", ident.free_run)):
        for part, ds in (("train", ident.train), ("validation", ident.validation), ("test", ident.test)):
            e = inverse_errors(result.network, ds, ident.current_range_A)
            e.insert(0, "part", part)
            e.insert(0, "network", label)
            frames.append(e)
    return pd.concat(frames, ignore_index=True)
