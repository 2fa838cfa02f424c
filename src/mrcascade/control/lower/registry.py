"""The controller registry and the compiled dispatch from a controller's key to its functions.

A loop calls ``lower_start(key, ...)``, ``lower_demand(key, ...)`` and ``lower_current(key, ...)`` with
the key of a registered controller as a compile-time string (``numba.literally``): each loop is compiled,
and cached, once per controller, with the controller's functions inlined.  The key is the name and a
hash of the controller module's source, so that an edited controller is compiled anew.
"""

from __future__ import annotations

import hashlib
import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from numba import typeof, types
from numba.extending import overload

from .. import kernels as kn

__all__ = [
    "ControllerContext",
    "LowerLevel",
    "controller",
    "keyed_call",
    "register",
    "registered",
    "style",
    "tracking_controllers",
    "unregister",
]


@dataclass(frozen=True)
class ControllerContext:
    """What a controller's parameters may be built from.

    Parameters
    ----------
    law : TripleStepLaw
        The triple-step law at the control rate (its ``dt`` is the control sample time [s]).
    current_range_A : (float, float)
        Admissible coil current [A].
    passive_current_A : float
        Current of the passive baseline [A].
    settings : mapping
        Per-controller settings by controller name (config ``control.lower_levels``).
    """

    law: object
    current_range_A: tuple[float, float] = (0.0, 1.0)
    passive_current_A: float = 0.0
    settings: Mapping[str, Mapping] = field(default_factory=dict)

    @property
    def dt_s(self) -> float:
        """Control sample time [s]."""
        return float(self.law.dt)


def no_parameters(context: ControllerContext) -> np.ndarray:
    """The parameters of a controller that has none."""
    return np.zeros(0)


@dataclass(frozen=True, kw_only=True)
class LowerLevel:
    """A lower-level controller (the registry entry; see ``docs/controllers.md``).

    Parameters
    ----------
    name : str
        Registry name, used in tables and configs (``cascade``).
    label : str
        Label of figure legends (``cascaded control``).
    current, start, demand : numba dispatchers
        ``current(p, s, u, sig, diag, Wi1, bi1, wi2, bi2) -> i`` at every network update (the coil current
        [A]); ``start(p, s, sig)`` at the first control step (by default nothing); ``demand(p, s, sig, diag)
        -> u`` at every control step (the desired static force [N]; by default the desired force itself).
        ``sig`` and ``diag`` follow :data:`mrcascade.control.kernels.SIG_NAMES` and ``DIAG_NAMES``.
    n_state : int
        Length of its float64 state vector, zeroed at the start of every run (default 1).
    parameters : callable
        ``parameters(context) -> numpy.ndarray``: its float64 parameter vector (default: none).
    tracks_force : bool
        Whether it tracks a desired force (run in the tracking studies); False for the passive damper.
    uses_inverse : bool
        Whether ``current`` uses the inverse network and the force band (the loop then computes the band).
    uses_reference_derivatives : bool
        Whether ``demand`` reads the first and second derivatives of the desired force.
    initial_current : callable, optional
        ``initial_current(context) -> float``: the current the damper has settled at before a run [A];
        by default the lowest admissible current.
    law : callable, optional
        ``law(context) -> TripleStepLaw``: the law at the controller's own rate, whose ``dt`` is its control
        period (a whole number of the loop's steps) and whose poles the loop's observer follows; by default
        ``context.law`` (the loop's rate).
    color, linestyle : str
        Its line style in figures (matplotlib; no color: the next of the color cycle).
    """

    name: str
    label: str
    current: object
    n_state: int = 1
    parameters: Callable[[ControllerContext], np.ndarray] = no_parameters
    start: object = kn.no_start
    demand: object = kn.reference_demand
    tracks_force: bool = True
    uses_inverse: bool = True
    uses_reference_derivatives: bool = False
    initial_current: Callable[[ControllerContext], float] | None = None
    law: Callable[[ControllerContext], object] | None = None
    color: str | None = None
    linestyle: str = "-"
    key: str = ""

    def parameter_vector(self, context: ControllerContext) -> np.ndarray:
        p = np.ascontiguousarray(self.parameters(context), dtype=np.float64)
        if p.ndim != 1 or not np.all(np.isfinite(p)):
            raise ValueError(f"controller {self.name}: parameters must be a finite 1-D vector, got {p!r}")
        return p if p.size else np.zeros(1)  # numba needs one element to type the array

    def control_law(self, context: ControllerContext):
        """The law at the controller's rate (:attr:`law`; ``context.law`` by default)."""
        return context.law if self.law is None else self.law(context)

    def start_current(self, context: ControllerContext) -> float:
        """The current before the first control step [A] (:attr:`initial_current`)."""
        if self.initial_current is None:
            return float(context.current_range_A[0])
        return float(self.initial_current(context))


_REGISTRY: dict[str, LowerLevel] = {}
_BY_KEY: dict[str, LowerLevel] = {}


def register(entry: LowerLevel) -> LowerLevel:
    """Add ``entry`` to the registry (its key: its name and a hash of the modules of its functions)."""
    if entry.name in _REGISTRY:
        raise ValueError(f"a controller named {entry.name!r} is registered already")
    modules = {inspect.getmodule(f.py_func) for f in (entry.start, entry.demand, entry.current)}
    modules.update(inspect.getmodule(f) for f in (entry.parameters, entry.law) if f is not None)
    source = "".join(
        inspect.getsource(m) for m in sorted((m for m in modules if m is not None), key=lambda m: m.__name__)
    )
    key = f"{entry.name}@{hashlib.sha256(source.encode()).hexdigest()[:12]}"
    entry = LowerLevel(**{**entry.__dict__, "key": key})
    _REGISTRY[entry.name] = entry
    _BY_KEY[key] = entry
    return entry


def unregister(name: str) -> None:
    """Remove the controller ``name`` from the registry (a test's temporary controller)."""
    entry = _REGISTRY.pop(name)
    _BY_KEY.pop(entry.key, None)


def controller(name: str) -> LowerLevel:
    """The registered controller ``name``; ``ValueError`` naming the registered ones otherwise."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"no controller named {name!r}; registered: {sorted(_REGISTRY)}") from None


def registered() -> list[str]:
    """Names of every registered controller, in registration order."""
    return list(_REGISTRY)


def style(name: str) -> dict:
    """Keyword arguments of a matplotlib line for controller ``name``: ``label``, ``ls`` and ``color``."""
    entry = controller(name)
    out = {"label": entry.label, "ls": entry.linestyle}
    if entry.color is not None:
        out["color"] = entry.color
    return out


def tracking_controllers(first: tuple[str, ...] = ()) -> list[str]:
    """Names of the registered controllers that track a desired force: those of ``first`` (in that order,
    a study's historical order), then the others in registration order."""
    tracking = [n for n, c in _REGISTRY.items() if c.tracks_force]
    missing = [n for n in first if n not in tracking]
    if missing:
        raise ValueError(f"not registered tracking controllers: {missing}")
    return [*first, *(n for n in tracking if n not in first)]


# --------------------------------------------------------------------------- compiled dispatch


def lower_start(key, p, s, sig):  # pragma: no cover - replaced by the overload in compiled code
    raise NotImplementedError("called from compiled loops only")


def lower_demand(key, p, s, sig, diag):  # pragma: no cover
    raise NotImplementedError("called from compiled loops only")


def lower_current(key, p, s, u, sig, diag, Wi1, bi1, wi2, bi2):  # pragma: no cover
    raise NotImplementedError("called from compiled loops only")


def _entry(key) -> LowerLevel | None:
    if not isinstance(key, types.StringLiteral):
        return None
    return _BY_KEY[key.literal_value]


@overload(lower_start)
def _start(key, p, s, sig):
    entry = _entry(key)
    if entry is None:
        return None
    fn = entry.start

    def impl(key, p, s, sig):
        fn(p, s, sig)

    return impl


@overload(lower_demand)
def _demand(key, p, s, sig, diag):
    entry = _entry(key)
    if entry is None:
        return None
    fn = entry.demand

    def impl(key, p, s, sig, diag):
        return fn(p, s, sig, diag)

    return impl


@overload(lower_current)
def _current(key, p, s, u, sig, diag, Wi1, bi1, wi2, bi2):
    entry = _entry(key)
    if entry is None:
        return None
    fn = entry.current

    def impl(key, p, s, u, sig, diag, Wi1, bi1, wi2, bi2):
        return fn(p, s, u, sig, diag, Wi1, bi1, wi2, bi2)

    return impl


# --------------------------------------------------------------------------- calling a loop with a key

_ENTRY_POINTS: dict[tuple, object] = {}


def keyed_call(dispatcher, key: str, *args):
    """``dispatcher(key, *args)`` for a loop that takes a controller's key as a compile-time string, without
    numba's per-call retyping of the key (a fifth of a second per call): the compiled entry point of the
    specialisation for ``key`` and the argument types is looked up once and called directly."""
    types_ = tuple(typeof(a) for a in args)
    entry = _ENTRY_POINTS.get((dispatcher, key, types_))
    if entry is None:
        dispatcher(key, *args)  # compiles, or loads from the cache, the specialisation
        literal = types.literal(key)
        for sig, cres in dispatcher.overloads.items():
            if sig[0] == literal and tuple(sig[1:]) == types_:
                _ENTRY_POINTS[(dispatcher, key, types_)] = cres.entry_point
                return None
        raise RuntimeError(f"no compiled specialisation of {dispatcher} for {key!r}")  # pragma: no cover
    return entry(key, *args)
