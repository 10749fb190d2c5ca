"""Edge-loop normalisation for files written with ``normalized_edge_loops: false``.

A normalised panel lists its edges as one loop, edge ``k`` running from vertex
``k`` to vertex ``k + 1`` and the last one back to vertex 0. Older files may list
edges in any order and index vertices freely. :func:`normalize_edge_loops`
re-chains the edges (starting from the file's first edge, keeping its direction,
so the loop's orientation and hence the panel's normal are unchanged), renumbers
vertices to follow the loop, drops vertices no edge uses, and remaps stitches to
the new edge indices. A panel whose edges do not form one loop is left as it is
for :func:`aipparel.validate` to report.
"""

from __future__ import annotations

from dataclasses import replace

from aipparel.pattern.spec import Circle, Cubic, Edge, Panel, Pattern, Quadratic, Stitch, StitchSide


def _chain(panel: Panel) -> list[int] | None:
    """Edge indices in loop order, or None when the edges are not a single loop."""
    edges = panel.edges
    nv = len(panel.vertices)
    if not edges or any(e.start >= nv or e.end >= nv for e in edges):
        return None
    by_start: dict[int, list[int]] = {}
    for i, e in enumerate(edges):
        by_start.setdefault(e.start, []).append(i)
    if any(len(v) != 1 for v in by_start.values()):
        return None
    order = [0]
    while len(order) < len(edges):
        nxt = by_start.get(edges[order[-1]].end)
        if nxt is None or nxt[0] in order:
            return None
        order.append(nxt[0])
    if edges[order[-1]].end != edges[0].start:
        return None
    return order


def normalize_panel(panel: Panel) -> tuple[Panel, dict[int, int]]:
    """(normalised panel, old edge index -> new edge index)."""
    order = _chain(panel)
    if order is None:
        return panel, {i: i for i in range(len(panel.edges))}
    return _in_order(panel, order), {old: k for k, old in enumerate(order)}


def _in_order(panel: Panel, order: list[int]) -> Panel:
    """The panel's edges ``order[0], order[1], ...`` as a normalised loop: edge
    ``k`` from vertex ``k`` (old edge ``order[k]``'s start) to ``k + 1``."""
    n = len(order)
    vertices = tuple(panel.vertices[panel.edges[i].start] for i in order)
    edges = tuple(
        Edge(k, (k + 1) % n, panel.edges[i].curvature, panel.edges[i].label)
        for k, i in enumerate(order)
    )
    return replace(panel, vertices=vertices, edges=edges)


def normalize_edge_loops(pattern: Pattern) -> Pattern:
    panels = {}
    maps: dict[str, dict[int, int]] = {}
    for name, panel in pattern.panels.items():
        panels[name], maps[name] = normalize_panel(panel)

    def side(s: StitchSide) -> StitchSide:
        m = maps.get(s.panel)
        return StitchSide(s.panel, m.get(s.edge, s.edge)) if m else s

    stitches = tuple(Stitch(side(s.a), side(s.b), s.right_wrong) for s in pattern.stitches)
    properties = dict(pattern.properties)
    properties["normalized_edge_loops"] = True
    return replace(pattern, panels=panels, stitches=stitches, properties=properties)


# --------------------------------------------------------------------------- loop starts


def is_normalized_loop(panel: Panel) -> bool:
    """True when edge ``k`` runs from vertex ``k`` to ``k + 1`` and every vertex is used."""
    n = len(panel.edges)
    return (
        n > 0
        and len(panel.vertices) == n
        and all(e.start == k and e.end == (k + 1) % n for k, e in enumerate(panel.edges))
    )


def lowest_vertex(panel: Panel) -> int | None:
    """The vertex with the smallest ``x + y`` (the first of equals). None unless
    the panel is one normalised loop."""
    if not is_normalized_loop(panel):
        return None
    sums = [float(x) + float(y) for x, y in panel.vertices]
    return min(range(len(sums)), key=sums.__getitem__)


def _reversed_curvature(c):
    """The same curve, described along the edge run the other way."""
    if isinstance(c, Quadratic):
        u, v = c.control
        return Quadratic((1.0 - float(u), -float(v)))
    if isinstance(c, Cubic):
        (u1, v1), (u2, v2) = c.control1, c.control2
        return Cubic((1.0 - float(u2), -float(v2)), (1.0 - float(u1), -float(v1)))
    if isinstance(c, Circle):
        return Circle(c.radius, c.large_arc, not c.right)
    return c


def reverse_panel(panel: Panel) -> Panel:
    """A normalised panel's loop run the other way from the same vertex 0: new
    edge ``j`` is old edge ``n - 1 - j`` reversed (curvature mirrored to match),
    so the outline is unchanged and its orientation flips."""
    n = len(panel.edges)
    vertices = tuple(panel.vertices[(-j) % n] for j in range(n))
    edges = tuple(
        Edge(j, (j + 1) % n, _reversed_curvature(panel.edges[n - 1 - j].curvature),
             panel.edges[n - 1 - j].label)
        for j in range(n)
    )  # fmt: skip
    return replace(panel, vertices=vertices, edges=edges)


def rotate_panel(panel: Panel, start: int) -> Panel:
    """A normalised panel's loop begun at vertex (and edge) ``start``: edge ``k``
    becomes edge ``(k - start) % n``. The outline, its orientation, each edge's
    curvature and label, and the placement are unchanged."""
    n = len(panel.edges)
    start %= n
    if start == 0:
        return panel
    return _in_order(panel, [(k + start) % n for k in range(n)])


def reloop(panel: Panel, start: int, reverse: bool = False) -> tuple[Panel, list[int]]:
    """(the loop begun at vertex ``start``, run the other way when ``reverse``;
    old edge index -> new edge index). ``reverse`` first: vertex ``start`` is an
    index into the reversed loop."""
    n = len(panel.edges)
    edge_map = list(range(n))
    if reverse:
        panel = reverse_panel(panel)
        edge_map = [n - 1 - e for e in edge_map]
    start %= n
    panel = rotate_panel(panel, start)
    return panel, [(e - start) % n for e in edge_map]


def reloop_pattern(pattern: Pattern, loops: dict[str, tuple[int, bool]]) -> Pattern:
    """``pattern`` with each named panel relooped (``loops[name] = (start,
    reverse)``, :func:`reloop`) and the stitches renumbered with it. Panels that
    are not one normalised loop, or not named, are left as they are."""
    maps: dict[str, list[int]] = {}
    panels = dict(pattern.panels)
    for name, (start, reverse) in loops.items():
        panel = panels.get(name)
        if panel is None or not is_normalized_loop(panel):
            continue
        if start % len(panel.edges) == 0 and not reverse:
            continue
        panels[name], maps[name] = reloop(panel, start, reverse)
    if not maps:
        return pattern

    def side(s: StitchSide) -> StitchSide:
        m = maps.get(s.panel)
        return s if m is None or not 0 <= s.edge < len(m) else StitchSide(s.panel, m[s.edge])

    stitches = tuple(Stitch(side(s.a), side(s.b), s.right_wrong) for s in pattern.stitches)
    return replace(pattern, panels=panels, stitches=stitches)
