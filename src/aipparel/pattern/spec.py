"""The GarmentCode specification JSON as immutable values: read, write, compare.

A :class:`Pattern` holds :class:`Panel` values (2D outline of straight, quadratic,
cubic and circular-arc :class:`Edge` values, placed in 3D by rotation and
translation) and :class:`Stitch` values joining two panel edges.

Numbers keep the type they were read with (``0`` stays ``0``, ``0.5`` stays
``0.5``), so a load -> save round trip writes the values it read. Units are
centimetres: a file with ``units_in_meter`` other than 100 is scaled on load and
always saved with ``units_in_meter: 100``.

Reading is strict about form (types, finiteness, required keys) and raises one
:class:`SpecError` naming the JSON path of the first fault. Faults of meaning (a
vertex index out of range, a loop that does not close, a stitch naming a missing
edge) are left to :func:`aipparel.pattern.validate.validate`, unless
``load_pattern(..., check=True)`` (the default) is asked to refuse them.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

from aipparel.pattern.errors import SpecError, panel_path

Number = int | float
Point = tuple[Number, Number]

DEFAULT_PROPERTIES: dict[str, Any] = {
    "curvature_coords": "relative",
    "normalize_panel_translation": False,
    "normalized_edge_loops": True,
    "units_in_meter": 100,
}


# --------------------------------------------------------------------------- values


@dataclass(frozen=True, slots=True)
class Quadratic:
    """Quadratic Bezier; ``control`` in edge-relative (u, v) coordinates."""

    control: Point
    type: Literal["quadratic"] = "quadratic"


@dataclass(frozen=True, slots=True)
class Cubic:
    """Cubic Bezier; two controls in edge-relative (u, v) coordinates."""

    control1: Point
    control2: Point
    type: Literal["cubic"] = "cubic"


@dataclass(frozen=True, slots=True)
class Circle:
    """SVG-style circular arc: absolute radius (cm) and two flags.

    ``right`` is true when the arc bulges to the right of the edge's direction
    (start -> end, y up); ``large_arc`` when it spans more than half a circle.
    """

    radius: Number
    large_arc: bool
    right: bool
    type: Literal["circle"] = "circle"


Curvature = Quadratic | Cubic | Circle


@dataclass(frozen=True, slots=True)
class Edge:
    start: int
    end: int
    curvature: Curvature | None = None
    label: str | None = None

    @property
    def kind(self) -> str:
        return "line" if self.curvature is None else self.curvature.type


@dataclass(frozen=True, slots=True)
class Panel:
    name: str
    vertices: tuple[Point, ...]
    edges: tuple[Edge, ...]
    translation: tuple[Number, Number, Number] = (0.0, 0.0, 0.0)
    rotation: tuple[Number, Number, Number] = (0.0, 0.0, 0.0)
    label: str | None = None


@dataclass(frozen=True, slots=True)
class StitchSide:
    panel: str
    edge: int


@dataclass(frozen=True, slots=True)
class Stitch:
    a: StitchSide
    b: StitchSide
    right_wrong: bool = False

    def key(self) -> tuple:
        """Order-free identity: a stitch equals its mirror."""
        sides = sorted([(self.a.panel, self.a.edge), (self.b.panel, self.b.edge)])
        return (tuple(sides), self.right_wrong)


@dataclass(frozen=True)
class Pattern:
    """A sewing pattern: named panels and stitches. A value: edit with ``replace``."""

    panels: Mapping[str, Panel]
    stitches: tuple[Stitch, ...] = ()
    panel_order: tuple[str, ...] | None = None
    parameters: Mapping[str, Any] = field(default_factory=dict)
    parameter_order: tuple[Any, ...] = ()
    properties: Mapping[str, Any] = field(default_factory=lambda: dict(DEFAULT_PROPERTIES))

    def __iter__(self) -> Iterator[Panel]:
        return iter(self.panels.values())

    def __len__(self) -> int:
        return len(self.panels)

    def ordered_panel_names(self) -> list[str]:
        """Names in ``panel_order`` (those that exist), then any others by placement."""
        if self.panel_order is not None:
            known = list(dict.fromkeys(n for n in self.panel_order if n in self.panels))
            rest = [n for n in self.panels if n not in set(known)]
        else:
            known, rest = [], list(self.panels)
        return known + sorted(rest, key=lambda n: _placement_key(self.panels[n]))

    def replace(self, **changes: Any) -> Pattern:
        return replace(self, **changes)

    def to_spec(self) -> dict[str, Any]:
        """The specification dict exactly as GarmentCode writes it."""
        return to_spec(self)

    def to_json(self, indent: int | None = 2) -> str:
        """JSON text; indented (short number lists kept on one line) or compact."""
        if indent is None:
            return json.dumps(self.to_spec(), allow_nan=False)
        return _dump_indented(self.to_spec(), indent, 0)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the specification JSON atomically (temp file + rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
        tmp.write_text(self.to_json() + "\n", encoding="utf-8")
        os.replace(tmp, path)
        return path

    def same_as(self, other: Pattern, tol: float = 1e-9) -> bool:
        """True when panels match by name (geometry within ``tol`` cm) and stitches as sets."""
        return not differences(self, other, tol)


def _placement_key(panel: Panel) -> tuple:
    """Left to right, top to bottom, front to back (GarmentCode's panel_order idea)."""
    x, y, z = (float(v) for v in panel.translation)
    return (round(x, 1), -round(y, 1), -round(z, 1), panel.name)


# --------------------------------------------------------------------------- reading


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _short(value: Number) -> str:
    """A number as a message shows it: a huge one abbreviated (``1.0e+400``, not 400 digits)."""
    if isinstance(value, int) and abs(value) >= 10**15:
        digits = str(abs(value))
        sign = "-" if value < 0 else ""
        return f"{sign}{digits[0]}.{digits[1:4]}e+{len(digits) - 1}"
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def _unit(path: str) -> str:
    """The unit of the value at ``path``: rotations are degrees, curvature
    parameters are relative to their edge, the rest of a panel is in centimetres."""
    if ".rotation" in path:
        return " degrees"
    if ".curvature" in path and not path.endswith("params[0]"):
        return " (edge-relative)"
    if path.startswith(("panels", "stitches")):
        return " cm"
    return ""


def _number(value: Any, path: str) -> Number:
    if not _is_number(value):
        raise SpecError(path, f"expected a number, got {_describe(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise SpecError(path, f"expected a finite number, got {value}")
    if abs(value) > 1e9:
        raise SpecError(path, f"value {_short(value)} is out of range (|x| > 1e9{_unit(path)})")
    return value


def _fast_numbers(value: Any, n: int) -> bool:
    """True when ``value`` is a list of ``n`` finite in-range ints/floats (the
    common case, checked without building JSON paths; NaN fails the comparison)."""
    if type(value) is not list or len(value) != n:
        return False
    for v in value:
        t = type(v)
        if (t is not float and t is not int) or not -1e9 <= v <= 1e9:
            return False
    return True


def _vector(value: Any, n: int, path: str) -> tuple[Number, ...]:
    if _fast_numbers(value, n):
        return tuple(value)
    if not isinstance(value, list) or len(value) != n:
        raise SpecError(path, f"expected a list of {n} numbers, got {_describe(value)}")
    return tuple(_number(v, f"{path}[{i}]") for i, v in enumerate(value))


def _index(value: Any, path: str) -> int:
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if not isinstance(value, int) or isinstance(value, bool):
        raise SpecError(path, f"expected an integer index, got {_describe(value)}")
    if value < 0:
        raise SpecError(path, f"index {value} is negative")
    return value


def _text(value: Any, path: str) -> str:
    if not isinstance(value, str):
        raise SpecError(path, f"expected a string, got {_describe(value)}")
    _unicode(value, path)
    return value


def _unicode(value: str, path: str) -> None:
    """Refuse a string that UTF-8 cannot write (a lone surrogate from a ``\\ud800`` escape)."""
    try:
        value.encode("utf-8")
    except UnicodeEncodeError as err:
        raise SpecError(
            path, f"not valid Unicode (a lone surrogate at character {err.start})"
        ) from None


def _flag(value: Any, path: str) -> bool:
    if isinstance(value, bool) or value in (0, 1):
        return bool(value)
    raise SpecError(path, f"expected a 0/1 flag, got {_describe(value)}")


def _mapping(value: Any, path: str) -> dict:
    if not isinstance(value, dict):
        raise SpecError(path, f"expected an object, got {_describe(value)}")
    return value


def _describe(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"string {value[:30]!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "an object"
    if _is_number(value):
        return f"{type(value).__name__} {_short(value)}"
    return f"{type(value).__name__} {value!r}"


def _scaled(value: Number, scale: float) -> Number:
    return value if scale == 1.0 else value * scale


def _check_finite(value: Any, path: str) -> None:
    """Free-form parts (``parameters``) may hold anything JSON holds, but no NaN/inf."""
    if isinstance(value, float) and not math.isfinite(value):
        raise SpecError(path, f"expected a finite number, got {value}")
    if isinstance(value, dict):
        for k, v in value.items():
            _check_finite(v, f"{path}.{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _check_finite(v, f"{path}[{i}]")


def _parse_curvature(raw: Any, path: str, scale: float) -> Curvature | None:
    if raw is None:
        return None
    if isinstance(raw, list):  # legacy bare [u, v]: a quadratic
        u, v = _vector(raw, 2, path)
        return Quadratic((u, v))
    raw = _mapping(raw, path)
    kind = raw.get("type")
    if "params" not in raw:
        raise SpecError(f"{path}.params", "missing")
    params = raw["params"]
    ppath = f"{path}.params"
    if not isinstance(params, list):
        raise SpecError(ppath, f"expected a list, got {_describe(params)}")
    if kind == "quadratic":
        if len(params) != 1:
            raise SpecError(ppath, f"a quadratic needs 1 control point, got {len(params)}")
        return Quadratic(_vector(params[0], 2, f"{ppath}[0]"))
    if kind == "cubic":
        if len(params) != 2:
            raise SpecError(ppath, f"a cubic needs 2 control points, got {len(params)}")
        return Cubic(_vector(params[0], 2, f"{ppath}[0]"), _vector(params[1], 2, f"{ppath}[1]"))
    if kind == "circle":
        if len(params) != 3:
            raise SpecError(
                ppath, f"a circle needs [radius, large_arc, right], got {len(params)} values"
            )
        radius = _number(params[0], f"{ppath}[0]")
        if radius <= 0:
            raise SpecError(f"{ppath}[0]", f"radius must be positive, got {radius}")
        return Circle(
            _scaled(radius, scale), _flag(params[1], f"{ppath}[1]"), _flag(params[2], f"{ppath}[2]")
        )
    raise SpecError(
        f"{path}.type", f"unknown curvature type {_describe(kind)} (quadratic, cubic, circle)"
    )


def _parse_panel(name: str, raw: Any, path: str, scale: float) -> Panel:
    raw = _mapping(raw, path)
    for key in ("vertices", "edges"):
        if key not in raw:
            raise SpecError(f"{path}.{key}", "missing")
    verts_raw = raw["vertices"]
    if not isinstance(verts_raw, list):
        raise SpecError(f"{path}.vertices", f"expected a list, got {_describe(verts_raw)}")
    for key in ("vertices", "edges"):
        n = len(raw[key]) if isinstance(raw[key], list) else 0
        if n > getattr(LIMITS, key):
            raise SpecError(
                f"{path}.{key}",
                f"{n:,} {key}, more than the limit of {getattr(LIMITS, key):,} a panel",
            )
    vertices = tuple(
        tuple(v) if _fast_numbers(v, 2) else _vector(v, 2, f"{path}.vertices[{i}]")
        for i, v in enumerate(verts_raw)
    )
    if scale != 1.0:
        vertices = tuple((x * scale, y * scale) for x, y in vertices)
        for i, (x, y) in enumerate(vertices):
            if max(abs(x), abs(y)) > 1e9:
                raise SpecError(
                    f"{path}.vertices[{i}]",
                    f"({x:.4g}, {y:.4g}) cm is out of range after unit conversion",
                )
    edges_raw = raw["edges"]
    if not isinstance(edges_raw, list):
        raise SpecError(f"{path}.edges", f"expected a list, got {_describe(edges_raw)}")
    edges = []
    for i, e in enumerate(edges_raw):
        epath = f"{path}.edges[{i}]"
        if type(e) is not dict:
            e = _mapping(e, epath)
        if "endpoints" not in e:
            raise SpecError(f"{epath}.endpoints", "missing")
        ends = e["endpoints"]
        if (
            type(ends) is list
            and len(ends) == 2
            and type(ends[0]) is int
            and type(ends[1]) is int
            and ends[0] >= 0
            and ends[1] >= 0
        ):
            start, end = ends
        else:
            if not isinstance(ends, list) or len(ends) != 2:
                raise SpecError(
                    f"{epath}.endpoints", f"expected 2 vertex indices, got {_describe(ends)}"
                )
            start = _index(ends[0], f"{epath}.endpoints[0]")
            end = _index(ends[1], f"{epath}.endpoints[1]")
        label = e.get("label")
        edges.append(
            Edge(
                start,
                end,
                _parse_curvature(e.get("curvature"), f"{epath}.curvature", scale),
                None if label is None else _text(label, f"{epath}.label"),
            )
        )
    translation = (
        tuple(_scaled(c, scale) for c in _vector(raw["translation"], 3, f"{path}.translation"))
        if "translation" in raw
        else (0.0, 0.0, 0.0)
    )
    rotation = (
        _vector(raw["rotation"], 3, f"{path}.rotation") if "rotation" in raw else (0.0, 0.0, 0.0)
    )
    label = raw.get("label")
    return Panel(
        name,
        vertices,
        tuple(edges),
        translation,  # type: ignore[arg-type]
        rotation,  # type: ignore[arg-type]
        None if label is None else _text(label, f"{path}.label"),
    )


def _parse_side(raw: Any, path: str) -> StitchSide:
    raw = _mapping(raw, path)
    for key in ("panel", "edge"):
        if key not in raw:
            raise SpecError(f"{path}.{key}", "missing")
    return StitchSide(_text(raw["panel"], f"{path}.panel"), _index(raw["edge"], f"{path}.edge"))


def _parse_stitch(raw: Any, path: str) -> Stitch:
    if not isinstance(raw, list) or len(raw) not in (2, 3):
        raise SpecError(
            path, f'expected [side, side] or [side, side, "right_wrong"], got {_describe(raw)}'
        )
    right_wrong = False
    if len(raw) == 3:
        if raw[2] != "right_wrong":
            raise SpecError(f"{path}[2]", f'expected "right_wrong", got {_describe(raw[2])}')
        right_wrong = True
    return Stitch(_parse_side(raw[0], f"{path}[0]"), _parse_side(raw[1], f"{path}[1]"), right_wrong)


def from_spec(spec: Any) -> Pattern:
    """Build a :class:`Pattern` from a specification dict (no semantic checks)."""
    spec = _mapping(spec, "")
    if "pattern" not in spec:
        raise SpecError("pattern", "missing (not a GarmentCode specification)")
    body = _mapping(spec["pattern"], "pattern")
    properties = dict(DEFAULT_PROPERTIES)
    props_raw = _mapping(spec.get("properties", {}), "properties")
    properties.update(props_raw)
    units = properties.get("units_in_meter", 100)
    units = _number(units, "properties.units_in_meter")
    if not 1e-3 <= units <= 1e6:
        raise SpecError(
            "properties.units_in_meter", f"must be between 0.001 and 1e6 (100 = cm), got {units}"
        )
    if properties.get("curvature_coords", "relative") != "relative":
        raise SpecError(
            "properties.curvature_coords",
            f"only 'relative' curvature coordinates are supported, got {_describe(properties['curvature_coords'])}",
        )
    scale = 100.0 / units
    properties["units_in_meter"] = 100

    if "panels" not in body:
        raise SpecError("panels", "missing")
    panels_raw = _mapping(body["panels"], "panels")
    if len(panels_raw) > LIMITS.panels:
        raise SpecError(
            "panels", f"{len(panels_raw):,} panels, more than the limit of {LIMITS.panels:,}"
        )
    panels = {}
    for name, raw in panels_raw.items():
        if not name:
            raise SpecError("panels", "a panel has an empty name")
        _unicode(name, "panels")
        panels[name] = _parse_panel(name, raw, panel_path(name), scale)

    stitches_raw = body.get("stitches", [])
    if not isinstance(stitches_raw, list):
        raise SpecError("stitches", f"expected a list, got {_describe(stitches_raw)}")
    if len(stitches_raw) > LIMITS.stitches:
        raise SpecError(
            "stitches",
            f"{len(stitches_raw):,} stitches, more than the limit of {LIMITS.stitches:,}",
        )
    stitches = tuple(_parse_stitch(s, f"stitches[{i}]") for i, s in enumerate(stitches_raw))

    order = body.get("panel_order")
    if order is not None:
        if not isinstance(order, list):
            raise SpecError("panel_order", f"expected a list of names, got {_describe(order)}")
        order = tuple(_text(n, f"panel_order[{i}]") for i, n in enumerate(order))

    parameters = _mapping(spec.get("parameters", {}), "parameters")
    _check_finite(parameters, "parameters")
    parameter_order = spec.get("parameter_order", [])
    if not isinstance(parameter_order, list):
        raise SpecError("parameter_order", f"expected a list, got {_describe(parameter_order)}")

    pattern = Pattern(panels, stitches, order, parameters, tuple(parameter_order), properties)
    if not properties.get("normalized_edge_loops", True):
        from aipparel.pattern.loops import normalize_edge_loops

        pattern = normalize_edge_loops(pattern)
    return pattern


# --------------------------------------------------------------------------- writing


def _curvature_spec(c: Curvature) -> dict[str, Any]:
    if isinstance(c, Quadratic):
        return {"type": "quadratic", "params": [list(c.control)]}
    if isinstance(c, Cubic):
        return {"type": "cubic", "params": [list(c.control1), list(c.control2)]}
    return {"type": "circle", "params": [c.radius, int(c.large_arc), int(c.right)]}


def _panel_spec(p: Panel) -> dict[str, Any]:
    edges = []
    for e in p.edges:
        out: dict[str, Any] = {"endpoints": [e.start, e.end]}
        if e.label is not None:
            out["label"] = e.label
        if e.curvature is not None:
            out["curvature"] = _curvature_spec(e.curvature)
        edges.append(out)
    out = {
        "translation": list(p.translation),
        "rotation": list(p.rotation),
        "vertices": [list(v) for v in p.vertices],
        "edges": edges,
    }
    if p.label is not None:
        out["label"] = p.label
    return out


def _side_spec(s: StitchSide) -> dict[str, Any]:
    return {"panel": s.panel, "edge": s.edge}


def to_spec(pattern: Pattern) -> dict[str, Any]:
    """The specification dict as GarmentCode writes it (``panel_order`` always present)."""
    stitches = []
    for s in pattern.stitches:
        item: list[Any] = [_side_spec(s.a), _side_spec(s.b)]
        if s.right_wrong:
            item.append("right_wrong")
        stitches.append(item)
    properties = dict(DEFAULT_PROPERTIES)
    properties.update(pattern.properties)
    properties["units_in_meter"] = 100
    properties["normalized_edge_loops"] = True
    return {
        "pattern": {
            "panels": {name: _panel_spec(p) for name, p in pattern.panels.items()},
            "stitches": stitches,
            "panel_order": pattern.ordered_panel_names(),
        },
        "parameters": dict(pattern.parameters),
        "parameter_order": list(pattern.parameter_order),
        "properties": properties,
    }


def _dumps(value: Any) -> str:
    """``json.dumps`` with the default (cached, C) encoder, still refusing NaN/inf."""
    text = json.dumps(value)
    if "NaN" in text or "Infinity" in text:  # rare: a label may say so, a number may be so
        text = json.dumps(value, allow_nan=False)
    return text


def _dump_indented(value: Any, indent: int, level: int) -> str:
    """Indented JSON in which each vertex, edge and stitch takes one line.

    Objects nested in objects are indented; an object or a list of numbers
    inside a list (an edge, a vertex, a stitch) is written on one line by the C
    encoder. Several times faster than ``json.dumps(indent=...)``, which falls
    back to pure Python, and easier to read.
    """
    pad = " " * (indent * (level + 1))
    close = " " * (indent * level)
    if isinstance(value, dict) and value:
        items = [
            f"{pad}{json.dumps(k)}: {_dump_indented(v, indent, level + 1)}"
            for k, v in value.items()
        ]
        return "{\n" + ",\n".join(items) + "\n" + close + "}"
    if isinstance(value, list) and value and any(isinstance(v, (dict, list)) for v in value):
        if all(type(v) is list and all(type(c) in (int, float) for c in v) for v in value):
            # a list of number lists (vertices): one C call, split between items
            body = _dumps(value)[1:-1].replace("], [", "],\n" + pad + "[")
            return "[\n" + pad + body + "\n" + close + "]"
        return "[\n" + ",\n".join(pad + _dumps(v) for v in value) + "\n" + close + "]"
    return _dumps(value)


# --------------------------------------------------------------------------- entry points


@dataclass
class Limits:
    """What a specification may hold before it is refused, checked before the work
    that would blow up. Change ``aipparel.pattern.spec.LIMITS`` to allow more."""

    file_bytes: int = 20_000_000  # a GarmentCode pattern is 10 to 200 kB
    panels: int = 500  # GarmentCodeData garments have at most 37
    vertices: int = 5_000  # a panel's (GarmentCodeData's largest have a few hundred)
    edges: int = 5_000
    stitches: int = 5_000


#: the limits every load applies
LIMITS = Limits()


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict:
    out: dict = {}
    for key, value in pairs:
        if key in out:
            raise SpecError(
                "", f"invalid JSON: the key {json.dumps(key)[:80]} appears twice in one object"
            )
        out[key] = value
    return out


def _size_check(n_bytes: int, what: str, src: str | None = None) -> None:
    if n_bytes > LIMITS.file_bytes:
        raise SpecError(
            "",
            f"{n_bytes / 1e6:.1f} MB{what}, larger than the limit of "
            f"{LIMITS.file_bytes / 1e6:g} MB (aipparel.pattern.spec.LIMITS.file_bytes)",
            src,
        )


def parse_json(text: str) -> Any:
    """``json.loads`` with every failure as a :class:`SpecError`: broken JSON with
    its line and column, nesting too deep, an integer literal of more than 4,300
    digits, and a key repeated in one object (which would otherwise silently drop
    a panel)."""
    try:
        return json.loads(text, object_pairs_hook=_unique_keys)
    except SpecError:
        raise
    except json.JSONDecodeError as err:
        raise SpecError(
            "", f"invalid JSON at line {err.lineno} column {err.colno}: {err.msg}"
        ) from None
    except RecursionError:
        raise SpecError("", "invalid JSON: nested too deeply") from None
    except ValueError as err:  # e.g. an integer literal of more than 4,300 digits
        raise SpecError("", f"invalid JSON: {str(err).split(';')[0][:120]}") from None


def read_json(path: str | os.PathLike) -> Any:
    """Parse a JSON file, raising SpecError (with the file name) on any failure."""
    src = str(path)
    try:
        _size_check(Path(path).stat().st_size, "", src)
        text = Path(path).read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise SpecError("", "file not found", src) from None
    except IsADirectoryError:
        raise SpecError("", "is a directory, not a specification file", src) from None
    except (OSError, UnicodeDecodeError) as err:
        raise SpecError("", f"cannot read: {err}", src) from None
    try:
        return parse_json(text)
    except SpecError as err:
        raise err.with_source(src) from None


def load_pattern(source: Any, *, check: bool = True) -> Pattern:
    """Load a pattern from a path, a specification dict or a JSON string.

    With ``check`` (the default) a pattern whose structure cannot be used (vertex
    or edge indices out of range, stitches naming missing panels) is refused with
    the path of the first such fault; ``check=False`` returns it for
    :func:`validate` to report on.
    """
    src: str | None = None
    if isinstance(source, Pattern):
        pattern = source
    else:
        if isinstance(source, (str, os.PathLike)) and not (
            isinstance(source, str) and source.lstrip().startswith("{")
        ):
            src = str(source)
            raw = read_json(source)
        elif isinstance(source, str):
            _size_check(len(source), " of JSON")
            raw = parse_json(source)
        else:
            raw = source
        try:
            pattern = from_spec(raw)
        except SpecError as err:
            raise err.with_source(src) if src else err from None
    if check:
        from aipparel.pattern.validate import structural_errors

        errors = structural_errors(pattern)
        if errors:
            err = SpecError(errors[0].path, errors[0].message, src)
            raise err
    return pattern


# --------------------------------------------------------------------------- comparison


def differences(a: Pattern, b: Pattern, tol: float = 1e-9) -> list[str]:
    """Human-readable differences (empty when equal): panels by name, stitches as sets."""
    out: list[str] = []
    if set(a.panels) != set(b.panels):
        out.append(f"panel names differ: {sorted(set(a.panels) ^ set(b.panels))}")
    for name in sorted(set(a.panels) & set(b.panels)):
        pa, pb = a.panels[name], b.panels[name]
        if len(pa.vertices) != len(pb.vertices):
            out.append(f"panels.{name}.vertices: {len(pa.vertices)} != {len(pb.vertices)}")
        else:
            for i, (va, vb) in enumerate(zip(pa.vertices, pb.vertices, strict=True)):
                if max(abs(va[0] - vb[0]), abs(va[1] - vb[1])) > tol:
                    out.append(f"panels.{name}.vertices[{i}]: {va} != {vb}")
        for key in ("translation", "rotation"):
            ta, tb = getattr(pa, key), getattr(pb, key)
            if max(abs(x - y) for x, y in zip(ta, tb, strict=True)) > tol:
                out.append(f"panels.{name}.{key}: {ta} != {tb}")
        if pa.label != pb.label:
            out.append(f"panels.{name}.label: {pa.label!r} != {pb.label!r}")
        if len(pa.edges) != len(pb.edges):
            out.append(f"panels.{name}.edges: {len(pa.edges)} != {len(pb.edges)}")
        else:
            for i, (ea, eb) in enumerate(zip(pa.edges, pb.edges, strict=True)):
                if not _same_edge(ea, eb, tol):
                    out.append(f"panels.{name}.edges[{i}]: {ea} != {eb}")
    sa = {s.key() for s in a.stitches}
    sb = {s.key() for s in b.stitches}
    if sa != sb or len(a.stitches) != len(b.stitches):
        out.append(f"stitches differ: {len(sa - sb)} only in first, {len(sb - sa)} only in second")
    return out


def _same_edge(a: Edge, b: Edge, tol: float) -> bool:
    if (a.start, a.end, a.label) != (b.start, b.end, b.label):
        return False
    ca, cb = a.curvature, b.curvature
    if ca is None or cb is None:
        return ca is cb
    if type(ca) is not type(cb):
        return False
    if isinstance(ca, Circle):
        return (ca.large_arc, ca.right) == (cb.large_arc, cb.right) and abs(
            ca.radius - cb.radius
        ) <= tol
    fa = [c for p in _controls(ca) for c in p]
    fb = [c for p in _controls(cb) for c in p]
    return all(abs(x - y) <= tol for x, y in zip(fa, fb, strict=True))


def _controls(c: Quadratic | Cubic) -> tuple[Point, ...]:
    return (c.control,) if isinstance(c, Quadratic) else (c.control1, c.control2)
