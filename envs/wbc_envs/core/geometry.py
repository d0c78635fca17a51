"""Collision geometry: capsules, STL meshes, and the fit of one to the other.

The environments collide capsules only (fast in MuJoCo, exact in the collision-avoidance
constraint). :func:`fit_capsule` derives a capsule that contains a mesh's vertices; the robot
modules (``wbc_envs.robots``) store the fitted capsules as data, so that the scene and the
constraint use the same numbers, and the tests check them against the meshes again.
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Capsule:
    """A capsule in the frame of a link: the segment ``p0``-``p1`` swept by a ball of ``radius``."""

    link: str
    p0: tuple[float, float, float]
    p1: tuple[float, float, float]
    radius: float

    @property
    def name(self) -> str:
        """The name of the capsule's collision geometry (one capsule per link)."""
        return f"{self.link}_capsule"

    def segment(self) -> tuple[FloatArray, FloatArray]:
        """The end points as arrays."""
        return np.asarray(self.p0, dtype=float), np.asarray(self.p1, dtype=float)


def read_stl(path: str | Path) -> FloatArray:
    """The vertices ``[n, 3]`` (duplicates removed) of an STL file, binary or ASCII."""
    raw = Path(path).read_bytes()
    if len(raw) >= 84:
        count = int(np.frombuffer(raw, dtype="<u4", count=1, offset=80)[0])
        if 84 + 50 * count == len(raw):
            record = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])
            triangles = np.frombuffer(raw, dtype=record, count=count, offset=84)
            return np.unique(triangles["vertices"].reshape(-1, 3).astype(float), axis=0)
    text = raw.decode("ascii", errors="strict")
    if not text.lstrip().startswith("solid"):
        raise ValueError(f"{path}: neither a binary nor an ASCII STL file")
    rows = [line.split()[1:4] for line in text.splitlines() if line.strip().startswith("vertex")]
    if not rows:
        raise ValueError(f"{path}: no vertices")
    return np.unique(np.asarray(rows, dtype=float), axis=0)


def box_corners(center: Iterable[float], rpy: Iterable[float], size: Iterable[float]) -> FloatArray:
    """The 8 corners ``[8, 3]`` of a URDF ``<box size>`` at ``<origin xyz rpy>``."""
    half = 0.5 * np.asarray(list(size), dtype=float)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return (signs * half) @ rpy_matrix(rpy).T + np.asarray(list(center), dtype=float)


def rpy_matrix(rpy: Iterable[float]) -> FloatArray:
    """The rotation matrix of URDF roll-pitch-yaw angles (``Rz(y) Ry(p) Rx(r)``)."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def point_segment_distance(points: FloatArray, p0: FloatArray, p1: FloatArray) -> FloatArray:
    """Distance of each point ``[n, 3]`` to the segment ``p0``-``p1``."""
    d = p1 - p0
    length2 = float(d @ d)
    if length2 == 0.0:
        return np.linalg.norm(points - p0, axis=1)
    t = np.clip((points - p0) @ d / length2, 0.0, 1.0)
    return np.linalg.norm(points - (p0 + t[:, None] * d), axis=1)


def capsule_volume(p0: FloatArray, p1: FloatArray, radius: float) -> float:
    """Volume of a capsule."""
    return float(np.pi * radius**2 * np.linalg.norm(p1 - p0) + 4.0 / 3.0 * np.pi * radius**3)


def _tightest_on_line(
    points: FloatArray, origin: FloatArray, axis: FloatArray
) -> tuple[float, FloatArray, FloatArray, float]:
    """The smallest capsule whose segment lies on the line ``origin + t axis`` and holds ``points``.

    For a radius ``r`` the end points follow in closed form (each point bounds the segment's
    ends through ``sqrt(r^2 - rho^2)``); the volume is then minimised over ``r`` by golden-section
    search. Returns (volume, p0, p1, radius).
    """
    rel = points - origin
    t = rel @ axis
    rho = np.linalg.norm(rel - t[:, None] * axis, axis=1)
    r_min = float(rho.max())

    def ends(r: float) -> tuple[float, float]:
        reach = np.sqrt(np.maximum(r * r - rho * rho, 0.0))
        lo, hi = float(np.min(t + reach)), float(np.max(t - reach))
        if hi < lo:  # a sphere holds everything: put it in the middle of the admissible range
            lo = hi = 0.5 * (lo + hi)
        return lo, hi

    def volume(r: float) -> float:
        lo, hi = ends(r)
        return np.pi * r * r * (hi - lo) + 4.0 / 3.0 * np.pi * r**3

    a, b = r_min, r_min + float(np.ptp(t)) + 1e-9
    golden = (np.sqrt(5.0) - 1.0) / 2.0
    c, d = b - golden * (b - a), a + golden * (b - a)
    for _ in range(60):
        if volume(c) < volume(d):
            b = d
        else:
            a = c
        c, d = b - golden * (b - a), a + golden * (b - a)
    r = 0.5 * (a + b)
    lo, hi = ends(r)
    return volume(r), origin + lo * axis, origin + hi * axis, r


def fit_capsule(points: FloatArray, iterations: int = 400, seed: int = 0) -> tuple[FloatArray, FloatArray, float]:
    """A small capsule ``(p0, p1, radius)`` containing every point ``[n, 3]``.

    The segment's line starts on the points' principal axis through their bounding-box centre
    and is improved by a deterministic random local search over its direction and offset; for
    each line the radius and end points are optimal (:func:`_tightest_on_line`).
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
        raise ValueError(f"expected points of shape [n, 3], got {points.shape}")
    center = 0.5 * (points.min(axis=0) + points.max(axis=0))
    _, _, vt = np.linalg.svd(points - points.mean(axis=0), full_matrices=False)
    best_origin, best_axis = center, vt[0]
    best = _tightest_on_line(points, best_origin, best_axis)
    for candidate in np.eye(3):  # the link's own axes are often the right ones
        fit = _tightest_on_line(points, center, candidate)
        if fit[0] < best[0]:
            best, best_axis = fit, candidate
    rng = np.random.default_rng(seed)
    scale = float(np.ptp(points, axis=0).max())
    step = 0.1
    for _ in range(iterations):
        axis = best_axis + step * rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        origin = best_origin + step * scale * 0.2 * rng.normal(size=3)
        fit = _tightest_on_line(points, origin, axis)
        if fit[0] < best[0]:
            best, best_axis, best_origin = fit, axis, origin
        else:
            step = max(step * 0.995, 1e-3)
    _, p0, p1, radius = best
    # the golden-section radius may fall a hair short of the farthest point: make containment exact
    radius = max(radius, float(point_segment_distance(points, p0, p1).max()))
    return p0, p1, radius


def segment_segment_distance(p0: FloatArray, p1: FloatArray, q0: FloatArray, q1: FloatArray) -> float:
    """Distance between the segments ``p0``-``p1`` and ``q0``-``q1`` (either may be a point)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e, f = float(d1 @ d1), float(d2 @ d2), float(d2 @ r)
    eps = 1e-14
    if a <= eps and e <= eps:
        return float(np.linalg.norm(r))
    if a <= eps:
        s, t = 0.0, float(np.clip(f / e, 0.0, 1.0))
    else:
        c = float(d1 @ r)
        if e <= eps:
            s, t = float(np.clip(-c / a, 0.0, 1.0)), 0.0
        else:
            b = float(d1 @ d2)
            denom = a * e - b * b
            s = float(np.clip((b * f - c * e) / denom, 0.0, 1.0)) if denom > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = float(np.clip(-c / a, 0.0, 1.0)), 0.0
            elif t > 1.0:
                s, t = float(np.clip((b - c) / a, 0.0, 1.0)), 1.0
    return float(np.linalg.norm(p0 + s * d1 - (q0 + t * d2)))


def link_collision_points(urdf: str, link: str) -> FloatArray:
    """The vertices ``[n, 3]`` of a link's URDF ``<collision>`` geometry, in the link frame.

    Meshes (STL, with absolute paths as ``wbc.robots.urdf_text`` gives them) contribute their
    vertices, boxes their corners, cylinders 32 points on each rim; each placed by its
    ``<origin>``.
    """
    root = ET.fromstring(urdf)
    element = next((e for e in root.iter("link") if e.get("name") == link), None)
    if element is None:
        raise ValueError(f"no link {link!r} in the URDF")
    points = []
    for collision in element.iter("collision"):
        origin = collision.find("origin")
        xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        geometry = collision.find("geometry")
        mesh = geometry.find("mesh") if geometry is not None else None
        box = geometry.find("box") if geometry is not None else None
        cylinder = geometry.find("cylinder") if geometry is not None else None
        if mesh is not None:
            scale = np.array([float(v) for v in mesh.get("scale", "1 1 1").split()])
            points.append((read_stl(mesh.get("filename")) * scale) @ rpy_matrix(rpy).T + np.asarray(xyz))
        elif box is not None:
            points.append(box_corners(xyz, rpy, [float(v) for v in box.get("size").split()]))
        elif cylinder is not None:
            radius, length = float(cylinder.get("radius")), float(cylinder.get("length"))
            angle = np.linspace(0.0, 2.0 * np.pi, 32, endpoint=False)
            rim = np.stack([radius * np.cos(angle), radius * np.sin(angle), np.zeros(32)], axis=1)
            local = np.vstack([rim + [0.0, 0.0, -0.5 * length], rim + [0.0, 0.0, 0.5 * length]])
            points.append(local @ rpy_matrix(rpy).T + np.asarray(xyz))
        else:
            raise ValueError(f"link {link!r}: only mesh, box and cylinder collision geometry is supported")
    if not points:
        raise ValueError(f"link {link!r} has no collision geometry")
    return np.vstack(points)


def rounded_capsule(link: str, points: FloatArray) -> Capsule:
    """:func:`fit_capsule` rounded to the millimetre, the radius rounded up to hold every point."""
    p0, p1, _ = fit_capsule(points)
    p0, p1 = np.round(p0, 3) + 0.0, np.round(p1, 3) + 0.0  # (+ 0.0: no negative zeros)
    radius = float(np.ceil(point_segment_distance(points, p0, p1).max() * 1000.0) / 1000.0)
    return Capsule(link, tuple(float(v) for v in p0), tuple(float(v) for v in p1), radius)


def main(argv: list[str]) -> None:
    """``python -m wbc_envs.core.geometry ROBOT``: print the fitted capsules of the robot's links."""
    import wbc  # (only this script needs the URDF)
    from wbc_envs.robots.catalogue import robot_spec

    if len(argv) != 1:
        raise SystemExit("usage: python -m wbc_envs.core.geometry ROBOT")
    robot = robot_spec(argv[0])
    urdf = wbc.robots.urdf_text(robot.name)
    for link in robot.links:
        c = rounded_capsule(link, link_collision_points(urdf, link))
        print(f"    Capsule({c.link!r}, {c.p0}, {c.p1}, {c.radius}),")


if __name__ == "__main__":
    main(sys.argv[1:])
