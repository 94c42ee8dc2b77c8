"""The Python boundary of telesar._core: shapes, non-finite values, bad models."""

from __future__ import annotations

import ast
import inspect
import pickle
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

import telesar
from telesar import _core

from conftest import rotation_vector

DOF = 7
STUB = Path(telesar.__file__).parent / "_core.pyi"
GOOD = np.zeros(DOF)


@pytest.fixture
def calls(arm):
    """(name, callable(q, qd, qdd, F_ext_WT)) for every method that takes joint vectors."""
    return {
        "tool_pose": lambda q, qd, qdd, f: arm.tool_pose(q),
        "link_poses": lambda q, qd, qdd, f: arm.link_poses(q),
        "jacobian": lambda q, qd, qdd, f: arm.jacobian(q),
        "jacobian_dot_qdot": lambda q, qd, qdd, f: arm.jacobian_dot_qdot(q, qd),
        "inverse_dynamics": lambda q, qd, qdd, f: arm.inverse_dynamics(q, qd, qdd, f),
        "gravity_torques": lambda q, qd, qdd, f: arm.gravity_torques(q),
        "mass_matrix": lambda q, qd, qdd, f: arm.mass_matrix(q),
    }


def test_output_shapes_and_layout(arm):
    q = np.linspace(-0.3, 0.3, DOF)
    assert arm.tool_pose(q).shape == (4, 4)
    assert arm.link_poses(q).shape == (DOF, 4, 4)
    J = arm.jacobian(q)
    assert J.shape == (6, DOF) and J.flags.c_contiguous
    assert arm.jacobian_dot_qdot(q, q).shape == (6,)
    assert arm.inverse_dynamics(q, q, q).shape == (DOF,)
    assert arm.gravity_torques(q).shape == (DOF,)
    assert arm.mass_matrix(q).shape == (DOF, DOF)


def test_array_likes_accepted(arm):
    q = [0, 0.1, 0.2, 1, 0, 0, 0]  # ints and floats in a list
    np.testing.assert_array_equal(arm.tool_pose(q), arm.tool_pose(np.asarray(q, float)))
    np.testing.assert_array_equal(arm.tool_pose(tuple(q)), arm.tool_pose(np.asarray(q, float)))
    strided = np.zeros(2 * DOF)[::2]
    np.testing.assert_array_equal(arm.gravity_torques(strided), arm.gravity_torques(GOOD))
    np.testing.assert_array_equal(
        arm.inverse_dynamics(GOOD, GOOD, GOOD, None), arm.inverse_dynamics(GOOD, GOOD, GOOD)
    )


@pytest.mark.parametrize("arg", ["q", "qd", "qdd"])
@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (np.zeros(6), r"must have shape \(7,\), got \(6,\)"),
        (np.zeros((7, 1)), r"must have shape \(7,\), got \(7, 1\)"),
        (np.float64(0.0), r"must have shape \(7,\), got \(\)"),
        ([0, 0, 0, np.nan, 0, 0, 0], "must be finite, got nan at flat index 3"),
        ([0, 0, 0, 0, 0, 0, np.inf], "must be finite, got inf at flat index 6"),
        ([[0.0], [0.0, 1.0]] + [0.0] * 5, "must be an array of floats"),
        (None, "must be an array of floats, got None"),
    ],
)
def test_bad_joint_vectors_raise_value_error(calls, arg, bad, message):
    args = {"q": GOOD, "qd": GOOD, "qdd": GOOD}
    args[arg] = bad
    uses = {
        "q": list(calls),
        "qd": ["jacobian_dot_qdot", "inverse_dynamics"],
        "qdd": ["inverse_dynamics"],
    }[arg]
    for name in uses:
        with pytest.raises(ValueError, match=f"^{arg} {message}"):
            calls[name](args["q"], args["qd"], args["qdd"], None)


@pytest.mark.parametrize(
    ("bad", "dtype"),
    [
        (np.zeros(DOF) + 1j, "complex128"),
        (np.zeros(DOF, np.complex64), "complex64"),
        (np.array(["0.5"] * DOF), "<U3"),
        (["0.5"] * DOF, "<U3"),
        (np.array([b"0"] * DOF), "|S1"),
        (np.zeros(DOF, "datetime64[s]"), "datetime64[s]"),
        (np.zeros(DOF, "timedelta64[ms]"), "timedelta64[ms]"),
        (np.zeros(DOF, [("x", float)]), "[('x', '<f8')]"),
        ([0, None, 0, 0, 0, 0, 0], "object"),
    ],
)
def test_arrays_of_non_real_numbers_raise_type_error(calls, bad, dtype):
    # Complex parts, strings, dates and records are never read as numbers.
    for name, call in calls.items():
        with pytest.raises(TypeError) as info:
            call(bad, GOOD, GOOD, None)
        expected = f"q must be an array of real numbers (float, int or bool), got dtype {dtype}"
        assert str(info.value) == expected, name
    with pytest.raises(TypeError, match="^qd must be .* got dtype complex128"):
        calls["inverse_dynamics"](GOOD, GOOD + 1j, GOOD, None)
    with pytest.raises(TypeError, match="^F_ext_WT must be .* got dtype complex128"):
        calls["inverse_dynamics"](GOOD, GOOD, GOOD, np.zeros(6) + 1j)


def test_bool_int_and_unmasked_arrays_convert(arm):
    q = np.array([0, 1, 0, 1, 0, 0, 1])
    expected = arm.tool_pose(q.astype(float))
    for same in (
        q.astype(bool),
        q.astype(np.int32),
        q.astype(np.uint8),
        np.ma.array(q, dtype=float),
    ):
        np.testing.assert_array_equal(arm.tool_pose(same), expected)
    np.testing.assert_array_equal(arm.tool_pose(np.ma.array(q, mask=np.zeros(DOF))), expected)


def test_masked_entries_raise_value_error(arm):
    q = np.ma.array(np.zeros(DOF), mask=[0, 0, 1, 0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"^q has masked entries; pass a plain array"):
        arm.tool_pose(q)
    with pytest.raises(ValueError, match=r"^qdd has masked entries"):
        arm.inverse_dynamics(GOOD, GOOD, q)


def test_redundancy_values_are_the_enumerators():
    assert _core.Redundancy(0) == _core.Redundancy.JOINT_PD
    assert _core.Redundancy(1) == _core.Redundancy.PSEUDO_INVERSE
    for bad in (7, -1, 2):
        with pytest.raises(
            ValueError,
            match=f"Redundancy value must be 0 .JOINT_PD. or 1 .PSEUDO_INVERSE., got {bad}",
        ):
            _core.Redundancy(bad)


def test_wrist_sensor_setters_check_shapes():
    sensor = _core.WristSensor()
    with pytest.raises(ValueError, match=r"^hand_com_S must have shape \(3,\), got \(2,\)$"):
        sensor.hand_com_S = np.zeros(2)
    with pytest.raises(ValueError, match=r"^hand_I_com_S must have shape \(3, 3\), got \(3,\)$"):
        sensor.hand_I_com_S = np.zeros(3)
    with pytest.raises(ValueError, match=r"^hand_com_S must be finite"):
        sensor.hand_com_S = [0.0, np.nan, 0.0]
    with pytest.raises(ValueError, match=r"^hand_mass must be a number, got shape \(2,\)$"):
        sensor.hand_mass = np.zeros(2)
    with pytest.raises(TypeError, match="^hand_mass must be a number, got str$"):
        sensor.hand_mass = "heavy"
    sensor.hand_mass = np.float64(0.25)
    assert sensor.hand_mass == 0.25
    sensor.hand_com_S = [0.1, 0.2, 0.3]
    sensor.hand_I_com_S = np.eye(3) * 0.01
    np.testing.assert_array_equal(sensor.hand_com_S, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(sensor.hand_I_com_S, np.eye(3) * 0.01)


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (np.zeros(3), r"F_ext_WT must have shape \(6,\)"),
        ([0, 0, np.nan, 0, 0, 0], "F_ext_WT must be finite"),
    ],
)
def test_bad_wrench_raises_value_error(arm, bad, message):
    with pytest.raises(ValueError, match=message):
        arm.inverse_dynamics(GOOD, GOOD, GOOD, bad)


def _one_link(**overrides) -> _core.Link:
    link = _core.Link()
    link.joint_name = "j"
    link.mass = 1.0
    link.I_com_B = np.eye(3) * 0.01
    for key, value in overrides.items():
        setattr(link, key, value)
    return link


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"axis_B": np.zeros(3)}, "joint axis"),
        ({"axis_B": np.array([np.nan, 0, 1])}, "joint axis"),
        ({"mass": -1.0}, "mass"),
        ({"mass": np.inf}, "mass"),
        ({"I_com_B": np.diag([1.0, 1.0, -1.0])}, "positive semi-definite"),
        ({"I_com_B": np.array([[1.0, 0.5, 0], [0, 1.0, 0], [0, 0, 1.0]])}, "symmetric"),
        ({"com_B": np.array([0, np.nan, 0])}, "centre of mass"),
        ({"armature": -0.1}, "armature"),
        ({"q_min": 1.0, "q_max": -1.0}, "q_min <= q_max"),
        ({"tau_max": 0.0}, "tau_max"),
        ({"q_ref": np.nan}, "q_ref"),
    ],
)
def test_bad_links_rejected(overrides, message):
    with pytest.raises(ValueError, match=f"link 0 \\('j'\\): .*{message}"):
        _core.ArmModel([_one_link(**overrides)], 0, np.eye(4), [0, 0, -9.81])


def test_bad_model_arguments_rejected():
    link = _one_link()
    with pytest.raises(ValueError, match="number of joints"):
        _core.ArmModel([], 0, np.eye(4), [0, 0, -9.81])
    with pytest.raises(ValueError, match="tool_link"):
        _core.ArmModel([link], 1, np.eye(4), [0, 0, -9.81])
    with pytest.raises(ValueError, match="gravity must be finite"):
        _core.ArmModel([link], 0, np.eye(4), [0, np.nan, -9.81])
    with pytest.raises(ValueError, match="X_BT must be homogeneous"):
        _core.ArmModel([link], 0, np.ones((4, 4)), [0, 0, -9.81])
    skewed = np.eye(4)
    skewed[0, 1] = 0.5
    with pytest.raises(ValueError, match="X_BT is not a finite rigid transform"):
        _core.ArmModel([link], 0, skewed, [0, 0, -9.81])
    with pytest.raises(ValueError, match=r"X_PB must have shape \(4, 4\)"):
        link.X_PB = np.eye(3)
    with pytest.raises(ValueError, match="number of joints"):
        _core.ArmModel([link] * (telesar.MAX_DOF + 1), 0, np.eye(4), [0, 0, -9.81])


# An integer argument too large for its C++ type, one per binding file: a one-line ValueError
# with the value and the range, never pybind11's list of every overload.
HUGE = {
    "ArmModel tool_link": lambda arm: _core.ArmModel([_one_link()], 2**40, np.eye(4), [0, 0, 0]),
    "Redundancy": lambda arm: _core.Redundancy(2**70),
    "ImpedanceController joint": lambda arm: _core.ImpedanceController(
        arm, _core.Redundancy.JOINT_PD, 2**31
    ),
    "set_disturbance_observer": lambda arm: _core.ImpedanceController(
        arm, _core.Redundancy.PSEUDO_INVERSE, -1
    ).set_disturbance_observer(10.0, 0.001, 2**40),
    "SensorModel dof": lambda arm: _core.SensorModel(2**70, 4096, False, 1.0, 0, 0.001),
    "LinkReceiver side": lambda arm: _core.LinkReceiver(-(2**63)),
    "Channel seed": lambda arm: _core.Channel(seed=2**64),
    "Channel negative seed": lambda arm: _core.Channel(seed=-1),
    "encode_master_packet seq": lambda arm: _core.encode_master_packet(
        2**32, 0.0, np.zeros(3), [1, 0, 0, 0], np.zeros(3)
    ),
    "cia402_rpdo1": lambda arm: _core.cia402_rpdo1(2**70, 0.0, 1.0),
    "damiao_float_to_uint": lambda arm: _core.damiao_float_to_uint(0.0, -1.0, 1.0, 2**64),
    "real_array shape": lambda arm: _core.real_array(np.zeros(3), "x", (2**70,)),
}


@pytest.mark.parametrize("call", HUGE.values(), ids=HUGE.keys())
def test_an_integer_out_of_its_range_is_one_value_error(arm, call):
    with pytest.raises(
        ValueError, match=r"(out of range: -?\d+ is not|integer) in \[-?\d+, \d+\]"
    ) as e:
        call(arm)
    assert "incompatible" not in str(e.value)


def test_a_named_integer_out_of_range_names_itself():
    with pytest.raises(ValueError, match=r"resync_after must be an integer in \[-2147483648, "):
        _core.LinkReceiver(0, {"resync_after": 2**40})
    with pytest.raises(TypeError, match="max_per_poll must be an integer, got float"):
        _core.LinkReceiver(0, {"max_per_poll": 1.5})


def test_integers_convert_from_numpy_and_floats_do_not(arm):
    controller = _core.ImpedanceController(arm, _core.Redundancy.JOINT_PD, np.int64(2))
    assert controller.joint == 2
    with pytest.raises(TypeError, match="incompatible constructor arguments"):
        _core.ImpedanceController(arm, _core.Redundancy.JOINT_PD, 2.0)  # as pybind11 refuses


@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
def test_every_pickle_protocol_round_trips_or_refuses(arm, protocol):
    """Protocols 0 and 1 used to abort the interpreter (pybind11_object(self) in copyreg)."""
    again = pickle.loads(pickle.dumps(arm, protocol=protocol))
    assert type(again) is type(arm)
    np.testing.assert_array_equal(again.gravity_torques(GOOD), arm.gravity_torques(GOOD))
    assert pickle.loads(pickle.dumps(_one_link(), protocol=protocol)).mass == 1.0
    with pytest.raises(TypeError, match="cannot pickle 'SafetySupervisor' object"):
        pickle.dumps(_core.SafetySupervisor(arm, 0.001), protocol=protocol)


def test_axis_is_normalised():
    arm = _core.ArmModel([_one_link(axis_B=np.array([0.0, 0.0, 2.0]))], 0, np.eye(4), [0, 0, 0])
    np.testing.assert_allclose(arm.links[0].axis_B, [0, 0, 1])
    np.testing.assert_allclose(arm.jacobian([0.3])[3:, 0], [0, 0, 1])


def test_rotation_vector_matches_mujoco():
    rng = np.random.default_rng(0)
    for angle in [0.0, 1e-9, 0.3, 2.0, np.pi - 1e-7, np.pi]:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        quat = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, quat)
        ours = _core.rotation_vector(R.reshape(3, 3))
        if angle > np.pi - 1e-6:  # axis sign is arbitrary at pi
            np.testing.assert_allclose(np.abs(ours), np.abs(angle * axis), atol=1e-6)
        else:
            np.testing.assert_allclose(ours, rotation_vector(R.reshape(3, 3)), atol=1e-12)
    with pytest.raises(ValueError, match="R must be a rotation matrix"):
        _core.rotation_vector(2 * np.eye(3))


def test_type_stub_covers_the_module():
    tree = ast.parse(STUB.read_text())
    stubbed = {n.name for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    stubbed |= {n.target.id for n in tree.body if isinstance(n, ast.AnnAssign)}
    assert {name for name in dir(_core) if not name.startswith("_")} - stubbed == set()
    # Every method and property of every class too.
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            stubbed_members = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
            stubbed_members |= {n.target.id for n in node.body if isinstance(n, ast.AnnAssign)}
            actual = {m for m in vars(getattr(_core, node.name)) if not m.startswith("_")}
            assert actual - stubbed_members == set(), node.name


def _parameters(line: str) -> tuple[str, ...]:
    """The parameter names of one pybind11 signature line ``name(a: T, b: T = x) -> R``."""
    start = line.index("(")
    parts, depth, quote, begin = [], 0, None, start + 1
    for k in range(start + 1, len(line)):
        c = line[k]
        if quote:
            quote = None if c == quote else quote
        elif c in "'\"":
            quote = c
        elif c in "([{":
            depth += 1
        elif c in ")]}" and depth:
            depth -= 1
        elif c in ",)" and not depth:
            parts.append(line[begin:k])
            begin = k + 1
            if c == ")":
                break
    return tuple(p.split(":")[0].split("=")[0].strip() for p in parts if p.strip())


def _binding_signatures(obj, name: str) -> set[tuple[str, ...]]:
    """The parameter names of every signature (overloads too) pybind11 wrote for ``obj``."""
    lines = [ln.lstrip("0123456789. ") for ln in (obj.__doc__ or "").splitlines()]
    found = {_parameters(ln) for ln in lines if ln.startswith(name + "(")}
    return found - {("*args", "**kwargs")}


def _stubbed_functions(body):
    """(name, parameter names) of the stub's functions and methods (properties left out)."""
    for node in body:
        if not isinstance(node, ast.FunctionDef):
            continue
        if node.name.startswith("_") and node.name != "__init__":
            continue
        decorators = [getattr(d, "id", getattr(d, "attr", "")) for d in node.decorator_list]
        if "property" in decorators or "setter" in decorators:
            continue
        args = node.args
        names = [a.arg for a in args.posonlyargs] + ["/"] * bool(args.posonlyargs)
        names += [a.arg for a in args.args] + ["*"] * bool(args.kwonlyargs)
        yield node.name, tuple(names + [a.arg for a in args.kwonlyargs])


def test_type_stub_parameter_names_are_the_bindings():
    # The stub is kept by hand: an argument renamed in a binding (f_ext -> F_ext_WT) must be
    # renamed in it too. Every stubbed signature is one the module has.
    tree = ast.parse(STUB.read_text())
    checked = 0
    for node in tree.body:
        owner = getattr(_core, node.name) if isinstance(node, ast.ClassDef) else _core
        body = node.body if isinstance(node, ast.ClassDef) else [node]
        for name, names in _stubbed_functions(body):
            signatures = _binding_signatures(getattr(owner, name), name)
            if signatures:  # an enum's __init__ made by pybind11 has none
                assert names in signatures, f"{node.name}.{name}{names}: module has {signatures}"
                checked += 1
    assert checked > 50


# A pybind11 signature line of a docstring ("name(a: T) -> R", "1. name(...)") and its header.
_SIGNATURE = re.compile(r"^(\d+\. )?\w+\(.*\)( -> .*)?$")


def _words(text: str) -> str:
    return " ".join(text.split())


def _bound_doc(obj) -> str:
    """What a binding's docstring says, without pybind11's signature lines."""
    text = inspect.cleandoc(getattr(obj, "__doc__", None) or "")
    kept = [line for line in text.splitlines() if not _SIGNATURE.match(line.strip())]
    return _words("\n".join(line for line in kept if line.strip() != "Overloaded function."))


def _stub_docs() -> dict[str, str | None]:
    """Every stubbed class, function and method by dotted name, with its docstring."""
    docs: dict[str, str | None] = {}
    for node in ast.parse(STUB.read_text()).body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            docs[node.name] = ast.get_docstring(node)
        for member in node.body if isinstance(node, ast.ClassDef) else []:
            if isinstance(member, ast.FunctionDef):
                name = f"{node.name}.{member.name}"
                docs[name] = docs.get(name) or ast.get_docstring(member)  # a property's getter
    return docs


def test_type_stub_docstrings_are_the_bindings():
    # The API reference (docs/api/core.md) is rendered from the stub: every docstring in it is the
    # binding's own, word for word, and no binding's docstring is left out of it.
    stub = _stub_docs()
    for name, doc in stub.items():
        owner, _, member = name.rpartition(".")
        obj = (
            inspect.getattr_static(getattr(_core, owner), member) if owner else getattr(_core, name)
        )
        if doc is not None:
            assert _words(doc) in _bound_doc(obj), name
    for name in (n for n in dir(_core) if not n.startswith("_")):
        obj = getattr(_core, name)
        if not (inspect.isclass(obj) or inspect.isbuiltin(obj)):
            continue  # a constant: its type's docstring
        members = vars(obj).items() if inspect.isclass(obj) else []
        assert stub.get(name) or not _bound_doc(obj), name
        for member, attr in members:
            documented = callable(attr) or isinstance(attr, property)  # not an enum's values
            if not member.startswith("_") and documented and _bound_doc(attr):
                assert stub.get(f"{name}.{member}"), f"{name}.{member}"
