"""BP (multilayer perceptron) network of Section 2.2: m inputs, q tanh hidden neurons, one linear output.

Inputs and output are normalised to (0, 1) by min-max bounds fitted on the
training data; the network itself works in those normalised coordinates::

    x_n = (x - lower_x) / (upper_x - lower_x)
    h   = tanh(W1 x_n + b1)
    y_n = w2 . h + b2
    y   = lower_y + (upper_y - lower_y) y_n

Training minimises the mean squared error in normalised units with
Levenberg-Marquardt (:func:`train_lm`, defaults as MATLAB's ``trainlm``) or,
as a baseline, full-batch Adam (:func:`train_adam`); both run in torch,
float64.  A trained :class:`BPNetwork` holds numpy float64 weights and
evaluates in numpy only.

The flat parameter vector ``theta`` has ``p = q m + 2 q + 1`` entries in the
order ``W1`` (row-major), ``b1``, ``w2``, ``b2``; ``p = 73`` for the 4-12-1
forward model.
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import hashlib
import io
import json
import math
import os
import time
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ..data import atomic_write

__all__ = [
    "BPNetwork",
    "FoldedWeights",
    "LMRun",
    "LMSettings",
    "MinMaxScaler",
    "StopReason",
    "TrainingHistory",
    "TrainingResult",
    "initial_parameters",
    "levenberg_marquardt",
    "network_output",
    "normalised_mse",
    "output_jacobian",
    "train_adam",
    "train_lm",
]

FORMAT = "mrcascade.bpnet"
FORMAT_VERSION = 1
_MU_FLOOR = 1e-20  # trainlm keeps mu from underflowing to zero
_NPZ_KEYS = ("W1", "b1", "w2", "b2", "input_lower", "input_upper", "output_lower", "output_upper")


def _frozen_array(x, ndim: int, what: str) -> np.ndarray:
    a = np.array(x, dtype=np.float64)
    if a.ndim != ndim:
        raise ValueError(f"{what} must have {ndim} dimension(s), got shape {a.shape}")
    a.setflags(write=False)
    return a


# --------------------------------------------------------------------------- scaling


@dataclass(frozen=True, eq=False)
class MinMaxScaler:
    """Per-column affine map of ``[lower, upper]`` onto ``[0, 1]``.

    Parameters
    ----------
    lower, upper : numpy.ndarray, shape (k,)
        Column bounds, in the unit of each column; ``upper > lower`` everywhere.
    """

    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        lower = _frozen_array(self.lower, 1, "lower")
        upper = _frozen_array(self.upper, 1, "upper")
        if lower.shape != upper.shape or lower.size == 0:
            raise ValueError(f"lower {lower.shape} and upper {upper.shape} must be equal, non-empty shapes")
        with np.errstate(over="ignore"):
            span = upper - lower  # finite bounds whose span overflows would scale every value to 0
        bad = np.flatnonzero(~(np.isfinite(lower) & np.isfinite(upper) & (upper > lower) & np.isfinite(span)))
        if bad.size:
            raise ValueError(
                f"column {int(bad[0])}: bounds must be finite with upper > lower (and a finite span upper - lower)"
            )
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    @classmethod
    def fit(cls, X, names: Sequence[str] | None = None) -> MinMaxScaler:
        """Bounds equal to the column minima and maxima of ``X``.

        Parameters
        ----------
        X : array_like, shape (n, k) or (n,)
            Samples, one column per variable; a 1-D array is one column.
        names : sequence of str, optional
            Column names, quoted in error messages.

        Raises
        ------
        ValueError
            If a column holds NaN or inf, or is constant; the message names the column index.
        """
        X = np.asarray(X, dtype=np.float64)
        if X.ndim == 1:
            X = X[:, None]
        if X.ndim != 2 or X.shape[0] == 0 or X.shape[1] == 0:
            raise ValueError(f"expected a non-empty (n, k) or (n,) array, got shape {X.shape}")

        def label(k: int) -> str:
            return f"column {k}" + (f" ({names[k]!r})" if names is not None and k < len(names) else "")

        for k in range(X.shape[1]):
            if not np.all(np.isfinite(X[:, k])):
                raise ValueError(f"{label(k)} contains NaN or inf")
        lower, upper = X.min(axis=0), X.max(axis=0)
        for k in np.flatnonzero(upper <= lower):
            raise ValueError(f"{label(int(k))} is constant (value {lower[k]!r}); it cannot be min-max scaled")
        return cls(lower, upper)

    @property
    def n_columns(self) -> int:
        """Number of scaled columns."""
        return int(self.lower.size)

    def _checked(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if self.n_columns != 1 and (X.ndim == 0 or X.shape[-1] != self.n_columns):
            raise ValueError(f"expected last axis of length {self.n_columns}, got shape {X.shape}")
        return X

    def transform(self, X) -> np.ndarray:
        """``(X - lower) / (upper - lower)``: the training range maps onto [0, 1], dimensionless."""
        return (self._checked(X) - self.lower) / (self.upper - self.lower)

    def inverse(self, Y) -> np.ndarray:
        """``lower + Y (upper - lower)``: normalised values back in the columns' units."""
        return self.lower + self._checked(Y) * (self.upper - self.lower)

    def to_dict(self) -> dict[str, list[float]]:
        """JSON-ready bounds (Python floats round-trip exactly through :mod:`json`)."""
        return {"lower": self.lower.tolist(), "upper": self.upper.tolist()}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> MinMaxScaler:
        """Inverse of :meth:`to_dict`."""
        return cls(np.asarray(d["lower"], dtype=np.float64), np.asarray(d["upper"], dtype=np.float64))


# --------------------------------------------------------------------------- the network


@dataclass(frozen=True, eq=False)
class FoldedWeights:
    """The network with both scalers folded in: ``y = w2 . tanh(W1 x + b1) + b2`` in physical units.

    Parameters
    ----------
    W1 : numpy.ndarray, shape (q, m)
        Input weights, in 1/(unit of each input).
    b1 : numpy.ndarray, shape (q,)
        Hidden biases, dimensionless.
    w2 : numpy.ndarray, shape (q,)
        Output weights, in the output's unit.
    b2 : float
        Output bias, in the output's unit.
    """

    W1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: float


@dataclass(frozen=True, eq=False)
class BPNetwork:
    """A trained m-q-1 network with its input and output scalers.

    Parameters
    ----------
    W1 : numpy.ndarray, shape (q, m)
        Input-to-hidden weights, normalised units (dimensionless).
    b1 : numpy.ndarray, shape (q,)
        Hidden biases, dimensionless.
    w2 : numpy.ndarray, shape (q,)
        Hidden-to-output weights, dimensionless.
    b2 : float
        Output bias, dimensionless.
    input_scaler : MinMaxScaler
        Bounds of the m inputs, in their physical units.
    output_scaler : MinMaxScaler
        Bounds of the output (one column), in its physical unit.
    input_names : tuple of str
        Name of each input column, e.g. ``("current", "displacement", "velocity", "force_prev")``.
    output_name : str
        Name of the output, e.g. ``"force"``.
    """

    W1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: float
    input_scaler: MinMaxScaler
    output_scaler: MinMaxScaler
    input_names: tuple[str, ...]
    output_name: str

    def __post_init__(self) -> None:
        W1 = _frozen_array(self.W1, 2, "W1")
        q, m = W1.shape
        b1 = _frozen_array(self.b1, 1, "b1")
        w2 = _frozen_array(self.w2, 1, "w2")
        if b1.shape != (q,) or w2.shape != (q,):
            raise ValueError(f"W1 {W1.shape}, b1 {b1.shape}, w2 {w2.shape}: expected (q, m), (q,), (q,)")
        names = tuple(str(s) for s in self.input_names)
        if len(names) != m or self.input_scaler.n_columns != m:
            raise ValueError(f"{m} inputs but {len(names)} names and {self.input_scaler.n_columns} scaler columns")
        if self.output_scaler.n_columns != 1:
            raise ValueError(f"the output scaler must have one column, has {self.output_scaler.n_columns}")
        object.__setattr__(self, "W1", W1)
        object.__setattr__(self, "b1", b1)
        object.__setattr__(self, "w2", w2)
        object.__setattr__(self, "b2", float(self.b2))
        object.__setattr__(self, "input_names", names)
        object.__setattr__(self, "output_name", str(self.output_name))

    # ---- architecture
    @property
    def n_inputs(self) -> int:
        """Number of inputs m."""
        return int(self.W1.shape[1])

    @property
    def n_hidden(self) -> int:
        """Number of hidden neurons q."""
        return int(self.W1.shape[0])

    @property
    def n_parameters(self) -> int:
        """Number of weights and biases, ``q m + 2 q + 1``."""
        return self.n_hidden * (self.n_inputs + 2) + 1

    def parameter_vector(self) -> np.ndarray:
        """Flat parameters ``[W1 (row-major), b1, w2, b2]``, shape (p,), dimensionless."""
        return np.concatenate([self.W1.ravel(), self.b1, self.w2, [self.b2]])

    def with_parameters(self, theta) -> BPNetwork:
        """The same network (scalers, names) with the flat parameters ``theta`` of :meth:`parameter_vector`."""
        theta = np.asarray(theta, dtype=np.float64)
        if theta.shape != (self.n_parameters,):
            raise ValueError(f"expected {self.n_parameters} parameters, got shape {theta.shape}")
        W1, b1, w2, b2 = _split(theta, self.n_inputs, self.n_hidden)
        return dataclasses.replace(self, W1=W1.copy(), b1=b1.copy(), w2=w2.copy(), b2=float(b2[0]))

    # ---- evaluation
    def normalised_output(self, X) -> np.ndarray:
        """Output in normalised units (dimensionless) for physical inputs ``X``, shape (n, m) -> (n,)."""
        h = np.tanh(self.input_scaler.transform(X) @ self.W1.T + self.b1)
        return h @ self.w2 + self.b2

    def predict(self, X) -> np.ndarray:
        """Output in its physical unit for inputs ``X`` in theirs, shape (n, m) -> (n,) (or (m,) -> ())."""
        return self.output_scaler.inverse(self.normalised_output(X))

    @cached_property
    def folded(self) -> FoldedWeights:
        """Weights with the scalers folded in, for cheap sample-by-sample (free-run) evaluation."""
        s_in = self.input_scaler.upper - self.input_scaler.lower
        lo_out = float(self.output_scaler.lower[0])
        s_out = float(self.output_scaler.upper[0]) - lo_out
        W1 = self.W1 / s_in
        return FoldedWeights(
            W1=W1, b1=self.b1 - W1 @ self.input_scaler.lower, w2=s_out * self.w2, b2=lo_out + s_out * self.b2
        )

    def kernel_arrays(self, n_inputs: int | None = None, what: str = "network") -> tuple:
        """The folded weights as compiled loops take them: contiguous ``W1`` (q, m), ``b1`` (q,), ``w2`` (q,)
        and a float ``b2``; ``ValueError`` naming ``what`` when the network does not have ``n_inputs``."""
        if n_inputs is not None and self.n_inputs != n_inputs:
            raise ValueError(f"{what} must have {n_inputs} inputs, has {self.n_inputs}")
        f = self.folded
        return np.ascontiguousarray(f.W1), np.ascontiguousarray(f.b1), np.ascontiguousarray(f.w2), float(f.b2)

    def predict_sample(self, x) -> float:
        """Output for one input vector ``x`` of shape (m,), in physical units, via :attr:`folded`.

        Equal to :meth:`predict` up to rounding (about 1e-15 relative).
        """
        f = self.folded
        return float(f.w2 @ np.tanh(f.W1 @ x + f.b1) + f.b2)

    # ---- persistence
    def _arrays(self) -> dict[str, np.ndarray]:
        return {
            "W1": self.W1, "b1": self.b1, "w2": self.w2, "b2": np.array(self.b2),
            "input_lower": self.input_scaler.lower, "input_upper": self.input_scaler.upper,
            "output_lower": self.output_scaler.lower, "output_upper": self.output_scaler.upper,
        }  # fmt: skip

    def save(self, path: str | os.PathLike, training: Mapping[str, Any] | None = None) -> Path:
        """Write the weights to ``path`` (``.npz``) and a JSON sidecar ``path.with_suffix(".json")``.

        Parameters
        ----------
        path : path-like
            Destination of the weights; must end in ``.npz``.
        training : mapping, optional
            JSON-serialisable training summary (e.g. :meth:`TrainingResult.summary`) stored in the sidecar.

        Returns
        -------
        pathlib.Path
            ``path``.

        Notes
        -----
        Each file is written to a temporary sibling and moved into place with
        :func:`os.replace`, the weights first.  The ``.npz`` bytes depend only on
        the weights and bounds (fixed zip timestamps), and the sidecar records
        their SHA-256, which :meth:`load` checks.
        """
        path = Path(path)
        if path.suffix != ".npz":
            raise ValueError(f"{path}: expected a .npz path")
        blob = _npz_bytes(self._arrays())
        meta = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "n_inputs": self.n_inputs,
            "n_hidden": self.n_hidden,
            "n_parameters": self.n_parameters,
            "activation": "tanh",
            "output_activation": "linear",
            "input_names": list(self.input_names),
            "output_name": self.output_name,
            "input_scaler": self.input_scaler.to_dict(),
            "output_scaler": self.output_scaler.to_dict(),
            "weights_file": path.name,
            "weights_sha256": hashlib.sha256(blob).hexdigest(),
            "training": None if training is None else dict(training),
        }
        text = json.dumps(meta, indent=2, sort_keys=True, allow_nan=False) + "\n"
        _write_atomic(path, blob)
        _write_atomic(path.with_suffix(".json"), text.encode())
        return path

    @classmethod
    def load(cls, path: str | os.PathLike, inputs: Sequence[str] | None = None) -> BPNetwork:
        """Read a network written by :meth:`save`.

        Parameters
        ----------
        path : path-like
            The ``.npz`` weights; the sidecar is the ``.json`` beside it.
        inputs : sequence of str, optional
            The input names the caller needs (e.g. ``FORWARD_INPUTS``): a consistent pair of files
            of another network is refused.

        Raises
        ------
        ValueError
            If the sidecar is unreadable or lacks a key, the weights' SHA-256 differs from the
            sidecar's, an array's shape or a scaler bound disagrees with the sidecar, a weight is
            NaN or infinite, or the inputs are not ``inputs``; the message names the offending file.
        FileNotFoundError
            If the sidecar or the weights are missing (the message names the file).
        """
        path = Path(path)
        side = path.with_suffix(".json")
        try:
            meta = json.loads(side.read_bytes())
        except ValueError as err:  # JSONDecodeError, and UnicodeDecodeError for bytes that are not text
            raise ValueError(f"{side}: not valid JSON ({err})") from err
        if not isinstance(meta, dict) or meta.get("format") != FORMAT:
            raise ValueError(f"{side}: not a {FORMAT} sidecar")
        if meta.get("format_version") != FORMAT_VERSION:
            raise ValueError(f"{side}: format_version {meta.get('format_version')!r}, expected {FORMAT_VERSION}")
        blob = path.read_bytes()
        digest = hashlib.sha256(blob).hexdigest()
        if digest != meta.get("weights_sha256"):
            raise ValueError(f"{path}: SHA-256 {digest} differs from {meta.get('weights_sha256')} in {side.name}")
        try:
            with np.load(io.BytesIO(blob), allow_pickle=False) as npz:
                arrays = {k: npz[k] for k in npz.files}
        except (OSError, ValueError, zipfile.BadZipFile) as err:
            raise ValueError(f"{path}: unreadable weights ({err})") from err
        if sorted(arrays) != sorted(_NPZ_KEYS):
            raise ValueError(f"{path}: arrays {sorted(arrays)}, expected {sorted(_NPZ_KEYS)}")
        missing = [k for k in ("n_inputs", "n_hidden", "input_names", "output_name", "input_scaler", "output_scaler")
                   if k not in meta]  # fmt: skip
        if missing:
            raise ValueError(f"{side}: malformed sidecar (key {missing[0]} missing)")
        try:
            m, q = int(meta["n_inputs"]), int(meta["n_hidden"])
            names = tuple(meta["input_names"])
            output_name = str(meta["output_name"])
        except (TypeError, ValueError) as err:
            raise ValueError(f"{side}: malformed sidecar ({err!r})") from err
        scalers = {}
        for key in ("input_scaler", "output_scaler"):
            try:
                scalers[key] = MinMaxScaler.from_dict(meta[key])
            except (KeyError, TypeError, ValueError) as err:
                raise ValueError(f"{side}: key {key}: not a scaler ({err!r})") from err
        in_scaler, out_scaler = scalers["input_scaler"], scalers["output_scaler"]
        expected = {
            "W1": (q, m), "b1": (q,), "w2": (q,), "b2": (),
            "input_lower": (m,), "input_upper": (m,), "output_lower": (1,), "output_upper": (1,),
        }  # fmt: skip
        for key, shape in expected.items():
            if arrays[key].shape != shape:
                raise ValueError(
                    f"{side}: n_inputs={m}, n_hidden={q} imply {key} of shape {shape}, "
                    f"but {path.name} holds shape {arrays[key].shape}"
                )
        if len(names) != m or meta.get("n_parameters") != q * (m + 2) + 1:
            raise ValueError(f"{side}: {len(names)} input names / n_parameters {meta.get('n_parameters')} for m={m}")
        for key, scaler, bound in (
            ("input_lower", in_scaler, "lower"), ("input_upper", in_scaler, "upper"),
            ("output_lower", out_scaler, "lower"), ("output_upper", out_scaler, "upper"),
        ):  # fmt: skip
            if not np.array_equal(arrays[key], getattr(scaler, bound)):
                raise ValueError(f"{side}: scaler bound {key} differs from the one in {path.name}")
        for key in ("W1", "b1", "w2", "b2"):
            if not np.isfinite(arrays[key]).all():
                raise ValueError(f"{path}: weights {key} hold NaN or infinite values (a diverged training?)")
        if inputs is not None and names != tuple(inputs):
            raise ValueError(f"{side}: a network of the inputs {list(names)}, expected {list(inputs)} "
                             f"(another network's files?)")  # fmt: skip
        return cls(
            W1=arrays["W1"], b1=arrays["b1"], w2=arrays["w2"], b2=float(arrays["b2"]),
            input_scaler=in_scaler, output_scaler=out_scaler, input_names=names, output_name=output_name,
        )  # fmt: skip


def normalised_mse(net: BPNetwork, X, y) -> float:
    """Mean squared error of ``net`` on ``(X, y)`` in its normalised output units (dimensionless).

    The physical-unit MSE is :func:`mrcascade.metrics.mse` of ``net.predict(X)`` and ``y``.
    """
    y = np.asarray(y, dtype=np.float64)
    e = net.normalised_output(X) - net.output_scaler.transform(y)
    if e.shape != y.shape:
        raise ValueError(f"prediction shape {e.shape} differs from target shape {y.shape}")
    return float(np.mean(e**2))


def _split(theta, m: int, q: int):
    """Views ``W1 (q, m), b1 (q,), w2 (q,), b2 (1,)`` of a flat parameter vector (numpy or torch)."""
    k = q * m
    return theta[:k].reshape(q, m), theta[k : k + q], theta[k + q : k + 2 * q], theta[k + 2 * q :]


def _npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    """An uncompressed ``.npz`` archive with fixed timestamps, so equal arrays give equal bytes."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        for name, a in arrays.items():
            with zf.open(zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0)), "w") as f:
                np.lib.format.write_array(f, np.asarray(a, order="C"), allow_pickle=False)
    return buf.getvalue()


def _write_atomic(path: Path, data: bytes) -> None:
    with atomic_write(path) as tmp:
        tmp.write_bytes(data)


# --------------------------------------------------------------------------- torch side


def network_output(theta: torch.Tensor, Xn: torch.Tensor, *, n_inputs: int, n_hidden: int) -> torch.Tensor:
    """Normalised output ``w2 . tanh(W1 x_n + b1) + b2`` for normalised inputs ``Xn (n, m)``, shape (n,)."""
    W1, b1, w2, b2 = _split(theta, n_inputs, n_hidden)
    return torch.tanh(Xn @ W1.T + b1) @ w2 + b2


def output_jacobian(
    theta: torch.Tensor, Xn: torch.Tensor, *, n_inputs: int, n_hidden: int, out: torch.Tensor | None = None
) -> torch.Tensor:
    """Analytic Jacobian of :func:`network_output` w.r.t. ``theta``, shape (n, p), dimensionless.

    With ``h = tanh(W1 x + b1)`` and ``g_j = w2_j (1 - h_j^2)``: ``dy/dW1_jk = g_j x_k``,
    ``dy/db1_j = g_j``, ``dy/dw2_j = h_j``, ``dy/db2 = 1``.  ``out``, a contiguous float64
    (n, p) tensor, is filled and returned instead of a new one (the training loop reuses it).
    """
    W1, b1, w2, _ = _split(theta, n_inputs, n_hidden)
    h = torch.tanh(Xn @ W1.T + b1)
    g = w2 * (1.0 - h * h)
    n, q, m = Xn.shape[0], n_hidden, n_inputs
    J = torch.empty((n, q * m + 2 * q + 1), dtype=Xn.dtype) if out is None else out
    torch.mul(g[:, :, None], Xn[:, None, :], out=J[:, : q * m].view(n, q, m))
    J[:, q * m : q * m + q] = g
    J[:, q * m + q : q * m + 2 * q] = h
    J[:, -1] = 1.0
    return J


def initial_parameters(n_inputs: int, n_hidden: int, seed: int) -> np.ndarray:
    """Seeded Nguyen-Widrow initial parameters for inputs normalised to [0, 1], shape (p,), dimensionless.

    Hidden weight rows have random directions and norm ``0.7 q^(1/m)`` for inputs
    in [-1, 1], with biases uniform in ``±0.7 q^(1/m)``; they are then mapped to
    inputs in [0, 1].  Output weights and bias are uniform in (-0.5, 0.5).
    Depends only on ``(n_inputs, n_hidden, seed)``.
    """
    gen = torch.Generator().manual_seed(int(seed))
    m, q = n_inputs, n_hidden
    beta = 0.7 * q ** (1.0 / m)
    W = 2.0 * torch.rand((q, m), generator=gen, dtype=torch.float64) - 1.0
    W = beta * W / torch.linalg.vector_norm(W, dim=1, keepdim=True)
    b = beta * (2.0 * torch.rand(q, generator=gen, dtype=torch.float64) - 1.0)
    w2 = torch.rand(q, generator=gen, dtype=torch.float64) - 0.5
    b2 = torch.rand(1, generator=gen, dtype=torch.float64) - 0.5
    # x' = 2 x - 1 maps [0, 1] onto [-1, 1]: W x' + b = (2 W) x + (b - W 1)
    return torch.cat([(2.0 * W).reshape(-1), b - W.sum(dim=1), w2, b2]).numpy().copy()


@contextlib.contextmanager
def _torch_determinism(num_threads: int) -> Iterator[None]:
    """Fixed intra-op thread count and deterministic algorithms, restored on exit (process-wide meanwhile)."""
    threads = torch.get_num_threads()
    det, warn_only = torch.are_deterministic_algorithms_enabled(), torch.is_deterministic_algorithms_warn_only_enabled()
    torch.set_num_threads(int(num_threads))
    torch.use_deterministic_algorithms(True)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(det, warn_only=warn_only)
        torch.set_num_threads(threads)


class StopReason(enum.StrEnum):
    """Why training stopped."""

    MAX_EPOCHS = "max_epochs"
    GOAL = "goal"
    MIN_GRAD = "min_grad"
    MU_MAX = "mu_max"
    VALIDATION = "validation"


@dataclass(frozen=True)
class LMSettings:
    """Levenberg-Marquardt settings; the defaults are MATLAB ``trainlm``'s.

    Parameters
    ----------
    max_epochs : int
        Maximum number of accepted steps.
    min_grad : float
        Stop when the Euclidean norm of the gradient of the training loss falls below this,
        normalised MSE per unit parameter, dimensionless.
    mu0 : float
        Initial damping, dimensionless (same units as ``J^T J``: normalised output squared).
    mu_dec : float
        Factor (< 1) applied to ``mu`` after an accepted step.
    mu_inc : float
        Factor (> 1) applied to ``mu`` after a rejected step.
    mu_max : float
        Stop when ``mu`` exceeds this, dimensionless.
    max_fail : int
        Stop after this many consecutive epochs without a new best validation loss.
    goal : float
        Stop when the training loss reaches this, normalised MSE, dimensionless.
    """

    max_epochs: int = 1000
    min_grad: float = 1e-7
    mu0: float = 1e-3
    mu_dec: float = 0.1
    mu_inc: float = 10.0
    mu_max: float = 1e10
    max_fail: int = 6
    goal: float = 0.0

    def __post_init__(self) -> None:
        for name in ("max_epochs", "max_fail"):
            object.__setattr__(self, name, int(getattr(self, name)))
        for name in ("min_grad", "mu0", "mu_dec", "mu_inc", "mu_max", "goal"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.max_epochs < 0 or self.max_fail < 1:
            raise ValueError(f"need max_epochs >= 0 and max_fail >= 1, got {self.max_epochs}, {self.max_fail}")
        if not (self.mu0 > 0 and 0 < self.mu_dec < 1 < self.mu_inc and self.mu_max > 0):
            raise ValueError(f"need mu0 > 0, 0 < mu_dec < 1 < mu_inc, mu_max > 0; got {self}")
        if self.min_grad < 0 or self.goal < 0:
            raise ValueError(f"min_grad and goal must be non-negative, got {self.min_grad}, {self.goal}")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> LMSettings:
        """Settings from a configuration mapping; absent keys take the defaults, unknown keys raise KeyError."""
        unknown = sorted(set(mapping) - {f.name for f in dataclasses.fields(cls)})
        if unknown:
            raise KeyError(f"LMSettings: unknown keys {unknown}")
        return cls(**mapping)


@dataclass(frozen=True, eq=False)
class TrainingHistory:
    """Per-epoch record, entry 0 being the initial network; arrays of shape (epochs + 1,).

    Parameters
    ----------
    train_mse, val_mse : numpy.ndarray
        Training and validation loss, normalised MSE, dimensionless (``val_mse`` NaN without validation data).
    mu : numpy.ndarray
        LM damping after the epoch, dimensionless (NaN for Adam).
    """

    train_mse: np.ndarray
    val_mse: np.ndarray
    mu: np.ndarray


@dataclass(frozen=True, eq=False)
class TrainingResult:
    """Outcome of :func:`train_lm` or :func:`train_adam`.

    Parameters
    ----------
    network : BPNetwork
        The returned network: the best-validation one if validation data were
        given to :func:`train_lm`, otherwise the last one.
    history : TrainingHistory
        Per-epoch losses and damping.
    epochs : int
        Number of epochs run (accepted LM steps, or Adam updates).
    best_epoch : int
        History index of ``network``.
    stop_reason : StopReason
        Why training stopped.
    wall_time_s : float
        Wall-clock training time [s].
    train_mse : float
        Training loss of ``network``, normalised MSE, dimensionless.
    val_mse : float or None
        Validation loss of ``network``, normalised MSE, dimensionless; None without validation data.
    method : str
        ``"lm"`` or ``"adam"``.
    seed : int
        Seed of the initial parameters.
    settings : dict
        The training settings, JSON-ready.
    """

    network: BPNetwork
    history: TrainingHistory
    epochs: int
    best_epoch: int
    stop_reason: StopReason
    wall_time_s: float
    train_mse: float
    val_mse: float | None
    method: str
    seed: int
    settings: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary, suitable for :meth:`BPNetwork.save`'s ``training``."""
        return {
            "method": self.method, "seed": self.seed, "settings": dict(self.settings),
            "epochs": self.epochs, "best_epoch": self.best_epoch, "stop_reason": str(self.stop_reason),
            "wall_time_s": self.wall_time_s, "train_mse": self.train_mse, "val_mse": self.val_mse,
        }  # fmt: skip

    def save(self, path: str | os.PathLike, data: Mapping[str, Any] | None = None) -> Path:
        """:meth:`BPNetwork.save` of the network with this summary and, if given, a description of the
        training data under ``"data"`` (e.g. :func:`data_fingerprint`)."""
        summary = self.summary()
        if data is not None:
            summary["data"] = dict(data)
        return self.network.save(path, training=summary)


def data_fingerprint(frame, source: str) -> dict[str, Any]:
    """Where a network's training data came from and a SHA-256 of their values (pandas frame, column
    names and float64 values in order), so that a model file can be traced to the data it was fitted on."""
    h = hashlib.sha256()
    for name in frame.columns:
        h.update(str(name).encode())
        col = frame[name]
        h.update(np.ascontiguousarray(col.to_numpy(dtype=float)).tobytes() if col.dtype.kind in "fiub"
                 else "\x1f".join(map(str, col.to_numpy())).encode())  # fmt: skip
    return {"source": str(source), "rows": len(frame), "columns": [str(c) for c in frame.columns],
            "sha256": h.hexdigest()}  # fmt: skip


@dataclass(frozen=True)
class _Problem:
    template: BPNetwork
    Xn: torch.Tensor
    yn: torch.Tensor
    X_val: np.ndarray | None
    y_val: np.ndarray | None

    def val_mse(self, theta: np.ndarray) -> float:
        if self.X_val is None:
            return math.nan
        return normalised_mse(self.template.with_parameters(theta), self.X_val, self.y_val)


def _problem(X, y, X_val, y_val, n_hidden: int, seed: int, input_names, output_name: str) -> _Problem:
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if X.ndim != 2 or y.shape != (X.shape[0],):
        raise ValueError(f"expected X (n, m) and y (n,), got {X.shape} and {y.shape}")
    m = X.shape[1]
    names = tuple(f"x{k}" for k in range(m)) if input_names is None else tuple(input_names)
    if len(names) != m:
        raise ValueError(f"{len(names)} input names for {m} input columns")
    if int(n_hidden) < 1:
        raise ValueError(f"n_hidden must be >= 1, got {n_hidden}")
    if (X_val is None) != (y_val is None):
        raise ValueError("give both X_val and y_val, or neither")
    if X_val is not None:
        X_val = np.asarray(X_val, dtype=np.float64)
        y_val = np.asarray(y_val, dtype=np.float64)
        if X_val.ndim != 2 or X_val.shape[1] != m or y_val.shape != (X_val.shape[0],) or X_val.shape[0] == 0:
            raise ValueError(f"expected X_val (n_val, {m}) and y_val (n_val,), got {X_val.shape} and {y_val.shape}")
        if not (np.all(np.isfinite(X_val)) and np.all(np.isfinite(y_val))):
            raise ValueError("validation data contain NaN or inf")
    in_scaler = MinMaxScaler.fit(X, names)
    out_scaler = MinMaxScaler.fit(y, [output_name])
    theta0 = initial_parameters(m, int(n_hidden), seed)
    W1, b1, w2, b2 = _split(theta0, m, int(n_hidden))
    template = BPNetwork(W1, b1, w2, float(b2[0]), in_scaler, out_scaler, names, output_name)
    return _Problem(
        template=template,
        Xn=torch.tensor(in_scaler.transform(X), dtype=torch.float64),
        yn=torch.tensor(out_scaler.transform(y), dtype=torch.float64),
        X_val=X_val,
        y_val=y_val,
    )


def train_lm(
    X, y, *, n_hidden: int, seed: int, settings: LMSettings | None = None, X_val=None, y_val=None,
    input_names: Sequence[str] | None = None, output_name: str = "y", num_threads: int = 1,
) -> TrainingResult:  # fmt: skip
    """Train an m-``n_hidden``-1 network by Levenberg-Marquardt on the normalised MSE.

    Parameters
    ----------
    X : array_like, shape (n, m)
        Training inputs, physical units; the input scaler is fitted on them.
    y : array_like, shape (n,)
        Training targets, physical unit; the output scaler is fitted on them.
    n_hidden : int
        Number of hidden neurons q.
    seed : int
        Seed of the initial parameters (:func:`initial_parameters`).
    settings : LMSettings, optional
        Defaults to ``LMSettings()``.
    X_val, y_val : array_like, optional
        Validation data (physical units) for early stopping; the best-validation
        network is returned, as ``trainlm`` does.
    input_names : sequence of str, optional
        Names of the input columns (default ``x0, x1, ...``).
    output_name : str
        Name of the output.
    num_threads : int
        Torch intra-op threads while training; results are bit-reproducible for a
        given machine, data, seed and thread count.

    Returns
    -------
    TrainingResult

    Notes
    -----
    Each epoch solves ``(J^T J + mu I) delta = J^T e`` (Cholesky) for the
    residual ``e = y_n_hat - y_n`` and its analytic Jacobian ``J`` (n, p), and
    tries ``theta - delta``.  A step that lowers the loss is accepted and
    ``mu *= mu_dec`` (floored at 1e-20); otherwise ``mu *= mu_inc`` and the step
    is retried, until ``mu > mu_max``.  Training stops on ``max_epochs``,
    ``goal``, ``min_grad`` (norm of ``2 J^T e / n``), ``mu_max`` or ``max_fail``
    consecutive epochs without a new best validation loss.  The torch thread
    count and deterministic-algorithms flag are set for the duration of the
    call (process-wide) and then restored.
    """
    settings = LMSettings() if settings is None else settings
    start = time.perf_counter()
    prob = _problem(X, y, X_val, y_val, n_hidden, seed, input_names, output_name)
    m, q = prob.template.n_inputs, prob.template.n_hidden

    J = torch.empty((prob.Xn.shape[0], prob.template.n_parameters), dtype=torch.float64)  # reused by every epoch
    with _torch_determinism(num_threads):
        run = levenberg_marquardt(
            lambda t: network_output(t, prob.Xn, n_inputs=m, n_hidden=q) - prob.yn,
            lambda t: output_jacobian(t, prob.Xn, n_inputs=m, n_hidden=q, out=J),
            torch.tensor(prob.template.parameter_vector(), dtype=torch.float64),
            settings,
            prob.val_mse if prob.X_val is not None else None,
        )
    return _result(
        prob, run.theta, run.epochs, run.best_epoch, run.stop_reason, start, run.history,
        method="lm", seed=seed, settings=dataclasses.asdict(settings),
    )  # fmt: skip


@dataclass(frozen=True, eq=False)
class LMRun:
    """Outcome of :func:`levenberg_marquardt`: parameters (best-validation ones when a validation
    loss was given), epochs run, history index of the returned parameters, stop reason, history."""

    theta: np.ndarray
    epochs: int
    best_epoch: int
    stop_reason: StopReason
    history: TrainingHistory


def levenberg_marquardt(residual, jacobian, theta0: torch.Tensor, settings: LMSettings, val_loss=None) -> LMRun:
    """Levenberg-Marquardt on the mean squared residual, trainlm-style.

    Parameters
    ----------
    residual : callable
        ``theta -> e`` (torch, shape (n,)), in normalised output units.
    jacobian : callable
        ``theta -> de/dtheta`` (torch, shape (n, p)).
    theta0 : torch.Tensor
        Initial parameters (float64).
    settings : LMSettings
        Damping schedule and stopping rules.
    val_loss : callable, optional
        ``theta (numpy) -> validation loss``; enables early stopping on ``max_fail`` and
        the return of the best-validation parameters.

    Notes
    -----
    Each epoch solves ``(J^T J + mu I) delta = J^T e`` (Cholesky) and tries
    ``theta - delta``.  A step that lowers the loss is accepted and ``mu *=
    mu_dec`` (floored at 1e-20); otherwise ``mu *= mu_inc`` and the step is
    retried, until ``mu > mu_max``.  Training stops on ``max_epochs``,
    ``goal``, ``min_grad`` (norm of ``2 J^T e / n``), ``mu_max`` or
    ``max_fail`` consecutive epochs without a new best validation loss.
    """
    theta = theta0.clone()
    p = theta.shape[0]
    eye = torch.eye(p, dtype=torch.float64)

    def loss(t: torch.Tensor) -> tuple[float, torch.Tensor]:
        e = residual(t)
        return float(torch.mean(e * e)), e

    mu = settings.mu0
    perf, e = loss(theta)  # the residual at theta is kept: the next epoch's Jacobian step needs it
    best_val, best_theta, best_epoch, fails = math.inf, theta.clone(), 0, 0
    train_h, val_h, mu_h = [], [], []

    def record(epoch: int) -> None:
        nonlocal best_val, best_theta, best_epoch, fails
        v = val_loss(theta.numpy()) if val_loss is not None else math.nan
        train_h.append(perf)
        val_h.append(v)
        mu_h.append(mu)
        if v < best_val:
            best_val, best_theta, best_epoch, fails = v, theta.clone(), epoch, 0
        elif val_loss is not None:
            fails += 1

    epoch = 0
    record(epoch)
    while True:
        if perf <= settings.goal:
            reason = StopReason.GOAL
            break
        if fails >= settings.max_fail:
            reason = StopReason.VALIDATION
            break
        if epoch >= settings.max_epochs:
            reason = StopReason.MAX_EPOCHS
            break
        J = jacobian(theta)
        JtJ, Jte = J.T @ J, J.T @ e
        if float(torch.linalg.vector_norm(Jte)) * 2.0 / e.shape[0] < settings.min_grad:
            reason = StopReason.MIN_GRAD
            break
        accepted = False
        while mu <= settings.mu_max:
            chol, info = torch.linalg.cholesky_ex(JtJ + mu * eye)
            if int(info) == 0:
                trial = theta - torch.cholesky_solve(Jte[:, None], chol)[:, 0]
                trial_perf, trial_e = loss(trial)
                if trial_perf < perf:  # NaN compares False: rejected
                    theta, perf, e, accepted = trial, trial_perf, trial_e, True
                    mu = max(mu * settings.mu_dec, _MU_FLOOR)
                    break
            mu *= settings.mu_inc
        if not accepted:
            reason = StopReason.MU_MAX
            break
        epoch += 1
        record(epoch)

    use_best = val_loss is not None
    final = (best_theta if use_best else theta).numpy().copy()
    history = TrainingHistory(np.array(train_h), np.array(val_h), np.array(mu_h))
    return LMRun(final, epoch, best_epoch if use_best else epoch, reason, history)


def train_adam(
    X, y, *, n_hidden: int, seed: int, lr: float = 1e-2, epochs: int = 1000, X_val=None, y_val=None,
    input_names: Sequence[str] | None = None, output_name: str = "y", num_threads: int = 1,
) -> TrainingResult:  # fmt: skip
    """Baseline: full-batch Adam on the same normalised MSE from the same initial parameters as :func:`train_lm`.

    Parameters
    ----------
    X, y, n_hidden, seed, X_val, y_val, input_names, output_name, num_threads
        As for :func:`train_lm`.  Validation data are only recorded, not used to stop.
    lr : float
        Adam step size, dimensionless (normalised parameter units).
    epochs : int
        Number of full-batch Adam updates.

    Returns
    -------
    TrainingResult
        With the last network, ``stop_reason`` ``MAX_EPOCHS`` and ``history.mu`` NaN.
    """
    start = time.perf_counter()
    prob = _problem(X, y, X_val, y_val, n_hidden, seed, input_names, output_name)
    m, q = prob.template.n_inputs, prob.template.n_hidden
    epochs = int(epochs)
    if epochs < 0 or not lr > 0:
        raise ValueError(f"need epochs >= 0 and lr > 0, got {epochs}, {lr}")
    with _torch_determinism(num_threads):
        theta = torch.tensor(prob.template.parameter_vector(), dtype=torch.float64, requires_grad=True)
        opt = torch.optim.Adam([theta], lr=lr)
        train_h, val_h = [], []
        for k in range(epochs + 1):
            opt.zero_grad()
            e = network_output(theta, prob.Xn, n_inputs=m, n_hidden=q) - prob.yn
            perf = torch.mean(e * e)
            train_h.append(float(perf.detach()))
            val_h.append(prob.val_mse(theta.detach().numpy()))
            if k == epochs:
                break
            perf.backward()
            opt.step()
        final_theta = theta.detach().numpy().copy()
    return _result(
        prob, final_theta, epochs, epochs, StopReason.MAX_EPOCHS, start,
        TrainingHistory(np.array(train_h), np.array(val_h), np.full(epochs + 1, np.nan)),
        method="adam", seed=seed, settings={"lr": float(lr), "epochs": epochs},
    )  # fmt: skip


def _result(
    prob: _Problem, theta: np.ndarray, epochs: int, best_epoch: int, reason: StopReason, start: float,
    history: TrainingHistory, *, method: str, seed: int, settings: dict[str, Any],
) -> TrainingResult:  # fmt: skip
    net = prob.template.with_parameters(theta)
    e = network_output(torch.tensor(theta), prob.Xn, n_inputs=net.n_inputs, n_hidden=net.n_hidden) - prob.yn
    return TrainingResult(
        network=net, history=history, epochs=epochs, best_epoch=best_epoch, stop_reason=reason,
        wall_time_s=time.perf_counter() - start, train_mse=float(torch.mean(e * e)),
        val_mse=None if prob.X_val is None else prob.val_mse(theta),
        method=method, seed=int(seed), settings=settings,
    )  # fmt: skip
