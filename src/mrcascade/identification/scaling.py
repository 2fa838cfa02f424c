"""Min-max scaling of a network's inputs and output onto [0, 1], fitted on the training data.

A :class:`MinMaxScaler` maps each column of ``[lower, upper]`` onto ``[0, 1]``; the BP networks
(:mod:`.bpnet`) work in those normalised coordinates.  See ``docs/bpnet.md`` for the equations.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["MinMaxScaler", "frozen_array"]


def frozen_array(x, ndim: int, what: str) -> np.ndarray:
    """A read-only float64 copy of ``x``; ``ValueError`` naming ``what`` unless it has ``ndim`` dimensions."""
    a = np.array(x, dtype=np.float64)
    if a.ndim != ndim:
        raise ValueError(f"{what} must have {ndim} dimension(s), got shape {a.shape}")
    a.setflags(write=False)
    return a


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
        lower = frozen_array(self.lower, 1, "lower")
        upper = frozen_array(self.upper, 1, "upper")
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
