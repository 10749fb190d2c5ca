"""3D placement of panels: Euler rotations, quaternions, the universal translation.

Euler convention (the one every reader of a specification in this project
uses): ``rotation`` is ``[rx, ry, rz]`` in degrees, read as the matrix
``R = Rz(rz) @ Ry(ry) @ Rx(rx)``, scipy's *extrinsic* ``"xyz"`` sequence. That is
how GarmentCode's simulator (the box mesh of ``pygarment.meshgen``, the thing
that is draped) and the original AIpparel code read the angles. GarmentCode's
*builder* writes them with scipy's intrinsic ``"XYZ"`` (``Rx @ Ry @ Rz``); the
two readings agree for a rotation about one axis only. GarmentCode does write
two-axis rotations (709 of the 1,500 reference patterns' panels; the collar
backs at ``[90, +-45, 0]`` land up to 29 cm apart under the two readings), and
we follow the simulator: a panel sits where it is draped. Our own builder
(:mod:`aipparel.garments.builder`) keeps writing GarmentCode's values.

A panel-local 2D point ``(x, y)`` lands at ``R @ (x, y, 0) + translation``.

Quaternions are scipy's scalar-last ``(x, y, z, w)``, sign fixed so that
``w >= 0`` (:func:`canonical_quaternion`); q and -q are one rotation, and every
distance here (:func:`quaternion_distance`) takes the smaller over the sign.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.spatial.transform import Rotation

from aipparel.pattern.spec import Panel

EULER_SEQUENCE = "xyz"  # scipy extrinsic; R = Rz @ Ry @ Rx (GarmentCode's simulator)


def rotation_matrix(euler_degrees) -> np.ndarray:
    """3x3 rotation matrix of ``[rx, ry, rz]`` degrees: ``Rz @ Ry @ Rx`` (scipy's
    extrinsic "xyz"; written out because scipy's constructor costs 50x more)."""
    rx, ry, rz = (math.radians(float(a)) for a in euler_degrees)
    cx, sx, cy, sy, cz, sz = (
        math.cos(rx),
        math.sin(rx),
        math.cos(ry),
        math.sin(ry),
        math.cos(rz),
        math.sin(rz),
    )
    return np.array(
        [
            [cy * cz, sx * sy * cz - cx * sz, cx * sy * cz + sx * sz],
            [cy * sz, sx * sy * sz + cx * cz, cx * sy * sz - sx * cz],
            [-sy, sx * cy, cx * cy],
        ]
    )


def euler_to_quaternion(euler_degrees) -> np.ndarray:
    """``[rx, ry, rz]`` degrees -> unit quaternion (x, y, z, w) with w >= 0."""
    q = Rotation.from_euler(
        EULER_SEQUENCE, np.asarray(euler_degrees, dtype=float), degrees=True
    ).as_quat()
    return canonical_quaternion(q)


def quaternion_to_euler(quaternion) -> np.ndarray:
    """Quaternion (x, y, z, w), any norm > 0 -> ``[rx, ry, rz]`` degrees, read back
    as ``Rz @ Ry @ Rx`` (:func:`rotation_matrix`) to the same matrix.

    A rotation about one axis comes back as that one angle in (-180, 180] (scipy
    would write a half turn about y as (180, 0, 180)); others as scipy's triple.
    """
    q = np.asarray(quaternion, dtype=float)
    norm = float(np.linalg.norm(q)) if np.all(np.isfinite(q)) else 0.0
    if norm < 1e-12:
        raise ValueError(f"not a rotation quaternion: {q.tolist()}")
    q = q / norm
    # components below 1e-13 are rounding noise (about 1e-16 from degrees); a
    # larger one, however small, is a real rotation to keep (dropping a component
    # c moves the rotation matrix by about 2c)
    nonzero = [i for i in range(3) if abs(q[i]) > 1e-13]
    if len(nonzero) <= 1:
        out = np.zeros(3)
        if nonzero:
            i = nonzero[0]
            angle = math.degrees(2 * math.atan2(q[i], q[3]))
            angle = (angle + 180.0) % 360.0 - 180.0
            out[i] = 180.0 if angle == -180.0 else angle
        return out
    return Rotation.from_quat(q).as_euler(EULER_SEQUENCE, degrees=True)


def rotation_angle_between(euler_a, euler_b) -> float:
    """Angle in degrees of the rotation taking one Euler triple's rotation to the other's."""
    ra, rb = rotation_matrix(euler_a), rotation_matrix(euler_b)
    c = (np.trace(ra.T @ rb) - 1.0) / 2.0
    return math.degrees(math.acos(min(1.0, max(-1.0, c))))


def canonical_quaternion(q) -> np.ndarray:
    """Normalised, with the sign chosen so that w >= 0 (q and -q are one rotation)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., 3:4] < 0, -q, q)


def quaternion_distance(q1, q2) -> float:
    """L2 distance between unit quaternions, the smaller over the sign of one."""
    a, b = canonical_quaternion(q1), canonical_quaternion(q2)
    return float(min(np.linalg.norm(a - b), np.linalg.norm(a + b)))


def to_world(panel: Panel, points2d) -> np.ndarray:
    """Panel-local 2D points (N, 2) -> world 3D points (N, 3), in cm."""
    pts = np.asarray(points2d, dtype=float).reshape(-1, 2)
    rot = rotation_matrix(panel.rotation)
    return pts @ rot[:, :2].T + np.asarray(panel.translation, dtype=float)


def panel_normal(panel: Panel, orientation: int = 1) -> np.ndarray:
    """World direction of the local +z axis (times ``orientation``, e.g. the loop's)."""
    return rotation_matrix(panel.rotation)[:, 2] * (1.0 if orientation >= 0 else -1.0)


# --------------------------------------------------------------------------- universal translation


def _bbox_side_midpoints(vertices) -> np.ndarray:
    """Mid-points of the four sides of the vertices' 2D box: top, bottom, left, right."""
    v = np.asarray(vertices, dtype=float)
    (x0, y0), (x1, y1) = v.min(axis=0), v.max(axis=0)
    xm, ym = (x0 + x1) / 2, (y0 + y1) / 2
    return np.array([[xm, y1], [xm, y0], [x0, ym], [x1, ym]])


def _highest(points3d: np.ndarray) -> int:
    """Index of the highest point; near-ties (1e-9 cm) go to the first, so the choice
    depends on the rotation and the shape only, never on the translation."""
    y = points3d[:, 1]
    return int(np.flatnonzero(y >= y.max() - 1e-9)[0])


def universal_translation(vertices, rotation, translation) -> np.ndarray:
    """3D position of the panel's bounding-box side mid-point that is highest in 3D.

    Unlike ``translation`` (the position of the local origin, which depends on
    where the panel's frame happens to be), this point is a property of the
    placed shape. Inverse: :func:`translation_from_universal`.
    """
    rot = rotation_matrix(rotation)
    local = _bbox_side_midpoints(vertices) @ rot[:, :2].T
    i = _highest(local)
    return local[i] + np.asarray(translation, dtype=float)


def translation_from_universal(vertices, rotation, universal) -> np.ndarray:
    """The panel ``translation`` that puts its highest box mid-point at ``universal``."""
    rot = rotation_matrix(rotation)
    local = _bbox_side_midpoints(vertices) @ rot[:, :2].T
    i = _highest(local)
    return np.asarray(universal, dtype=float) - local[i]


def panel_universal_translation(panel: Panel) -> np.ndarray:
    return universal_translation(panel.vertices, panel.rotation, panel.translation)


def garmentcode_panel_order(panels: Mapping[str, Panel], tolerance: float = 10.0) -> list[str]:
    """GarmentCode's panel order: panels sorted by their universal translation
    (top-middle point in 3D), left to right; runs of panels within ``tolerance``
    cm of the run's first one in x are sorted bottom to top, and likewise in y,
    back to front (ties by name)."""
    where = {name: panel_universal_translation(p) for name, p in panels.items()}

    def order(names: list[str], dim: int) -> list[str]:
        names = sorted(names, key=lambda n: (float(where[n][dim]), n))
        if dim == 2 or len(names) < 2:
            return names
        out: list[str] = []
        run = [names[0]]
        for name in names[1:]:
            if where[name][dim] - where[run[0]][dim] >= tolerance:
                out += order(run, dim + 1)
                run = [name]
            else:
                run.append(name)
        return out + order(run, dim + 1)

    return order(list(panels), 0)
