"""URDFs of the robots shipped by example-robot-data, ready for wbc and for MuJoCo.

MuJoCo does not resolve ``package://`` URIs, so :func:`urdf_text` replaces
``package://example-robot-data/robots/`` by the absolute path of the installed robots folder.
:func:`mujoco_urdf_text` adds the compiler options under which MuJoCo builds the same bodies
and inertias as :class:`wbc.Model`.
"""

from __future__ import annotations

import re
import site
import sys
from pathlib import Path

# name -> (path under the robots folder, floating base)
_ROBOTS: dict[str, tuple[str, bool]] = {
    "panda": ("panda_description/urdf/panda.urdf", False),
    "go2": ("go2_description/urdf/go2.urdf", True),
    "g1": ("g1_description/urdf/g1_29dof_rev_1_0.urdf", True),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", False),
    "talos": ("talos_data/robots/talos_reduced.urdf", True),
}

_PACKAGE = "package://example-robot-data/robots/"

#: Compiler options for MuJoCo: keep every link as a body (``fusestatic="false"``), drop
#: visual meshes, and use the URDF inertias exactly as written (no inertia from geoms, no
#: rebalancing), links without ``<inertial>`` being massless as in wbc.
MUJOCO_COMPILER = (
    '<mujoco><compiler fusestatic="false" discardvisual="true" '
    'inertiafromgeom="false" balanceinertia="false" boundmass="0" boundinertia="0"/></mujoco>'
)


def names() -> list[str]:
    """The names of the known robots."""
    return sorted(_ROBOTS)


def robots_dir() -> Path:
    """The installed ``example-robot-data/robots`` folder (from the ``example-robot-data`` wheel)."""
    candidates = [*site.getsitepackages(), site.getusersitepackages(), *sys.path]
    for base in candidates:
        path = Path(base) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if path.is_dir():
            return path
    raise ValueError(
        "example-robot-data is not installed (no cmeel.prefix/share/example-robot-data/robots "
        "in site-packages): pip install example-robot-data"
    )


def _entry(name: str) -> tuple[str, bool]:
    try:
        return _ROBOTS[name]
    except KeyError:
        raise ValueError(f"unknown robot {name!r}; known robots: {', '.join(names())}") from None


def urdf_path(name: str) -> Path:
    """Path of the robot's URDF file (its mesh paths are still ``package://`` URIs)."""
    return robots_dir() / _entry(name)[0]


def is_floating_base(name: str) -> bool:
    """Whether the robot is meant to have a free-floating base (legged robots, humanoids)."""
    return _entry(name)[1]


def urdf_text(name: str) -> str:
    """The robot's URDF with ``package://example-robot-data/robots/`` made absolute."""
    text = urdf_path(name).read_text()
    return text.replace(_PACKAGE, str(robots_dir()) + "/")


def with_mujoco_compiler(urdf: str, compiler: str = MUJOCO_COMPILER) -> str:
    """The URDF with MuJoCo's ``<mujoco><compiler .../></mujoco>`` block after ``<robot ...>``."""
    text, count = re.subn(r"(<robot\b[^>]*>)", lambda m: m.group(1) + compiler, urdf, count=1)
    if count != 1:
        raise ValueError("not a URDF: no <robot> element")
    return text


def mujoco_urdf_text(name: str) -> str:
    """:func:`urdf_text` with :data:`MUJOCO_COMPILER` added, for ``mujoco.MjSpec.from_string``."""
    return with_mujoco_compiler(urdf_text(name))
