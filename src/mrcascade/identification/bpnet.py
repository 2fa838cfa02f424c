"""BP (multilayer perceptron) network of Section 2.2: m inputs, q tanh hidden neurons, one linear output.

A trained :class:`BPNetwork` holds numpy float64 weights and the min-max scalers of its inputs and
output (:mod:`.scaling`), and evaluates in numpy only.  It is trained by :mod:`.training`
(Levenberg-Marquardt, :mod:`.lm`, or Adam, in torch) and written and read by :mod:`.network_io`.
See ``docs/bpnet.md`` for the normalisation, the network's equations and the parameter vector.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from .network_io import read_network, write_network
from .scaling import MinMaxScaler, frozen_array

__all__ = [
    "BPNetwork",
    "FoldedWeights",
    "normalised_mse",
    "split_parameters",
]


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
        W1 = frozen_array(self.W1, 2, "W1")
        q, m = W1.shape
        b1 = frozen_array(self.b1, 1, "b1")
        w2 = frozen_array(self.w2, 1, "w2")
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
        W1, b1, w2, b2 = split_parameters(theta, self.n_inputs, self.n_hidden)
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

    # ---- persistence (the file format is in network_io)
    def save(self, path: str | os.PathLike, training: Mapping[str, Any] | None = None) -> Path:
        """Write the weights to ``path`` (``.npz``) and a JSON sidecar ``path.with_suffix(".json")``, returning
        ``path``; ``training`` (JSON-serialisable, e.g. :meth:`.training.TrainingResult.summary`) is stored in the
        sidecar.  See :func:`.network_io.write_network`."""
        return write_network(self, path, training)

    @classmethod
    def load(cls, path: str | os.PathLike, inputs: Sequence[str] | None = None) -> BPNetwork:
        """Read a network written by :meth:`save`, refusing a network whose input names are not ``inputs`` (when
        given) and a damaged or inconsistent pair of files.  See :func:`.network_io.read_network`."""
        return cls(**read_network(path, inputs))


def normalised_mse(net: BPNetwork, X, y) -> float:
    """Mean squared error of ``net`` on ``(X, y)`` in its normalised output units (dimensionless).

    The physical-unit MSE is :func:`mrcascade.metrics.mse` of ``net.predict(X)`` and ``y``.
    """
    y = np.asarray(y, dtype=np.float64)
    e = net.normalised_output(X) - net.output_scaler.transform(y)
    if e.shape != y.shape:
        raise ValueError(f"prediction shape {e.shape} differs from target shape {y.shape}")
    return float(np.mean(e**2))


def split_parameters(theta, m: int, q: int):
    """Views ``W1 (q, m), b1 (q,), w2 (q,), b2 (1,)`` of a flat parameter vector (numpy or torch)."""
    k = q * m
    return theta[:k].reshape(q, m), theta[k : k + q], theta[k + q : k + 2 * q], theta[k + 2 * q :]
