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

from aipparel.pattern.spec import Edge, Panel, Pattern, Stitch, StitchSide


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
    n = len(order)
    new_vertices = tuple(panel.vertices[panel.edges[i].start] for i in order)
    new_edges = tuple(
        Edge(k, (k + 1) % n, panel.edges[i].curvature, panel.edges[i].label)
        for k, i in enumerate(order)
    )
    return replace(panel, vertices=new_vertices, edges=new_edges), {
        old: k for k, old in enumerate(order)
    }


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
