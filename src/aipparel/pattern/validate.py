"""Validation: structured findings about whether a pattern can be sewn and simulated.

``validate(pattern)`` returns a list of :class:`Finding` (it never prints or
raises). Errors make a pattern unusable; warnings are worth a look but can be
legitimate (a gathered seam joins edges of different lengths on purpose).

Errors: ``index_out_of_range``, ``too_few_vertices``, ``too_few_edges``,
``loop_not_closed``, ``zero_length_edge``, ``arc_radius_too_small``,
``self_intersection``, ``stitch_missing_panel``, ``stitch_missing_edge``,
``stitch_self``, ``edge_in_two_stitches``, ``panel_order_unknown``, ``no_area``,
``no_panels``.
Warnings: ``stitch_length_mismatch`` (with the length ratio),
``inverted_orientation`` (the edge loop's normal points into the body),
``outline_sliver`` (a self-crossing that folds under 0.5% of the panel's area),
``unused_vertex``, ``panel_order_missing``, ``panel_order_duplicate``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np
import shapely

from aipparel.pattern.errors import panel_path
from aipparel.pattern.geometry import (
    edge_length_bounds,
    edge_polyline,
    panel_edge_length,
    panel_outline,
)
from aipparel.pattern.placement import panel_normal, to_world
from aipparel.pattern.spec import Circle, Panel, Pattern

Severity = Literal["error", "warning"]

#: stitched edges whose lengths differ by more than this ratio get a warning
LENGTH_RATIO_TOLERANCE = 1.05
#: a loop's normal this much against the outward direction is "inverted"
INVERTED_COSINE = -0.5
ZERO_LENGTH = 1e-6  # cm
#: a self-crossing outline folding more than this share of its area is an error
FOLD_FRACTION = 0.005


@dataclass(frozen=True, slots=True)
class Finding:
    severity: Severity
    code: str
    message: str
    panel: str | None = None
    edge: int | None = None
    path: str = ""

    def to_dict(self) -> dict:
        return asdict(self)

    def __str__(self) -> str:
        where = f"{self.path}: " if self.path else ""
        return f"{self.severity}: {where}{self.message} [{self.code}]"


def is_valid(findings: list[Finding]) -> bool:
    return not any(f.severity == "error" for f in findings)


def pattern_is_valid(pattern: Pattern) -> bool:
    """True when the pattern has no validation error (warnings are not computed)."""
    return is_valid(validate(pattern, warnings=False))


def _err(code: str, message: str, panel=None, edge=None, path="") -> Finding:
    return Finding("error", code, message, panel, edge, path)


def _warn(code: str, message: str, panel=None, edge=None, path="") -> Finding:
    return Finding("warning", code, message, panel, edge, path)


# --------------------------------------------------------------------------- structure


def _panel_structure(name: str, panel: Panel) -> list[Finding]:
    out = []
    nv = len(panel.vertices)
    base = panel_path(name)
    if nv < 3:
        out.append(
            _err(
                "too_few_vertices",
                f"a panel needs at least 3 vertices, has {nv}",
                name,
                None,
                f"{base}.vertices",
            )
        )
    if len(panel.edges) < 2:
        out.append(
            _err(
                "too_few_edges",
                f"a panel needs at least 2 edges, has {len(panel.edges)}",
                name,
                None,
                f"{base}.edges",
            )
        )
    for i, e in enumerate(panel.edges):
        for j, v in enumerate((e.start, e.end)):
            if v >= nv:
                out.append(
                    _err(
                        "index_out_of_range",
                        f"vertex {v} does not exist ({nv} vertices)",
                        name,
                        i,
                        f"{base}.edges[{i}].endpoints[{j}]",
                    )
                )
    return out


def structural_errors(pattern: Pattern) -> list[Finding]:
    """Faults that make the pattern unusable by any geometry (indices that point nowhere)."""
    out: list[Finding] = []
    for name, panel in pattern.panels.items():
        out.extend(f for f in _panel_structure(name, panel) if f.code == "index_out_of_range")
    for k, st in enumerate(pattern.stitches):
        for j, side in enumerate((st.a, st.b)):
            path = f"stitches[{k}][{j}]"
            panel = pattern.panels.get(side.panel)
            if panel is None:
                out.append(
                    _err(
                        "stitch_missing_panel",
                        f"panel {side.panel!r} does not exist",
                        side.panel,
                        side.edge,
                        f"{path}.panel",
                    )
                )
            elif side.edge >= len(panel.edges):
                out.append(
                    _err(
                        "stitch_missing_edge",
                        f"edge {side.edge} does not exist (panel {side.panel!r} has {len(panel.edges)} edges)",
                        side.panel,
                        side.edge,
                        f"{path}.edge",
                    )
                )
    return out


# --------------------------------------------------------------------------- geometry


def _panel_geometry(
    name: str, panel: Panel, locate: bool = True
) -> tuple[list[Finding], np.ndarray | None]:
    """Loop, zero-length, arc and self-intersection checks; the outline when usable."""
    out: list[Finding] = []
    base = panel_path(name)
    edges = panel.edges
    n = len(edges)
    for i, e in enumerate(edges):
        nxt = edges[(i + 1) % n]
        if e.end != nxt.start:
            out.append(
                _err(
                    "loop_not_closed",
                    f"edge {i} ends at vertex {e.end} but edge {(i + 1) % n} starts at vertex {nxt.start}",
                    name,
                    i,
                    f"{base}.edges[{i}].endpoints",
                )
            )
    used = {e.start for e in edges} | {e.end for e in edges}
    unused = sorted(set(range(len(panel.vertices))) - used)
    if unused:
        out.append(
            _warn(
                "unused_vertex",
                f"vertices {unused} are not used by any edge",
                name,
                None,
                f"{base}.vertices",
            )
        )

    for i, e in enumerate(edges):
        (sx, sy), (tx, ty) = panel.vertices[e.start], panel.vertices[e.end]
        chord = math.hypot(tx - sx, ty - sy)
        path = f"{base}.edges[{i}]"
        if chord <= ZERO_LENGTH:
            out.append(
                _err(
                    "zero_length_edge",
                    f"edge {i} starts and ends at the same point ({sx}, {sy})",
                    name,
                    i,
                    f"{path}.endpoints",
                )
            )
            continue
        c = e.curvature
        if isinstance(c, Circle) and c.radius < chord / 2 * (1 - 1e-9):
            out.append(
                _err(
                    "arc_radius_too_small",
                    f"arc radius {c.radius:.6g} cm is below half its chord ({chord / 2:.6g} cm)",
                    name,
                    i,
                    f"{path}.curvature.params[0]",
                )
            )
    if any(f.severity == "error" for f in out) or len(panel.vertices) < 3 or n < 2:
        return out, None
    outline = panel_outline(panel)
    if _distinct_points_below_3(outline):
        out.append(
            _err(
                "no_area",
                "the outline encloses no area (all its points are on at most two spots)",
                name,
                None,
                base,
            )
        )
        return out, None
    out.extend(_crossings(name, panel, outline, locate))
    return out, outline


def _distinct_points_below_3(outline: np.ndarray) -> bool:
    if len(outline) < 3:
        return True
    a, b, c = (tuple(p) for p in outline[:3].tolist())
    if a != b and a != c and b != c:  # the usual case: the first three differ
        return False
    other = (outline != outline[0]).any(axis=1)
    if not other.any():
        return True
    third = other & (outline != outline[other][0]).any(axis=1)
    return not third.any()


def _crossings(name: str, panel: Panel, outline: np.ndarray, locate: bool = True) -> list[Finding]:
    """Where the outline crosses itself, judged by the area it folds over.

    A crossing that folds more than ``FOLD_FRACTION`` of the panel's area (a
    bow-tie, an edge cutting through the panel) is an error. A sliver below it is
    a warning: GarmentCode itself emits such slivers where a curve grazes a
    neighbouring edge (4 of its 1,500 reference patterns, each under 1 cm^2) and
    simulators cope with them.
    """
    fold = _fold(outline)
    if fold is None:
        return []
    folded, covered = fold
    pair = _first_crossing(panel) if locate else None
    what = f"edges {pair[0]} and {pair[1]} cross" if pair else "the outline crosses itself"
    base = panel_path(name)
    edge = pair[0] if pair else None
    path = f"{base}.edges[{edge}]" if pair else base
    if covered <= 0 or folded > FOLD_FRACTION * covered:
        return [
            _err(
                "self_intersection",
                f"{what}, folding {folded:.3g} cm^2 of {covered:.4g}",
                name,
                edge,
                path,
            )
        ]
    return [
        _warn(
            "outline_sliver",
            f"{what}, a sliver of {folded:.3g} cm^2 ({100 * folded / covered:.3f}% of the panel)",
            name,
            edge,
            path,
        )
    ]


def _fold(outline: np.ndarray) -> tuple[float, float] | None:
    """(area folded over, area covered) of a self-crossing outline; None if simple.

    The area covered is that of the union of the regions the outline encloses
    (GEOS's "structure" repair, about ten times faster than its "linework" one,
    which keeps only the regions enclosed an odd number of times: the two agree
    wherever no region is enclosed twice, as on all 1,345 self-crossing
    outlines of 3,000 sampled designs). The signed area counts a region the
    outline runs around backwards negatively, so half the difference is the
    area folded over."""
    if shapely.is_simple(shapely.linearrings(outline)):
        return None
    x, y = outline[:, 0], outline[:, 1]
    net = abs(float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) / 2)
    covered = float(shapely.area(shapely.make_valid(shapely.polygons(outline), method="structure")))
    return max(covered - net, 0.0) / 2, covered


def fold_share(panel: Panel) -> float:
    """The share of a panel's covered area that its outline folds over itself:
    0 for a simple outline; ``self_intersection`` is an error above
    ``FOLD_FRACTION``."""
    fold = _fold(panel_outline(panel))
    if fold is None:
        return 0.0
    folded, covered = fold
    return folded / covered if covered > 0 else math.inf


def _first_crossing(panel: Panel) -> tuple[int, int] | None:
    """The first pair of edges that meet other than at a shared end vertex."""
    n = len(panel.edges)
    lines = [shapely.LineString(edge_polyline(panel, i)) for i in range(n)]
    shapely.prepare(lines)
    for i in range(n):
        for j in range(i + 1, n):
            if not lines[i].intersects(lines[j]):
                continue
            ends = {panel.edges[i].start, panel.edges[i].end} & {
                panel.edges[j].start,
                panel.edges[j].end,
            }
            touch = lines[i].intersection(lines[j])
            for v in ends:
                touch = touch.difference(shapely.Point(panel.vertices[v]).buffer(1e-7))
            if not touch.is_empty:
                return i, j
    return None


def _orientation(name: str, panel: Panel, outline: np.ndarray) -> Finding | None:
    """Warn when the loop's normal (right-hand rule) points into the body.

    The body stands on the y axis; "outward" is the horizontal direction from that
    axis to the panel's centroid. Panels almost edge-on to it are not judged.
    """
    x, y = outline[:, 0], outline[:, 1]
    xn, yn = np.append(x[1:], x[0]), np.append(y[1:], y[0])
    cross = x * yn - xn * y
    area = float(cross.sum()) / 2  # the sampled outline's signed area: its sign is all we need
    if area == 0:
        return None
    cx = float(((x + xn) * cross).sum()) / (6 * area)
    cy = float(((y + yn) * cross).sum()) / (6 * area)
    c3 = to_world(panel, [[cx, cy]])[0]
    outward = np.array([c3[0], 0.0, c3[2]])
    norm = float(np.linalg.norm(outward))
    if norm < 1e-6:
        return None
    normal = panel_normal(panel, 1 if area > 0 else -1)
    cosine = float(normal @ outward) / norm
    if cosine < INVERTED_COSINE:
        return _warn(
            "inverted_orientation",
            f"the edge loop's normal points into the body (cosine {cosine:.2f} with the outward direction)",
            name,
            None,
            f"{panel_path(name)}.edges",
        )
    return None


# --------------------------------------------------------------------------- stitches


def _stitches(pattern: Pattern, usable: set[str], lengths: bool = True) -> list[Finding]:
    out: list[Finding] = []
    seen: dict[tuple[str, int], int] = {}
    for k, st in enumerate(pattern.stitches):
        path = f"stitches[{k}]"
        sides = [(st.a.panel, st.a.edge), (st.b.panel, st.b.edge)]
        if not all(p in pattern.panels and i < len(pattern.panels[p].edges) for p, i in sides):
            continue  # reported by structural_errors
        if sides[0] == sides[1]:
            out.append(
                _err(
                    "stitch_self",
                    f"stitch {k} joins edge {sides[0][1]} of {sides[0][0]!r} to itself",
                    sides[0][0],
                    sides[0][1],
                    path,
                )
            )
            continue
        for j, key in enumerate(sides):
            if key in seen:
                out.append(
                    _err(
                        "edge_in_two_stitches",
                        f"edge {key[1]} of {key[0]!r} is already in stitch {seen[key]}",
                        key[0],
                        key[1],
                        f"{path}[{j}]",
                    )
                )
            else:
                seen[key] = k
        if not lengths or sides[0][0] not in usable or sides[1][0] not in usable:
            continue
        pa, pb = pattern.panels[sides[0][0]], pattern.panels[sides[1][0]]
        (la, ha), (lb, hb) = (
            edge_length_bounds(pa, sides[0][1]),
            edge_length_bounds(pb, sides[1][1]),
        )
        if min(la, lb) > 0 and max(ha / lb, hb / la) <= LENGTH_RATIO_TOLERANCE:
            continue  # within tolerance whatever the exact lengths are
        a = panel_edge_length(pa, sides[0][1]) if la != ha else la
        b = panel_edge_length(pb, sides[1][1]) if lb != hb else lb
        if min(a, b) <= 0:
            continue
        ratio = max(a, b) / min(a, b)
        if ratio > LENGTH_RATIO_TOLERANCE:
            out.append(
                _warn(
                    "stitch_length_mismatch",
                    f"stitched edges differ in length: {a:.2f} cm ({sides[0][0]} edge {sides[0][1]}) vs "
                    f"{b:.2f} cm ({sides[1][0]} edge {sides[1][1]}), ratio {ratio:.3f}",
                    sides[0][0],
                    sides[0][1],
                    path,
                )
            )
    return out


def _panel_order(pattern: Pattern) -> list[Finding]:
    if pattern.panel_order is None:
        return []
    out: list[Finding] = []
    seen: set[str] = set()
    for i, n in enumerate(pattern.panel_order):
        path = f"panel_order[{i}]"
        if n in seen:
            out.append(
                _warn("panel_order_duplicate", f"panel {n!r} is listed twice", n, None, path)
            )
        seen.add(n)
        if n not in pattern.panels:
            out.append(_err("panel_order_unknown", f"panel {n!r} does not exist", n, None, path))
    missing = sorted(set(pattern.panels) - seen)
    if missing:
        out.append(
            _warn(
                "panel_order_missing", f"panels {missing} are not listed", None, None, "panel_order"
            )
        )
    return out


# --------------------------------------------------------------------------- entry point


def validate(pattern: Pattern, warnings: bool = True, locate: bool = True) -> list[Finding]:
    """All findings in a stable order: per panel (file order), stitches, panel_order.

    ``warnings=False`` skips the checks that can only warn (orientation, stitched
    lengths): the same errors, about twice as fast, for when only validity counts.
    ``locate=False`` does not look for the two edges of a self-crossing outline
    (which costs more than finding that it crosses): its finding names the panel
    only. The codes found are the same either way.
    """
    structure = structural_errors(pattern)
    findings: list[Finding] = []
    broken = {f.panel for f in structure if f.code == "index_out_of_range"}
    usable: set[str] = set()
    for name, panel in pattern.panels.items():
        findings.extend(_panel_structure(name, panel))
        if name in broken or not panel.edges:
            continue
        geo, outline = _panel_geometry(name, panel, locate)
        findings.extend(geo)
        if outline is not None:
            usable.add(name)
            inverted = _orientation(name, panel, outline) if warnings else None
            if inverted:
                findings.append(inverted)
    findings.extend(f for f in structure if f.code.startswith("stitch_"))
    findings.extend(_stitches(pattern, usable, lengths=warnings))
    findings.extend(_panel_order(pattern))
    if not pattern.panels:
        findings.append(_err("no_panels", "the pattern has no panels", None, None, "panels"))
    return findings


def summarize(findings: list[Finding]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for f in findings:
        counts[f.code] = counts.get(f.code, 0) + 1
    return dict(sorted(counts.items()))


__all__ = [
    "FOLD_FRACTION",
    "Finding",
    "fold_share",
    "is_valid",
    "structural_errors",
    "summarize",
    "validate",
]
