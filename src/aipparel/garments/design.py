"""GarmentCode's design parameter space: loading, validation and the design forms.

A :class:`DesignSpace` is an ordered, immutable set of :class:`Parameter` leaves,
read from a YAML file (or dict) in the schema of GarmentCode's
``assets/design_params/default.yaml``: nested groups whose leaves carry ``v``
(the default), ``range``, ``type`` and optionally ``default_prob``. Group names
join into dotted paths: ``meta.upper``, ``collar.component.style``.

A *design* gives every parameter a value. The space reads three forms, and any
mixture of them within one dict:

- full (what GarmentCode's ``DesignSampler.randomize()`` returns and ``MetaGarment``
  consumes): ``{"meta": {"upper": {"v": "Shirt", "range": [...], "type": ...}}}``;
- values: ``{"meta": {"upper": "Shirt"}}``;
- flat (dotted): ``{"meta.upper": "Shirt"}``.

``validate(design)`` returns findings (:class:`DesignError`, never raised there);
``to_values`` / ``to_flat`` / ``to_full`` convert and raise the first finding.
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml

ParamType = Literal["bool", "int", "float", "select", "select_null"]
PARAM_TYPES: tuple[str, ...] = ("bool", "int", "float", "select", "select_null")
Value = bool | int | float | str | None

_LEAF_KEYS = frozenset({"v", "range", "type", "default_prob"})
_DEFAULT_FILE = "design_space.yaml"


class DesignError(ValueError):
    """A design (or design space) fault at a dotted parameter path.

    ``str(err)`` is one line: ``sleeve.length: 1.5 is outside [0.1, 1.15]``;
    ``source`` names the file, when there is one.
    """

    def __init__(self, path: str, message: str, source: str | None = None):
        self.path = path
        self.message = message
        self.source = source
        super().__init__(str(self))

    def __str__(self) -> str:
        head = f"{self.source}: " if self.source else ""
        where = f"{self.path}: " if self.path else ""
        return " ".join(f"{head}{where}{self.message}".splitlines())

    def __eq__(self, other: object) -> bool:
        return isinstance(other, DesignError) and str(self) == str(other)

    def __hash__(self) -> int:
        return hash(str(self))


def show(value: Any) -> str:
    """A value as a message shows it: JSON where possible (``"Shirt"``, ``null``)."""
    try:
        return json.dumps(_plain(value))
    except (TypeError, ValueError):
        return repr(value)


_PLAIN_KINDS = {float: "float", bool: "bool", int: "int", str: "str", dict: "mapping"}


def _kind(value: Any) -> str:
    plain = _PLAIN_KINDS.get(type(value))
    if plain is not None:
        return plain
    if value is None:
        return "null"
    if isinstance(value, bool | np.bool_):
        return "bool"
    if isinstance(value, numbers.Integral):
        return "int"
    if isinstance(value, numbers.Real):
        return "float"
    if isinstance(value, str):
        return "str"
    if isinstance(value, Mapping):
        return "mapping"
    return type(value).__name__


def copy_values(design: Mapping) -> dict:
    """A copy of a design in values form (nested dicts of plain values): what
    ``copy.deepcopy`` gives for it, at a fraction of the cost. A
    :class:`ReadRecorder`'s copy records its reads in the same set."""
    if isinstance(design, ReadRecorder):
        return design.copy()
    return {k: copy_values(v) if isinstance(v, dict) else v for k, v in design.items()}


class ReadRecorder(dict):
    """A design in values form that notes the dotted path of every value read
    from it (``d["sleeve"]["length"]`` adds ``"sleeve.length"`` to ``read``):
    what the garment builder looked at. Unpacking or iterating one reads each
    of its values, so a group copied whole counts as read."""

    def __init__(self, design: Mapping, prefix: str = "", read: set[str] | None = None):
        super().__init__(design)
        self.prefix = prefix
        self.read: set[str] = set() if read is None else read

    def __getitem__(self, key):
        value = dict.__getitem__(self, key)
        if isinstance(value, ReadRecorder):
            return value
        path = f"{self.prefix}{key}"
        if isinstance(value, Mapping):
            value = ReadRecorder(value, path + ".", self.read)
            dict.__setitem__(self, key, value)
            return value
        self.read.add(path)
        return value

    def get(self, key, default=None):
        return self[key] if key in self else default

    def __iter__(self):  # a defined __iter__ makes {**d} and dict(d) go through __getitem__
        return iter(list(dict.keys(self)))

    def items(self):
        return [(k, self[k]) for k in dict.keys(self)]

    def values(self):
        return [self[k] for k in dict.keys(self)]

    def copy(self) -> ReadRecorder:
        """A deep copy that records in the same set, each group under its own path
        (a group moved from elsewhere keeps the path it was read from)."""
        return ReadRecorder(
            {
                k: v.copy()
                if isinstance(v, ReadRecorder)
                else copy_values(v)
                if isinstance(v, dict)
                else v
                for k, v in dict.items(self)
            },
            self.prefix,
            self.read,
        )


def same_value(a: Value, b: Any) -> bool:
    """Option equality that keeps ``true`` apart from ``1`` and ``"1"``."""
    ka, kb = _kind(a), _kind(b)
    numeric = {"int", "float"}
    if ka in numeric and kb in numeric:
        return a == b
    return ka == kb and a == b


@dataclass(frozen=True, slots=True)
class Parameter:
    """One leaf of the space.

    ``range`` is ``(lo, hi)`` (inclusive) for ``int`` and ``float``, the options
    as listed otherwise. ``default_prob`` is ``None`` where the YAML has none:
    GarmentCode then never keeps the default on purpose (see ``sampling``).
    """

    path: str
    type: ParamType
    default: Value
    range: tuple[Value, ...]
    default_prob: float | None = None
    _options: tuple[Value, ...] = field(init=False, repr=False, compare=False)
    _others: tuple[Value, ...] = field(init=False, repr=False, compare=False)
    _strings: frozenset = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        options: tuple[Value, ...] = ()
        if self.type == "select_null" and not any(o is None for o in self.range):
            options = (*self.range, None)
        elif not self.numeric:
            options = self.range
        object.__setattr__(self, "_options", options)
        others = tuple(o for o in options if not same_value(o, self.default))
        object.__setattr__(self, "_others", others)
        object.__setattr__(self, "_strings", frozenset(o for o in options if type(o) is str))

    @property
    def numeric(self) -> bool:
        return self.type in ("int", "float")

    @property
    def options(self) -> tuple[Value, ...]:
        """Discrete parameters: the values it can take, in GarmentCode's order
        (``select_null`` gets ``None`` appended when its range lacks it)."""
        if self.numeric:
            raise TypeError(f"{self.path} is {self.type}: it has bounds, not options")
        return self._options

    @property
    def other_options(self) -> tuple[Value, ...]:
        """Discrete parameters: the options without the default, in order (what
        GarmentCode draws from once it has decided against the default)."""
        if self.numeric:
            raise TypeError(f"{self.path} is {self.type}: it has bounds, not options")
        return self._others

    def problem(self, value: Any) -> str | None:
        """Why ``value`` is not a value of this parameter, or ``None`` if it is."""
        if type(value) is str and value in self._strings:
            return None  # the common case, decided without the general rules below
        kind = _kind(value)
        if self.numeric:
            lo, hi = self.range
            if self.type == "int" and kind != "int":
                return f"expected an int, got {kind} {show(value)}"
            if self.type == "float" and kind not in ("int", "float"):
                return f"expected a float, got {kind} {show(value)}"
            if not math.isfinite(value):
                return f"{show(float(value))} is not a finite number"
            if not lo <= value <= hi:
                return f"{show(value)} is outside [{show(lo)}, {show(hi)}]"
            return None
        if self.type == "bool" and kind != "bool":
            return f"expected a bool, got {kind} {show(value)}"
        if not any(same_value(o, value) for o in self.options):
            return f"{show(value)} is not one of {show(list(self.options))}"
        return None

    def canonical(self, value: Any) -> Value:
        """A valid value in plain Python: float parameters give ``float``,
        discrete ones the option object of the space."""
        if self.type == "float":
            return float(value)
        if self.type == "int":
            return int(value)
        if value is None or type(value) is bool or (type(value) is str and value in self._strings):
            return value  # the option it equals is this very value
        return next(o for o in self.options if same_value(o, value))

    def to_leaf(self, value: Value) -> dict:
        """The GarmentCode leaf ``{"v", "range", "type"[, "default_prob"]}``."""
        leaf: dict = {"v": value, "range": list(self.range), "type": self.type}
        if self.default_prob is not None:
            leaf["default_prob"] = self.default_prob
        return leaf


def _plain(value: Any) -> Value:
    """numpy scalars to Python scalars (for messages and JSON)."""
    return value.item() if hasattr(value, "item") else value


@dataclass(frozen=True)
class DesignSpace:
    """The ordered parameters of a design space; the order is the sampling order."""

    parameters: tuple[Parameter, ...]
    source: str | None = field(default=None, compare=False)
    _by_path: dict[str, Parameter] = field(init=False, repr=False, compare=False)
    _groups: frozenset[str] = field(init=False, repr=False, compare=False)
    _split: tuple[tuple[tuple[str, ...], str], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        by_path: dict[str, Parameter] = {}
        groups: set[str] = set()
        split = []
        for p in self.parameters:
            if p.path in by_path or p.path in groups:
                raise DesignError(p.path, "defined twice", self.source)
            by_path[p.path] = p
            *head, name = p.path.split(".")
            split.append((tuple(head), name))
            groups.update(".".join(head[:i]) for i in range(1, len(head) + 1))
        clash = groups & by_path.keys()
        if clash:
            raise DesignError(min(clash), "is both a parameter and a group", self.source)
        object.__setattr__(self, "_by_path", by_path)
        object.__setattr__(self, "_groups", frozenset(groups))
        object.__setattr__(self, "_split", tuple(split))

    # ---- construction ----
    @classmethod
    def load(cls, path: str | Path) -> DesignSpace:
        """Read a design-space YAML (GarmentCode's schema, under a ``design:`` key)."""
        path = Path(path)
        with path.open(encoding="utf-8") as f:
            data = yaml.safe_load(f)
        return cls.from_dict(data, source=str(path))

    @classmethod
    def default(cls) -> DesignSpace:
        """GarmentCode's default design space (``design_space.yaml`` in this package)."""
        return _default_space()

    @classmethod
    def from_dict(cls, data: Any, source: str | None = None) -> DesignSpace:
        """A space from the parsed YAML, with or without the ``design:`` wrapper."""
        if not isinstance(data, Mapping):
            raise DesignError("", f"expected a mapping of parameters, got {_kind(data)}", source)
        data = _unwrap(data)
        parameters: list[Parameter] = []
        _read_groups(data, "", parameters, source)
        if not parameters:
            raise DesignError("", "the design space has no parameters", source)
        return cls(tuple(parameters), source)

    def to_dict(self) -> dict:
        """The space as GarmentCode's YAML holds it: ``{"design": {...}}``."""
        return {"design": self.nest({p.path: p.to_leaf(p.default) for p in self.parameters})}

    # ---- lookup ----
    def __getitem__(self, path: str) -> Parameter:
        try:
            return self._by_path[path]
        except KeyError:
            raise KeyError(f"{path}: unknown parameter") from None

    def __contains__(self, path: object) -> bool:
        return path in self._by_path

    def __iter__(self) -> Iterator[Parameter]:
        return iter(self.parameters)

    def __len__(self) -> int:
        return len(self.parameters)

    @property
    def paths(self) -> tuple[str, ...]:
        return tuple(p.path for p in self.parameters)

    def defaults(self) -> dict:
        """The default design, in the values form."""
        return self.nest({p.path: p.default for p in self.parameters})

    # ---- designs ----
    def validate(self, design: Any, complete: bool = False) -> list[DesignError]:
        """Every fault of ``design`` (any form), in parameter order; ``[]`` if none.

        Unknown parameters, wrong value types, values outside a range or not
        among the options, a full-form ``type`` that differs from the space's,
        and (with ``complete``) missing parameters. In the full form only ``v``
        and ``type`` are checked: ``range`` and ``default_prob`` say how the value
        was drawn (GarmentCode's sampler even edits ``range``).
        """
        return self._read(design, complete)[1]

    def to_flat(self, design: Any, complete: bool = False) -> dict[str, Value]:
        """``{"meta.upper": "Shirt", ...}`` for every parameter, in space order.

        Parameters the design leaves out take their default unless ``complete``.
        Raises the first :class:`DesignError`.
        """
        values, errors = self._read(design, complete)
        if errors:
            raise errors[0]
        return values

    def to_values(self, design: Any, complete: bool = False) -> dict:
        """The nested values form ``{"meta": {"upper": "Shirt"}, ...}``."""
        return self.nest(self.to_flat(design, complete))

    def to_full(self, design: Any, complete: bool = False) -> dict:
        """GarmentCode's form: each leaf ``{"v", "range", "type"[, "default_prob"]}``
        with the space's own range (GarmentCode's sampler output lacks the
        default in ``range`` where it drew another value; this does not)."""
        flat = self.to_flat(design, complete)
        return self.nest({path: self._by_path[path].to_leaf(v) for path, v in flat.items()})

    def nest(self, flat: Mapping[str, Any]) -> dict:
        """Dotted paths to nested dicts, keeping the order of ``flat`` (no validation)."""
        out: dict = {}
        for path, value in flat.items():
            *groups, name = path.split(".")
            node = out
            for g in groups:
                node = node.setdefault(g, {})
            node[name] = value
        return out

    def nest_ordered(self, values: list[Any]) -> dict:
        """One value per parameter, in space order, to the nested form."""
        out: dict = {}
        for (head, name), value in zip(self._split, values, strict=True):
            node = out
            for g in head:
                node = node.setdefault(g, {})
            node[name] = value
        return out

    def _read(self, design: Any, complete: bool) -> tuple[dict[str, Value], list[DesignError]]:
        """The flat values and the errors of a design, remembered for the last
        few designs read (a dataset build reads each design half a dozen times:
        caption, edits, builds); keyed by the design's JSON text, so a changed
        design is read again, and handed out as copies."""
        try:
            key = (json.dumps(design, sort_keys=True, allow_nan=True), complete)
        except (TypeError, ValueError):
            return self._read_uncached(design, complete)
        memo = self.__dict__.setdefault("_read_memo", {})
        hit = memo.get(key)
        if hit is None:
            hit = self._read_uncached(design, complete)
            if len(memo) >= 32:
                memo.pop(next(iter(memo)))
            memo[key] = hit
        return dict(hit[0]), list(hit[1])

    def _read_uncached(
        self, design: Any, complete: bool
    ) -> tuple[dict[str, Value], list[DesignError]]:
        found: dict[str, Value] = {}
        errors: list[DesignError] = []
        if not isinstance(design, Mapping):
            return {}, [DesignError("", f"expected a mapping of parameters, got {_kind(design)}")]
        self._walk(_unwrap(design), "", found, errors)
        flat: dict[str, Value] = {}
        for p in self.parameters:
            if p.path in found:
                flat[p.path] = found[p.path]
            elif complete:
                errors.append(DesignError(p.path, "missing"))
            else:
                flat[p.path] = p.default

        if errors:
            order = {path: i for i, path in enumerate(self._by_path)}

            def rank(err: DesignError) -> tuple[int, str]:
                base = err.path if err.path in order else err.path.rsplit(".", 1)[0]
                return (order.get(base, len(order)), err.path)

            errors.sort(key=rank)
        return flat, errors

    def _walk(self, node: Mapping, prefix: str, found: dict, errors: list[DesignError]) -> None:
        for key, item in node.items():
            if not isinstance(key, str) or not key:
                errors.append(DesignError(prefix, f"parameter names are strings, got {show(key)}"))
                continue
            path = f"{prefix}.{key}" if prefix else key
            if path in self._by_path:
                if path in found:
                    errors.append(DesignError(path, "given twice"))
                    continue
                value = self._leaf_value(self._by_path[path], item, errors)
                if value is not _BAD:
                    found[path] = value
            elif path in self._groups:
                if isinstance(item, Mapping):
                    self._walk(item, path, found, errors)
                else:
                    errors.append(
                        DesignError(path, f"expected a group of parameters, got {show(item)}")
                    )
            else:
                errors.append(DesignError(path, "unknown parameter"))

    @staticmethod
    def _leaf_value(p: Parameter, item: Any, errors: list[DesignError]) -> Any:
        if isinstance(item, Mapping):
            if "v" not in item:
                errors.append(DesignError(p.path, 'expected a value or a {"v": ...} leaf'))
                return _BAD
            extra = sorted(str(k) for k in item if k not in _LEAF_KEYS)
            if extra:
                errors.append(DesignError(f"{p.path}.{extra[0]}", "unknown leaf key"))
                return _BAD
            if "type" in item and item["type"] != p.type:
                message = f"{show(item['type'])} does not match the space's {show(p.type)}"
                errors.append(DesignError(f"{p.path}.type", message))
                return _BAD
            item = item["v"]
        problem = p.problem(item)
        if problem:
            errors.append(DesignError(p.path, problem))
            return _BAD
        return p.canonical(item)


_BAD = object()


def _unwrap(data: Mapping) -> Mapping:
    """GarmentCode's files keep everything under one ``design:`` key."""
    if len(data) == 1 and "design" in data and isinstance(data["design"], Mapping):
        return data["design"]
    return data


@cache
def _default_space() -> DesignSpace:
    text = resources.files("aipparel.garments").joinpath(_DEFAULT_FILE).read_text("utf-8")
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml: 8 ms, not 60
    return DesignSpace.from_dict(yaml.load(text, Loader=loader), source=_DEFAULT_FILE)


# ---- reading a space ----
def _read_groups(node: Mapping, prefix: str, out: list[Parameter], source: str | None) -> None:
    for key, item in node.items():
        if not isinstance(key, str) or not key or "." in key:
            raise DesignError(prefix, f"bad group or parameter name {show(key)}", source)
        path = f"{prefix}.{key}" if prefix else key
        if not isinstance(item, Mapping):
            raise DesignError(
                path, f"expected a group or a leaf with 'v', got {show(item)}", source
            )
        if "v" in item:  # GarmentCode's rule: a mapping with 'v' is a leaf
            out.append(_read_leaf(path, item, source))
        elif not item:
            raise DesignError(path, "empty group", source)
        else:
            _read_groups(item, path, out, source)


def _read_leaf(path: str, leaf: Mapping, source: str | None) -> Parameter:
    def fail(where: str, message: str) -> DesignError:
        return DesignError(f"{path}.{where}" if where else path, message, source)

    extra = sorted(str(k) for k in leaf if k not in _LEAF_KEYS)
    if extra:
        raise fail(extra[0], "unknown leaf key")
    kind = leaf.get("type")
    if kind not in PARAM_TYPES:
        raise fail("type", f"{show(kind)} is not one of {show(list(PARAM_TYPES))}")
    rng = leaf.get("range")
    if not isinstance(rng, list) or not rng:
        raise fail("range", f"expected a non-empty list, got {show(rng)}")
    prob = leaf.get("default_prob")
    if prob is not None:
        if _kind(prob) not in ("int", "float") or not 0 <= prob <= 1:
            raise fail("default_prob", f"expected a probability in [0, 1], got {show(prob)}")
        prob = float(prob)

    if kind in ("int", "float"):
        if len(rng) != 2 or any(_kind(x) not in ("int", kind) for x in rng):
            raise fail("range", f"expected [lo, hi] of {kind}s, got {show(rng)}")
        lo, hi = (float(x) if kind == "float" else int(x) for x in rng)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise fail("range", f"expected finite lo <= hi, got {show(rng)}")
        bounds: tuple[Value, ...] = (lo, hi)
    else:
        bad = [x for x in rng if _kind(x) not in ("str", "int", "float", "bool", "null")]
        if bad:
            raise fail("range", f"options are scalars, got {show(bad[0])}")
        if kind == "bool" and any(_kind(x) != "bool" for x in rng):
            raise fail("range", f"expected true/false options, got {show(rng)}")
        if any(x is None for x in rng) and kind != "select_null":
            raise fail("range", "null is an option only of select_null")
        if any(same_value(a, b) for i, a in enumerate(rng) for b in rng[i + 1 :]):
            raise fail("range", f"repeated option in {show(rng)}")
        bounds = tuple(rng)

    p = Parameter(path, kind, None, bounds, prob)
    problem = p.problem(leaf["v"])
    if problem:
        raise fail("v", f"the default is invalid: {problem}")
    p = Parameter(path, kind, p.canonical(leaf["v"]), bounds, prob)
    if prob is not None and prob < 1 and not _has_alternative(p):
        raise fail("default_prob", "below 1, but no value other than the default can be drawn")
    return p


def _has_alternative(p: Parameter) -> bool:
    if p.type == "float":
        return p.range[1] - p.range[0] > 2e-4
    if p.type == "int":
        return p.range[1] > p.range[0]
    return any(not same_value(o, p.default) for o in p.options)
