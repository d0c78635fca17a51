"""Bad input to wbc.Model raises wbc.WbcError (a ValueError) with the Rust message."""

from __future__ import annotations

import numpy as np
import pytest

import wbc

INERTIAL = '<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>'


def urdf(links: dict[str, str], joints: list[tuple[str, str, str, str]]) -> str:
    body = "".join(f'<link name="{n}">{i}</link>' for n, i in links.items())
    body += "".join(
        f'<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/><axis xyz="0 0 1"/></joint>'
        for n, t, p, c in joints
    )
    return f'<robot name="t">{body}</robot>'


ARM = urdf({"a": INERTIAL, "b": INERTIAL}, [("j", "revolute", "a", "b")])


@pytest.fixture
def floating() -> wbc.Model:
    return wbc.Model.from_urdf_string(ARM, floating_base=True)


def test_missing_file() -> None:
    with pytest.raises(wbc.WbcError, match=r"cannot read URDF file `/no/such.urdf`: No such file"):
        wbc.Model.from_urdf("/no/such.urdf")


def test_malformed_xml() -> None:
    with pytest.raises(wbc.WbcError, match="malformed URDF: "):
        wbc.Model.from_urdf_string('<robot name="x"><link name="a"></robot>')


def test_loop_and_two_roots() -> None:
    loop = urdf({"a": INERTIAL, "b": INERTIAL}, [("j1", "revolute", "a", "b"), ("j2", "revolute", "b", "a")])
    with pytest.raises(wbc.WbcError, match="not a tree: every link has a parent joint"):
        wbc.Model.from_urdf_string(loop)
    two_parents = urdf(
        {"a": INERTIAL, "b": INERTIAL, "c": INERTIAL},
        [("j1", "revolute", "a", "b"), ("j2", "revolute", "a", "c"), ("j3", "revolute", "c", "b")],
    )
    with pytest.raises(wbc.WbcError, match=r"link `b` is the child of two joints \(`j1` and `j3`\)"):
        wbc.Model.from_urdf_string(two_parents)
    forest = urdf({"a": INERTIAL, "b": INERTIAL, "c": INERTIAL}, [("j", "revolute", "a", "b")])
    with pytest.raises(wbc.WbcError, match=r"2 root links \(a, c\)"):
        wbc.Model.from_urdf_string(forest)


def test_joint_types() -> None:
    with pytest.raises(wbc.WbcError, match="unknown variant `ball`"):
        wbc.Model.from_urdf_string(ARM.replace("revolute", "ball"))
    with pytest.raises(wbc.WbcError, match="joint `j` has the unsupported type `planar`"):
        wbc.Model.from_urdf_string(ARM.replace("revolute", "planar"))


@pytest.mark.parametrize(
    ("mass", "inertia", "message"),
    [
        ("0", 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"', "joint `j` moves only massless links"),
        ("-2", 'ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"', "mass -2 is negative"),
        (
            "1",
            'ixx="0.1" ixy="0" ixz="0" iyy="-0.1" iyz="0" izz="0.1"',
            "the inertia tensor is neither positive definite nor zero",
        ),
    ],
)
def test_bad_inertia(mass: str, inertia: str, message: str) -> None:
    bad = f'<inertial><mass value="{mass}"/><inertia {inertia}/></inertial>'
    xml = urdf({"a": INERTIAL, "b": bad}, [("j", "revolute", "a", "b")])
    with pytest.raises(wbc.WbcError, match=f"link `b` has an invalid inertia: {message}"):
        wbc.Model.from_urdf_string(xml)


def test_wrong_lengths(floating: wbc.Model) -> None:
    with pytest.raises(wbc.WbcError, match="q has length 7, expected 8"):
        floating.set_state(np.zeros(7), np.zeros(7))
    with pytest.raises(wbc.WbcError, match="v has length 8, expected 7"):
        floating.set_state(floating.neutral_configuration(), np.zeros(8))
    with pytest.raises(wbc.WbcError, match="qdd has length 1, expected 7"):
        floating.inverse_dynamics(np.zeros(1))
    with pytest.raises(wbc.WbcError, match="armature has length 2, expected 1"):
        floating.set_armature([0.1, 0.2])


def test_inputs_must_be_vectors(floating: wbc.Model) -> None:
    with pytest.raises(wbc.WbcError, match="q must be a 1-D array of floats"):
        floating.set_state(np.zeros((2, 4)), np.zeros(7))
    with pytest.raises(wbc.WbcError, match="v must be a 1-D array of floats"):
        floating.set_state(floating.neutral_configuration(), "fast")


def test_non_finite_state(floating: wbc.Model) -> None:
    q = floating.neutral_configuration()
    q[7] = np.nan
    with pytest.raises(wbc.WbcError, match=r"q\[7\] is not finite \(NaN\)"):
        floating.set_state(q, np.zeros(7))
    with pytest.raises(wbc.WbcError, match=r"v\[0\] is not finite \(inf\)"):
        floating.set_state(floating.neutral_configuration(), np.r_[np.inf, np.zeros(6)])
    with pytest.raises(wbc.WbcError, match=r"qdd\[2\] is not finite"):
        floating.inverse_dynamics(np.r_[0, 0, -np.inf, np.zeros(4)])


def test_quaternion(floating: wbc.Model) -> None:
    q = floating.neutral_configuration()
    q[3:7] = [0.0, 0.0, 0.0, 0.0]
    with pytest.raises(wbc.WbcError, match="must be a unit quaternion"):
        floating.set_state(q, np.zeros(7))
    q[3:7] = [1.0005, 0.0, 0.0, 0.0]  # drift within 1e-3 is normalised
    floating.set_state(q, np.zeros(7))
    assert floating.state()[0][3] == 1.0


def test_unknown_names(floating: wbc.Model) -> None:
    with pytest.raises(wbc.WbcError, match="unknown frame `bb`; closest frames: b, a"):
        floating.frame_jacobian("bb")
    with pytest.raises(ValueError, match="unknown frame"):
        floating.frame_pose("nope")
    with pytest.raises(wbc.WbcError, match="unknown joint `jj`; closest movable joints: j"):
        wbc.Model.from_urdf_string(ARM, locked_joints={"jj": 0.0})


def test_errors_are_value_errors() -> None:
    assert issubclass(wbc.WbcError, ValueError)
