"""Properties that hold for every input, tried with hypothesis (profile ``ci`` of ``conftest.py``:
derandomized, the same examples on every run).

- The measured-file parser turns any bytes into valid data or a :class:`DataError` naming the file.
- Measured file names and test conditions convert into each other without loss.
- :func:`validate_config` answers any nested value with the config or a :class:`ConfigError`.
- A network saved and loaded predicts exactly as before; a min-max scaler's inverse undoes it.
- The second-order block's transfer function, state space, first-order-hold response and
  zero-order-hold (ARX) form agree with python-control and scipy.
"""

from __future__ import annotations

import copy

import control
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy import signal

from mrcascade.config import ConfigError, load_config, validate_config
from mrcascade.data import (
    MEASURED_NAME,
    DamperData,
    DataError,
    MeasuredTestInfo,
    format_measured_name,
    parse_measured_name,
    read_measured_file,
)
from mrcascade.identification.bpnet import BPNetwork
from mrcascade.identification.linear_block import ARXModel, SecondOrder
from mrcascade.identification.scaling import MinMaxScaler

from .conftest import MEASURED, ROOT

GOOD = MEASURED / "calibration" / "5mm3Hz1A.txt"
GOOD_LINES = GOOD.read_bytes().splitlines(keepends=True)[:400]  # 0.4 s at 1 kHz: more than a 3 Hz cycle


# --------------------------------------------------------------------------- measured files


def _spoil(lines: list[bytes], edits: list[tuple[int, int, bytes]]) -> bytes:
    """``lines`` joined, each edit ``(position, deleted, inserted)`` applied at a fraction of the length."""
    blob = b"".join(lines)
    for pos, deleted, inserted in edits:
        at = pos % (len(blob) + 1)
        blob = blob[:at] + inserted + blob[at + deleted :]
    return blob


def _rows_text(rows: list[tuple[float, float, float, float]], sep: str) -> bytes:
    return "".join(sep.join(repr(v) for v in row) + "\n" for row in rows).encode()


def _with_times(times: np.ndarray) -> bytes:
    """The first lines of the good file with their time column replaced."""
    rows = [line.split() for line in GOOD_LINES[: len(times)]]
    return b"".join(b" ".join([repr(float(t)).encode(), *row[1:]]) + b"\n" for t, row in zip(times, rows, strict=True))


_numbers = st.floats(allow_nan=True, allow_infinity=True) | st.floats(-600, 600)
measured_bytes = st.one_of(
    st.binary(max_size=600),
    st.builds(_spoil, st.just(GOOD_LINES),
              st.lists(st.tuples(st.integers(0, 30_000), st.integers(0, 40), st.binary(max_size=12)), max_size=3)),
    st.builds(lambda k, tail: b"".join(GOOD_LINES[:k]) + tail, st.integers(0, 400), st.binary(max_size=40)),
    st.builds(_rows_text, st.lists(st.tuples(_numbers, _numbers, _numbers, _numbers), max_size=30),
              st.sampled_from([" ", "\t", ",", " , "])),
)  # fmt: skip


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return tmp_path_factory.mktemp("properties")


@settings(max_examples=300)
@given(blob=measured_bytes)
@example(blob=b"".join(GOOD_LINES))  # the unspoilt file: valid data
@example(blob=b"\xef\xbb\xbf" + b"".join(GOOD_LINES).replace(b"\n", b"\r\n"))  # BOM and CRLF: the same data
@example(blob=b"\x80")  # not UTF-8: was a UnicodeDecodeError
@example(blob=b"".join(GOOD_LINES).replace(b"-3.87", b"{-3.87", 1))  # a brace in an entry: was a str.format error
@example(blob=_with_times(np.r_[-1.7e308, np.arange(1, 399) * 1e-3, 1.7e308]))  # a span beyond the float range
@example(blob=_with_times(np.arange(400) * 1e-320))  # subnormal time steps: a velocity of infinite mm/s
def test_any_bytes_give_valid_data_or_a_data_error_naming_the_file(scratch, blob):
    path = scratch / GOOD.name
    path.write_bytes(blob)
    try:
        data = read_measured_file(path)
    except DataError as err:
        assert str(err).startswith(f"{path}: "), str(err)
        return
    assert isinstance(data, DamperData) and data.test_ids == [GOOD.stem]
    frame = data.frame
    assert len(frame) >= 10
    for column in ("time_s", "displacement_m", "velocity_m_s", "force_N"):
        assert np.isfinite(frame[column].to_numpy()).all(), column
    assert (np.diff(frame["time_s"].to_numpy()) > 0).all() and frame["time_s"].iloc[0] == 0.0


def test_the_unspoilt_lines_are_valid_data(scratch):
    """The property's other branch is reachable: the first 400 lines of the good file are a valid file."""
    path = scratch / GOOD.name
    path.write_bytes(b"".join(GOOD_LINES))
    assert len(read_measured_file(path).frame) == 400


# --------------------------------------------------------------------------- measured file names

_amplitudes = st.floats(min_value=0, exclude_min=True, allow_infinity=False, allow_nan=False)
_currents = st.floats(0.0, 2.0)


@given(amplitude=_amplitudes, frequency=_amplitudes, current=_currents)
@example(amplitude=25.0, frequency=0.5, current=0.75)
@example(amplitude=5e-324, frequency=1e300, current=2.0)
def test_a_formatted_name_parses_back_to_the_same_conditions(amplitude, frequency, current):
    name = format_measured_name(amplitude, frequency, current)
    assert MEASURED_NAME.match(name.removesuffix(".txt"))
    assert parse_measured_name(name) == MeasuredTestInfo(amplitude, frequency, current)


def test_the_formatter_writes_the_names_of_the_vendored_files():
    names = sorted(p.name for p in MEASURED.glob("*/*.txt"))
    assert len(names) == 25
    for name in names:
        info = parse_measured_name(name)
        assert format_measured_name(info.amplitude_mm, info.frequency_Hz, info.current_A) == name


@given(stem=st.from_regex(MEASURED_NAME))
@example(stem="025mm0x50Hz1x0A")  # leading and trailing zeros: another name of the same test
def test_a_parsed_name_formats_to_a_name_of_the_same_conditions(stem):
    try:
        info = parse_measured_name(f"{stem}.txt")
    except DataError as err:  # e.g. a current above 2 A or a zero amplitude
        assert str(err).startswith(f"{stem}.txt: ")
        return
    again = format_measured_name(info.amplitude_mm, info.frequency_Hz, info.current_A)
    assert parse_measured_name(again) == info


# --------------------------------------------------------------------------- configuration

_keys = st.text(max_size=6) | st.integers(-3, 3) | st.none() | st.booleans() | st.floats()  # YAML keys of any type
_words = st.sampled_from(["sine", "room", "bump10", "corrected", ".nan", "1e3"])  # words the config uses, and traps
_leaves = st.none() | st.booleans() | st.integers() | st.floats() | st.floats(-1e4, 1e4) | st.text(max_size=12) | _words
_values = st.recursive(_leaves, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(_keys, inner, max_size=4),
                       max_leaves=12)  # fmt: skip


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for k, v in enumerate(node):
            yield from _paths(v, (*prefix, k))


def _value_at(config, path):
    for key in path:
        config = config[key]
    return config


_DEFAULT = load_config(ROOT / "config" / "config.yaml")
CONFIG_PATHS = sorted((p for p in _paths(_DEFAULT) if p), key=repr)
CONFIG_VALUES = [_value_at(_DEFAULT, p) for p in CONFIG_PATHS]


def _answers_with_the_config_or_a_config_error(config):
    try:
        out = validate_config(config)
    except ConfigError as err:
        assert str(err).startswith("config key "), str(err)
    else:
        assert out is config


@given(value=_values)
@example(value=None)
@example(value={"seed": 1, 5: "x", "zz": 1})  # unknown keys of two types: was a TypeError
def test_validate_config_answers_any_value_with_a_config_error(value):
    _answers_with_the_config_or_a_config_error(value)


@settings(max_examples=400)
@given(data=st.data())
def test_validate_config_answers_a_config_with_one_value_replaced_with_a_config_error(default_config, data):
    """The default config with one value (or a whole section) replaced, a number scaled, a value swapped for
    another value of the config, or one key added or removed: the checks past the schema (cross-field rules)
    see configs that are nearly valid."""
    config = copy.deepcopy(default_config)
    path = data.draw(st.sampled_from(CONFIG_PATHS), label="path")
    parent = config
    for key in path[:-1]:
        parent = parent[key]
    old = parent[path[-1]]
    action = data.draw(st.sampled_from(["replace", "number", "scale", "swap", "delete", "add"]), label="action")
    if action == "replace":
        parent[path[-1]] = data.draw(_values, label="value")
    elif action == "number":
        parent[path[-1]] = data.draw(st.floats() | st.integers(-(10**6), 10**6), label="value")
    elif action == "scale" and isinstance(old, int | float) and not isinstance(old, bool):
        parent[path[-1]] = old * data.draw(st.sampled_from([0, -1, 0.5, 1.01, 2, 10]) | st.floats(0, 3), label="by")
    elif action == "swap":
        parent[path[-1]] = copy.deepcopy(data.draw(st.sampled_from(CONFIG_VALUES), label="value"))
    elif action == "delete" and isinstance(parent, dict):
        del parent[path[-1]]
    elif isinstance(parent, dict):
        parent[data.draw(_keys, label="key")] = data.draw(_values, label="value")
    _answers_with_the_config_or_a_config_error(config)


# --------------------------------------------------------------------------- networks and scalers

_weights = st.floats(-1e6, 1e6)


@st.composite
def networks(draw):
    m, q = draw(st.integers(1, 6), label="m"), draw(st.integers(1, 8), label="q")

    def array(*shape):
        return draw(hnp.arrays(np.float64, shape, elements=_weights))

    def scaler(k):
        lower = array(k)
        span = draw(hnp.arrays(np.float64, k, elements=st.floats(1e-6, 1e6)))
        return MinMaxScaler(lower, lower + span)

    names = draw(st.lists(st.text(max_size=8), min_size=m, max_size=m), label="names")
    return BPNetwork(array(q, m), array(q), array(q), draw(_weights), scaler(m), scaler(1), tuple(names),
                     draw(st.text(max_size=8), label="output name"))  # fmt: skip


@given(net=networks(), data=st.data())
def test_a_saved_network_loads_and_predicts_exactly_as_before(scratch, net, data):
    path = net.save(scratch / "net.npz", training={"epochs": 3})
    back = BPNetwork.load(path, inputs=net.input_names)
    X = data.draw(hnp.arrays(np.float64, (5, net.n_inputs), elements=_weights), label="X")
    np.testing.assert_array_equal(back.predict(X), net.predict(X))
    np.testing.assert_array_equal(back.parameter_vector(), net.parameter_vector())
    assert (back.input_names, back.output_name) == (net.input_names, net.output_name)
    for a, b in ((back.input_scaler, net.input_scaler), (back.output_scaler, net.output_scaler)):
        np.testing.assert_array_equal(a.lower, b.lower)
        np.testing.assert_array_equal(a.upper, b.upper)
    assert back.predict_sample(X[0]) == net.predict_sample(X[0])


_finite = st.floats(allow_nan=False, allow_infinity=False)


@given(bounds=st.lists(st.tuples(_finite, _finite).filter(lambda b: b[0] < b[1]), min_size=1, max_size=4),
       fractions=hnp.arrays(np.float64, (4, 4), elements=st.floats(0, 1)))  # fmt: skip
@example(bounds=[(0.0, 1.0), (-3.0, 1e-300)], fractions=np.full((4, 4), 0.5))  # an upper bound near zero
@example(bounds=[(-1e308, 1e308)], fractions=np.full((4, 4), 0.5))  # a span beyond the float range
def test_the_scaler_maps_its_range_onto_0_1_and_back(bounds, fractions):
    lower, upper = (np.array(v) for v in zip(*bounds, strict=True))
    with np.errstate(over="ignore"):
        finite_span = np.isfinite(upper - lower).all()
    if not finite_span:
        with pytest.raises(ValueError, match=r"column 0: .*span upper - lower"):
            MinMaxScaler(lower, upper)
        return
    scaler = MinMaxScaler(lower, upper)
    f = fractions[:, : len(bounds)]
    X = np.clip(lower * (1 - f) + upper * f, lower, upper)  # samples within the range
    Y = scaler.transform(X)
    assert ((Y >= 0) & (Y <= 1)).all()
    np.testing.assert_array_equal(scaler.transform(lower), np.zeros(len(bounds)))
    np.testing.assert_array_equal(scaler.transform(upper), np.ones(len(bounds)))
    tolerance = 4 * np.finfo(float).eps * np.maximum(np.abs(lower), np.abs(upper)) + 4 * 5e-324
    assert (np.abs(scaler.inverse(Y) - X) <= tolerance).all()


# --------------------------------------------------------------------------- the linear block

second_orders = st.builds(SecondOrder, st.floats(1.0, 5000.0), st.floats(0.05, 3.0), st.floats(0.1, 10.0))


@given(block=second_orders)
@example(block=SecondOrder(761.51, 0.4409, 0.99983))  # the paper's G(s), eq. (1)
@example(block=SecondOrder(100.0, 1.0, 1.0))  # a double real pole
def test_transfer_function_and_paper_state_space_are_one_system(block):
    wn, z, k = block.natural_frequency_rad_s, block.damping_ratio, block.dc_gain
    reference = control.tf([k * wn**2], [1.0, 2 * z * wn, wn**2])
    ss = block.paper_state_space()
    for s in (0.0, 1j * wn, 0.3 * wn + 2j * wn, 10j * wn):
        want = complex(reference(s))
        assert complex(block.tf()(s)) == pytest.approx(want, rel=1e-12)
        assert complex(control.ss2tf(ss)(s)) == pytest.approx(want, rel=1e-9)
        C, A, B = (np.asarray(m, dtype=complex) for m in (ss.C, ss.A, ss.B))
        assert complex((C @ np.linalg.solve(s * np.eye(2) - A, B))[0, 0]) == pytest.approx(want, rel=1e-9)
    back = SecondOrder.from_tf(reference)
    assert back.natural_frequency_rad_s == pytest.approx(wn, rel=1e-6)
    assert back.damping_ratio == pytest.approx(z, rel=1e-6)
    assert back.dc_gain == pytest.approx(k, rel=1e-9)


@given(block=second_orders, wn_dt=st.floats(0.01, 1.0),
       u=hnp.arrays(np.float64, 40, elements=st.floats(-3000, 3000)))  # fmt: skip
def test_the_first_order_hold_response_is_the_exact_response_to_a_piecewise_linear_input(block, wn_dt, u):
    dt = wn_dt / block.natural_frequency_rad_s
    ss = block.paper_state_space()
    A, B, C, D = (np.asarray(m, dtype=float) for m in (ss.A, ss.B, ss.C, ss.D))
    t = np.arange(len(u)) * dt
    x0 = np.array([u[0] / block.natural_frequency_rad_s**2, 0.0])  # the steady state of the first input
    _, y, _ = signal.lsim((A, B, C, D), u, t, X0=x0, interp=True)
    scale = max(1.0, float(np.max(np.abs(u)))) * block.dc_gain
    np.testing.assert_allclose(block.response(u, dt), y, rtol=1e-9, atol=1e-9 * scale)
    # the same discretisation as python-control's first-order hold, compared on the unit circle
    Phi, G0, G1, Cd = block.foh_matrices(dt)
    foh = control.c2d(block.tf(), dt, method="foh")
    for w in (0.0, 0.3, 1.0, 2.5):
        z = np.exp(1j * w)
        ours = Cd @ np.linalg.solve(z * np.eye(2) - Phi, (G0 - G1) + G1 * z)
        assert complex(ours) == pytest.approx(complex(foh(z)), rel=1e-8, abs=1e-12 * block.dc_gain)


@given(block=second_orders, wn_dt=st.floats(0.01, 1.0))
@example(block=SecondOrder(1.0, 1.0, 1.0), wn_dt=1.0)  # a rounding-level numerator term: was a scipy warning
def test_the_zero_order_hold_arx_form_converts_back_to_the_same_block(block, wn_dt):
    dt = wn_dt / block.natural_frequency_rad_s
    sys_d = control.c2d(block.tf(), dt, method="zoh")
    num, den = (np.asarray(c, dtype=float).ravel() for c in (sys_d.num[0][0], sys_d.den[0][0]))
    arx = ARXModel(den[1:] / den[0], num / den[0], dt)
    assert complex(arx.discrete_tf()(np.exp(0.5j))) == pytest.approx(complex(sys_d(np.exp(0.5j))), rel=1e-9)
    back = SecondOrder.from_tf(arx.continuous_tf())
    assert back.natural_frequency_rad_s == pytest.approx(block.natural_frequency_rad_s, rel=1e-6)
    assert back.damping_ratio == pytest.approx(block.damping_ratio, rel=1e-6)
    assert back.dc_gain == pytest.approx(block.dc_gain, rel=1e-6)
