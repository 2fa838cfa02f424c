"""The file format of a trained network: ``.npz`` weights and a JSON sidecar, and data fingerprints.

:func:`write_network` writes a :class:`~.bpnet.BPNetwork` (``BPNetwork.save``) as an uncompressed
``.npz`` with fixed timestamps, equal weights giving equal bytes, and a JSON sidecar holding the
architecture, the scalers, the SHA-256 of the weights and a training summary; :func:`read_network`
(``BPNetwork.load``) checks the pair before the network is built.  :func:`data_fingerprint` traces a
model file to the data it was fitted on.  See ``docs/bpnet.md`` for the network.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..data import atomic_write
from .scaling import MinMaxScaler

if TYPE_CHECKING:
    from .bpnet import BPNetwork

__all__ = ["FORMAT", "FORMAT_VERSION", "NPZ_KEYS", "data_fingerprint", "network_arrays", "read_network",
           "write_network"]  # fmt: skip

FORMAT = "mrcascade.bpnet"
FORMAT_VERSION = 1
NPZ_KEYS = ("W1", "b1", "w2", "b2", "input_lower", "input_upper", "output_lower", "output_upper")


def network_arrays(net: BPNetwork) -> dict[str, np.ndarray]:
    """The arrays of the ``.npz`` file of ``net``, by key (:data:`NPZ_KEYS`)."""
    return {
        "W1": net.W1, "b1": net.b1, "w2": net.w2, "b2": np.array(net.b2),
        "input_lower": net.input_scaler.lower, "input_upper": net.input_scaler.upper,
        "output_lower": net.output_scaler.lower, "output_upper": net.output_scaler.upper,
    }  # fmt: skip


def write_network(net: BPNetwork, path: str | os.PathLike, training: Mapping[str, Any] | None = None) -> Path:
    """Write ``net``'s weights to ``path`` (``.npz``) and a JSON sidecar ``path.with_suffix(".json")``.

    Parameters
    ----------
    net : BPNetwork
        The network.
    path : path-like
        Destination of the weights; must end in ``.npz``.
    training : mapping, optional
        JSON-serialisable training summary (e.g. :meth:`.training.TrainingResult.summary`) stored in the sidecar.

    Returns
    -------
    pathlib.Path
        ``path``.

    Notes
    -----
    Each file is written to a temporary sibling and moved into place with
    :func:`os.replace`, the weights first.  The ``.npz`` bytes depend only on
    the weights and bounds (fixed zip timestamps), and the sidecar records
    their SHA-256, which :func:`read_network` checks.
    """
    path = Path(path)
    if path.suffix != ".npz":
        raise ValueError(f"{path}: expected a .npz path")
    blob = _npz_bytes(network_arrays(net))
    meta = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "n_inputs": net.n_inputs,
        "n_hidden": net.n_hidden,
        "n_parameters": net.n_parameters,
        "activation": "tanh",
        "output_activation": "linear",
        "input_names": list(net.input_names),
        "output_name": net.output_name,
        "input_scaler": net.input_scaler.to_dict(),
        "output_scaler": net.output_scaler.to_dict(),
        "weights_file": path.name,
        "weights_sha256": hashlib.sha256(blob).hexdigest(),
        "training": None if training is None else dict(training),
    }
    text = json.dumps(meta, indent=2, sort_keys=True, allow_nan=False) + "\n"
    _write_atomic(path, blob)
    _write_atomic(path.with_suffix(".json"), text.encode())
    return path


def read_network(path: str | os.PathLike, inputs: Sequence[str] | None = None) -> dict[str, Any]:
    """Read the files written by :func:`write_network`: the arguments of :class:`~.bpnet.BPNetwork`, by name.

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
    if sorted(arrays) != sorted(NPZ_KEYS):
        raise ValueError(f"{path}: arrays {sorted(arrays)}, expected {sorted(NPZ_KEYS)}")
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
    return dict(
        W1=arrays["W1"], b1=arrays["b1"], w2=arrays["w2"], b2=float(arrays["b2"]),
        input_scaler=in_scaler, output_scaler=out_scaler, input_names=names, output_name=output_name,
    )  # fmt: skip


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
