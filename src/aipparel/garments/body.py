"""Body measurements for the garment builder (GarmentCode's body schema).

A body is a mapping of named measurements in cm (``arm_pose_angle`` in degrees),
the keys of GarmentCode's body YAML files (``body: {waist: ..., hips: ...}``).
:data:`MEAN_ALL` holds the values of GarmentCode's default body, ``mean_all``
(``assets/bodies/mean_all.yaml`` at commit d449629): these are measurement facts
of that body, typed in here; ``tests/test_builder.py`` checks them against the
reference copy when it is present.

Derived quantities (GarmentCode's ``BodyParameters.eval_dependencies`` defines
the same facts) are computed by :func:`derived`:

- ``_waist_level = height - head_l - waist_line``: the height of the waist above
  the floor (the y of the waist in a pattern's 3D frame);
- ``_leg_length = _waist_level - hips_line``: from the hip line to the floor;
- ``_base_sleeve_balance = shoulder_w - 2``, ``_bust_line = 2/3 vert_bust_line
  + 1/3 bust_line``, ``_hip_inclination = hip_inclination / 2``,
  ``_shoulder_incl = shoulder_incl``, ``_armscye_depth = armscye_depth + 2.5``.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np
import yaml

#: GarmentCode's default body ``mean_all``: cm, and degrees for ``arm_pose_angle``
MEAN_ALL: Mapping[str, float] = MappingProxyType(
    {
        "arm_length": 53.9697,
        "arm_pose_angle": 45.483,
        "armscye_depth": 12.8679,
        "back_width": 47.6761,
        "bum_points": 18.2342,
        "bust": 99.8407,
        "bust_line": 25.6947,
        "bust_points": 16.9463,
        "crotch_hip_diff": 8.81363,
        "head_l": 26.3262,
        "height": 171.99,
        "hip_back_width": 54.8237,
        "hip_inclination": 9.86489,
        "hips": 103.478,
        "hips_line": 23.4837,
        "leg_circ": 60.2039,
        "neck_w": 18.9328,
        "shoulder_incl": 21.6777,
        "shoulder_w": 36.4568,
        "underbust": 86.2455,
        "vert_bust_line": 21.1388,
        "waist": 84.3338,
        "waist_back_width": 39.1358,
        "waist_line": 36.8913,
        "waist_over_bust_line": 40.5603,
        "wrist": 16.5945,
    }
)

#: measurements every body must give (all of ``mean_all``'s keys)
REQUIRED = tuple(MEAN_ALL)


class BodyError(ValueError):
    """A body file or mapping that cannot be used; one line, naming the key."""


def derived(body: Mapping[str, float]) -> dict[str, float]:
    """The measurements plus GarmentCode's derived ones (underscored keys)."""
    out = dict(body)
    out["_waist_level"] = out["height"] - out["head_l"] - out["waist_line"]
    out["_leg_length"] = out["_waist_level"] - out["hips_line"]
    # the sleeve line sits a little closer to the neck than the shoulder width
    out["_base_sleeve_balance"] = out["shoulder_w"] - 2
    # the bust dart's level: mostly the vertical bust line
    out["_bust_line"] = (1 - 1 / 3) * out["vert_bust_line"] + 1 / 3 * out["bust_line"]
    # half the hip slope, for a smoother spread of fabric
    out["_hip_inclination"] = out["hip_inclination"] / 2
    out["_shoulder_incl"] = out["shoulder_incl"]
    # 2.5 cm of ease in the armhole
    out["_armscye_depth"] = out["armscye_depth"] + 2.5
    return out


def make_body(measurements: Mapping | None = None) -> dict[str, float]:
    """A checked body: ``mean_all`` when ``measurements`` is None.

    Accepts GarmentCode's file layout (``{"body": {...}}``) or a flat mapping.
    Every key of :data:`REQUIRED` must be a finite positive number; unknown keys
    are kept (they do not affect the builder). Derived keys are recomputed.
    """
    if measurements is None:
        return derived(MEAN_ALL)
    if not isinstance(measurements, Mapping):
        raise BodyError(f"body: expected a mapping, got {type(measurements).__name__}")
    if "body" in measurements and isinstance(measurements["body"], Mapping):
        measurements = measurements["body"]
    clean: dict[str, float] = {}
    for key, value in measurements.items():
        if str(key).startswith("_"):
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise BodyError(f"body.{key}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise BodyError(f"body.{key}: expected a finite number, got {value}")
        clean[str(key)] = float(value)
    missing = [k for k in REQUIRED if k not in clean]
    if missing:
        more = f" and {len(missing) - 5} more" if len(missing) > 5 else ""
        raise BodyError(f"body: missing measurements {', '.join(missing[:5])}{more}")
    bad = [k for k in REQUIRED if clean[k] <= 0]
    if bad:
        raise BodyError(f"body.{bad[0]}: must be positive, got {clean[bad[0]]}")
    out = derived(clean)
    if out["_leg_length"] <= 0:
        raise BodyError("body: height - head_l - waist_line - hips_line must be positive")
    return out


def load_body(path: str | os.PathLike) -> dict[str, float]:
    """Read a body YAML in GarmentCode's schema (``body:`` mapping of measurements).

    Every fault is one :class:`BodyError` line naming the file (and the line of a
    YAML syntax error, or the measurement at fault).
    """
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise BodyError(f"{path}: cannot read body file: file not found") from None
    except OSError as err:
        raise BodyError(f"{path}: cannot read body file: {err.strerror or err}") from None
    except UnicodeDecodeError as err:
        raise BodyError(f"{path}: cannot read body file: not UTF-8 text ({err.reason})") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(path)
        problem = getattr(err, "problem", None) or "unreadable"
        raise BodyError(
            f"{where}: cannot read body file: invalid YAML: {' '.join(str(problem).split())}"
        ) from None
    if data is None:
        raise BodyError(f"{path}: cannot read body file: the file is empty")
    if isinstance(data, Mapping) and "body" in data and not isinstance(data["body"], Mapping):
        raise BodyError(f"{path}: body: expected a mapping of measurements")
    try:
        return make_body(data)
    except BodyError as err:
        raise BodyError(f"{path}: {err}") from None


def default_body() -> dict[str, float]:
    """``mean_all`` with its derived measurements."""
    return derived(MEAN_ALL)


# --------------------------------------------------------------------------- body meshes

#: folder of the packaged body meshes (``<name>_body.npz``; see its README.md)
MESH_DIR = Path(__file__).resolve().parent / "assets"


@dataclass(frozen=True, eq=False)
class BodyMesh:
    """A triangle mesh of a body in the patterns' frame: cm, y up, front toward +z.

    ``vertices``: float32 (V, 3); ``faces``: int32 (F, 3) vertex indices. Both are
    read-only arrays shared by every caller of :func:`body_mesh`. ``parts`` (V,)
    uint8, where the body is segmented: each vertex's index into ``part_names``
    (``body``, ``left_arm``, ...), 255 for none.
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    parts: np.ndarray | None = None
    part_names: tuple[str, ...] = ()


def mesh_names() -> tuple[str, ...]:
    """The names :func:`body_mesh` can load."""
    return tuple(sorted(p.name[: -len("_body.npz")] for p in MESH_DIR.glob("*_body.npz")))


def body_mesh(name: str = "mean_all") -> BodyMesh:
    """The packaged body mesh ``name`` (GarmentCode's ``mean_all`` by default).

    Read once per process; the arrays are read-only.
    """
    return _load_mesh(str(name))


@functools.lru_cache(maxsize=8)
def _load_mesh(name: str) -> BodyMesh:
    path = MESH_DIR / f"{name}_body.npz"
    if not path.is_file():
        raise BodyError(f"body mesh {name!r}: not packaged (have: {', '.join(mesh_names())})")
    with np.load(path) as data:
        vertices = np.ascontiguousarray(data["vertices"], dtype=np.float32)
        faces = np.ascontiguousarray(data["faces"], dtype=np.int32)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise BodyError(f"{path}: expected (V, 3) vertices and (F, 3) faces")
    if len(faces) and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise BodyError(f"{path}: face index out of range")
    vertices.flags.writeable = False
    faces.flags.writeable = False
    parts, part_names = None, ()
    seg = MESH_DIR / f"{name}_parts.npz"
    if seg.is_file():
        with np.load(seg) as data:
            parts = np.ascontiguousarray(data["part"], dtype=np.uint8)
            part_names = tuple(str(x) for x in data["names"])
        if parts.shape != (len(vertices),):
            raise BodyError(f"{seg}: expected one part per vertex ({len(vertices)})")
        parts.flags.writeable = False
    return BodyMesh(name, vertices, faces, parts, part_names)
