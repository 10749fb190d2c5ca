"""SVG at 1:1: real units, true curves, one group per layer.

The document is ``width="...mm"`` wide with a ``viewBox`` in centimetres, so it
prints at full size and opens at the right size in Inkscape or Illustrator.
Sew lines are written with the edges' own curves: straight lines, quadratic and
cubic Beziers as ``Q`` and ``C``, circular arcs as ``A``. Layers (Inkscape
layers, plain groups elsewhere): ``cut`` (the cut line; the sew line offset by
the seam allowance, a polyline), ``sew``, ``grain``, ``fold``, ``notches`` and
``labels`` (piece names, cut counts, edge numbers).
"""

from __future__ import annotations

import os
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from aipparel.pattern.geometry import bezier_controls, edge_ends
from aipparel.pattern.markings import Piece
from aipparel.pattern.spec import Circle, Pattern

CUT_FILL = "#fbe9ec"
INK = "#000000"
SEW_INK = "#3c3c3c"


def _text(value: str) -> str:
    return escape(value.encode("utf-8", "replace").decode("utf-8"))


def _attr(value: str) -> str:
    return quoteattr(value.encode("utf-8", "replace").decode("utf-8"))


def _pt(p) -> str:
    """A drawing point (cm, y up) in SVG user units (cm, y down)."""
    return f"{float(p[0]):.4f},{-float(p[1]):.4f}"


def _poly_d(points: np.ndarray, closed: bool = True) -> str:
    if len(points) == 0:
        return ""
    d = "M" + " L".join(_pt(p) for p in points)
    return d + (" Z" if closed else "")


def sew_path(pattern: Pattern, piece: Piece) -> str:
    """The piece's sew line as SVG path data with the edges' true curves."""
    panel = pattern.panels[piece.name]
    flip = np.linalg.det(piece.linear) < 0  # mirrored drawings turn arcs the other way
    parts: list[str] = []
    for i, edge in enumerate(panel.edges):
        s, e = edge_ends(panel, edge)
        S, E = piece.to_drawing([s])[0], piece.to_drawing([e])[0]
        if i == 0:
            parts.append("M" + _pt(S))
        c = edge.curvature
        if c is None or np.allclose(s, e):
            parts.append("L" + _pt(E))
        elif isinstance(c, Circle):
            chord = float(np.linalg.norm(e - s))
            r = max(float(c.radius), chord / 2)
            right = bool(c.right) != bool(flip)
            # in y-down SVG, sweep 1 bulges to the left of start -> end as drawn
            parts.append(
                f"A{r:.4f},{r:.4f} 0 {int(bool(c.large_arc))} {0 if right else 1} {_pt(E)}"
            )
        else:
            cp = piece.to_drawing(bezier_controls(s, e, c))
            cmd = "Q" if len(cp) == 3 else "C"
            parts.append(cmd + " ".join(_pt(p) for p in cp[1:]))
    return " ".join(parts) + " Z"


def svg_document(pattern: Pattern, pieces: list[Piece], allowance: float) -> str:
    pts = [p.cut for p in pieces if len(p.cut)] + [p.sew for p in pieces if len(p.sew)]
    allp = np.vstack(pts) if pts else np.zeros((1, 2))
    margin = 2.0
    x0, y0 = allp.min(axis=0) - margin
    x1, y1 = allp.max(axis=0) + margin
    w, h = float(x1 - x0), float(y1 - y0)
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<svg xmlns="http://www.w3.org/2000/svg" '
        'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" '
        f'width="{w * 10:.3f}mm" height="{h * 10:.3f}mm" '
        f'viewBox="{x0:.4f} {-y1:.4f} {w:.4f} {h:.4f}">',
        f"<title>sewing pattern, 1:1, units cm, seam allowance {allowance:g} cm</title>",
    ]

    def layer(key: str, label: str, body: list[str]) -> None:
        out.append(f'<g id="{key}" inkscape:groupmode="layer" inkscape:label="{label}">')
        out.extend(body)
        out.append("</g>")

    cut, sew, grain, fold, notch, labels = [], [], [], [], [], []
    for p in pieces:
        name = _attr(p.name)
        if len(p.cut) >= 3:
            cut.append(
                f'<path id="cut-{p.index}" data-piece={name} d="{_poly_d(p.cut)}" '
                f'fill="{CUT_FILL}" stroke="{INK}" stroke-width="0.06"/>'
            )
        if pattern.panels[p.name].edges:
            dash = ' stroke-dasharray="0.5,0.25"' if allowance > 0 else ""
            sew.append(
                f'<path id="sew-{p.index}" data-piece={name} d="{sew_path(pattern, p)}" '
                f'fill="none" stroke="{SEW_INK}" stroke-width="0.04"{dash}/>'
            )
        g = p.grain
        if np.ptp(g, axis=0).any():
            a, b = g
            d = (b - a) / np.linalg.norm(b - a)
            n = np.array([-d[1], d[0]])
            head = min(2.0, 0.2 * float(np.linalg.norm(b - a)))
            arrows = [
                [b - d * head + n * head * 0.4, b, b - d * head - n * head * 0.4],
                [a + d * head + n * head * 0.4, a, a + d * head - n * head * 0.4],
            ]
            grain.append(
                f'<g data-piece={name}><path d="{_poly_d(g, False)}" stroke="{INK}" '
                f'stroke-width="0.05" fill="none"/>'
                + "".join(
                    f'<path d="{_poly_d(np.array(h_), False)}" stroke="{INK}" stroke-width="0.05" fill="none"/>'
                    for h_ in arrows
                )
                + "</g>"
            )
            if p.fold is not None:
                fold.append(
                    f'<path data-piece={name} d="{_poly_d(p.fold, False)}" stroke="{INK}" '
                    'stroke-width="0.04" stroke-dasharray="1,0.3,0.2,0.3" fill="none"/>'
                )
        for k in p.notches:
            notch.append(
                f'<path data-piece={name} data-edge="{k.edge}" d="{_poly_d(k.segment(), False)}" '
                f'stroke="{INK}" stroke-width="0.06"/>'
            )
        for lab in p.labels:
            weight = ' font-weight="bold"' if lab.kind == "name" else ""
            fill = "#555555" if lab.kind == "edge" else INK
            labels.append(
                f'<text x="{lab.at[0]:.3f}" y="{-lab.at[1]:.3f}" font-family="sans-serif" '
                f'font-size="{lab.height:.3f}" text-anchor="middle" dominant-baseline="central" '
                f'fill="{fill}" data-piece={name} data-kind="{lab.kind}"{weight}>{_text(lab.text)}</text>'
            )
    layer("cut", "cut line", cut)
    layer("sew", "sew line", sew)
    layer("grain", "grain line", grain)
    layer("fold", "fold line", fold)
    layer("notches", "notches", notch)
    layer("labels", "labels", labels)
    # a 10 cm test square to check the print scale
    sx, sy = x0 + margin / 2, y0 + margin / 2
    out.append(
        f'<g id="scale"><rect x="{sx:.3f}" y="{-(sy + 10):.3f}" width="10" height="10" fill="none" '
        f'stroke="{INK}" stroke-width="0.05"/><text x="{sx + 5:.3f}" y="{-(sy + 5):.3f}" '
        'font-family="sans-serif" font-size="1" text-anchor="middle" dominant-baseline="central">'
        "10 cm</text></g>"
    )
    out.append("</svg>")
    return "\n".join(out) + "\n"


def write_svg(
    pattern: Pattern, pieces: list[Piece], path: str | os.PathLike, allowance: float
) -> Path:
    from aipparel.pattern.render import _atomic_write

    return _atomic_write(path, svg_document(pattern, pieces, allowance).encode("utf-8"))
