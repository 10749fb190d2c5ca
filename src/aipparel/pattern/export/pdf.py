"""Printable PDF at 1:1: tiled over home paper, or one large sheet.

``a4`` and ``letter`` tile the drawing over pages (portrait or landscape,
whichever needs fewer) with a 1 cm margin the printer may not reach and a 1 cm
overlap between neighbouring tiles. The first page is a cover: the 10 cm test
square (measure it before cutting), the page map (which tile goes where), and
the list of pieces with their cut counts. Every tile is labelled with its row
letter and column number ("B3") and carries alignment marks (crosses in a
circle) in the overlap bands: the same marks print on both neighbours, so
trimming along one page's band line and laying it over the next puts the
drawing back together. ``a0`` tiles the same way on A0 sheets; ``plotter`` puts
the whole drawing on one sheet of its own size, with the test square beside it.
"""

from __future__ import annotations

import math
import os
import string
from pathlib import Path

import numpy as np

from aipparel.pattern.markings import Piece

CM = 72.0 / 2.54  # PDF points per cm
PAPERS = {"a4": (21.0, 29.7), "letter": (21.59, 27.94), "a0": (84.1, 118.9), "plotter": None}
MARGIN = 1.0  # cm the printer may not reach
OVERLAP = 1.0  # cm shared by neighbouring tiles
TEST_SQUARE = 10.0  # cm


def _latin(text: str) -> str:
    return text.encode("latin-1", "replace").decode("latin-1")


def _row_name(r: int) -> str:
    letters = string.ascii_uppercase
    return letters[r] if r < 26 else letters[r // 26 - 1] + letters[r % 26]


def _extent(pieces: list[Piece]) -> tuple[float, float, float, float]:
    pts = [p.cut for p in pieces if len(p.cut)] + [p.sew for p in pieces if len(p.sew)]
    allp = np.vstack(pts) if pts else np.zeros((1, 2))
    (x0, y0), (x1, y1) = allp.min(axis=0) - 0.5, allp.max(axis=0) + 0.5
    return float(x0), float(y0), float(x1), float(y1)


def tile_grid(
    extent: tuple[float, float, float, float], paper: str
) -> tuple[tuple[float, float], int, int]:
    """(page size in cm, rows, columns) covering ``extent`` on ``paper``, in the
    orientation that needs fewer pages."""
    x0, y0, x1, y1 = extent
    w, h = x1 - x0, y1 - y0
    pw, ph = PAPERS[paper]
    best = None
    for size in ((pw, ph), (ph, pw)):
        sx, sy = size[0] - 2 * MARGIN - OVERLAP, size[1] - 2 * MARGIN - OVERLAP
        cols = max(1, math.ceil((w - OVERLAP) / sx))
        rows = max(1, math.ceil((h - OVERLAP) / sy))
        if best is None or rows * cols < best[1] * best[2]:
            best = (size, rows, cols)
    return best


def packed_for(pieces: list[Piece], paper: str) -> list[Piece]:
    """The shelf packing of the pieces that prints on the fewest pages (rows
    from 1 to 12 tiles wide tried; one sheet as wide as the widest piece for a
    plotter)."""
    from aipparel.pattern.markings import shelf_pack

    widest = max((float(np.ptp(p.cut, axis=0)[0]) for p in pieces if len(p.cut)), default=10.0)
    if paper == "plotter":
        total = sum(float(np.prod(np.ptp(p.cut, axis=0))) for p in pieces if len(p.cut))
        return shelf_pack(pieces, max(widest, math.sqrt(total * 1.5)))
    best, best_pages = pieces, None
    pw, ph = PAPERS[paper]
    for across in range(1, 13):
        for page_w in (pw, ph):
            width = across * (page_w - 2 * MARGIN - OVERLAP) - 1.0
            if width < widest:
                continue
            packed = shelf_pack(pieces, width)
            _, rows, cols = tile_grid(_extent(packed), paper)
            key = (rows * cols, abs(rows - cols))  # fewest pages, then the squarest map
            if best_pages is None or key < best_pages:
                best, best_pages = packed, key
    return best


def _ring(c, points: np.ndarray):
    """A closed path through ``points``."""
    path = c.beginPath()
    path.moveTo(*points[0])
    for x, y in points[1:]:
        path.lineTo(x, y)
    path.close()
    return path


def _draw_pieces(c, pieces: list[Piece], allowance: float, detail: bool = True) -> None:
    """Draw in a canvas already scaled to cm (y up)."""
    for p in pieces:
        if len(p.cut) >= 3:
            c.setLineWidth(0.03)
            c.setDash()
            c.setFillColorRGB(0.99, 0.93, 0.94)
            c.setStrokeColorRGB(0, 0, 0)
            c.drawPath(_ring(c, p.cut), stroke=1, fill=1)
        if not detail:
            continue
        if len(p.sew) >= 3 and allowance > 0:
            c.setLineWidth(0.02)
            c.setDash(0.5, 0.25)
            c.setStrokeColorRGB(0.2, 0.2, 0.2)
            c.drawPath(_ring(c, p.sew), stroke=1, fill=0)
            c.setDash()
        c.setStrokeColorRGB(0, 0, 0)
        g = p.grain
        if np.ptp(g, axis=0).any():
            c.setLineWidth(0.03)
            c.line(*g[0], *g[1])
            a, b = g
            d = (b - a) / np.linalg.norm(b - a)
            n = np.array([-d[1], d[0]])
            head = min(2.0, 0.2 * float(np.linalg.norm(b - a)))
            for tip, back in ((b, -d), (a, d)):
                for side in (1, -1):
                    e = tip + back * head + n * side * head * 0.4
                    c.line(*tip, *e)
        if p.fold is not None:
            c.setDash(1, 0.3)
            c.setLineWidth(0.02)
            c.line(*p.fold[0], *p.fold[1])
            c.setDash()
        c.setLineWidth(0.05)
        for k in p.notches:
            s = k.segment()
            c.line(*s[0], *s[1])
        for lab in p.labels:
            font = "Helvetica-Bold" if lab.kind == "name" else "Helvetica"
            grey = 0.35 if lab.kind == "edge" else 0.0
            c.setFillColorRGB(grey, grey, grey)
            c.setFont(font, lab.height)
            c.drawCentredString(lab.at[0], lab.at[1] - 0.35 * lab.height, _latin(lab.text))


def _meets(piece: Piece, x0: float, y0: float, x1: float, y1: float) -> bool:
    """Whether the piece's drawing (cut line and labels) reaches into the box."""
    pts = piece.cut if len(piece.cut) else piece.sew
    if not len(pts):
        return False
    (a, b), (c, d) = pts.min(axis=0) - 2.0, pts.max(axis=0) + 2.0
    return a <= x1 and c >= x0 and b <= y1 and d >= y0


def _mark(c, x: float, y: float, r: float = 0.4) -> None:
    c.setLineWidth(0.02)
    c.setStrokeColorRGB(0, 0, 0)
    c.circle(x, y, r, stroke=1, fill=0)
    c.line(x - 1.6 * r, y, x + 1.6 * r, y)
    c.line(x, y - 1.6 * r, x, y + 1.6 * r)


def _alignment_marks(c, extent, rows: int, cols: int, area: tuple[float, float]) -> None:
    """Crosses in the middle of every overlap band, a few per band, in drawing cm."""
    x0, y0, x1, y1 = extent
    aw, ah = area
    sx, sy = aw - OVERLAP, ah - OVERLAP
    for col in range(1, cols):
        xb = x0 + col * sx + OVERLAP / 2
        for row in range(rows):
            top = y1 - row * sy
            for f in (0.25, 0.75):
                _mark(c, xb, top - f * ah)
    for row in range(1, rows):
        yb = y1 - row * sy - OVERLAP / 2
        for col in range(cols):
            left = x0 + col * sx
            for f in (0.25, 0.75):
                _mark(c, left + f * aw, yb)


def _test_square(c, x: float, y: float) -> None:
    """The 10 cm square, drawn in points (unscaled)."""
    c.setLineWidth(1)
    c.setStrokeColorRGB(0, 0, 0)
    c.rect(x * CM, y * CM, TEST_SQUARE * CM, TEST_SQUARE * CM, stroke=1, fill=0)
    c.setFont("Helvetica", 11)
    c.drawCentredString((x + 5) * CM, (y + 5) * CM, "10 cm x 10 cm")
    c.setFont("Helvetica", 8)
    c.drawCentredString((x + 5) * CM, (y + 4.3) * CM, "print at 100% (no fit to page)")


def write_pdf(
    pieces: list[Piece],
    path: str | os.PathLike,
    paper: str = "a4",
    allowance: float = 0.0,
    title: str = "sewing pattern",
    pack: bool = True,
) -> Path:
    """Write the PDF. ``pack`` moves the pieces (never turning them) into rows
    that need the fewest pages, as one lays pieces out on paper."""
    from reportlab.pdfgen import canvas as rl_canvas

    if paper not in PAPERS:
        raise ValueError(f"paper must be one of {', '.join(PAPERS)}, got {paper!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    if pack:
        pieces = packed_for(pieces, paper)
    extent = _extent(pieces)
    x0, y0, x1, y1 = extent
    w, h = x1 - x0, y1 - y0
    subtitle = f"1:1, units cm, seam allowance {allowance:g} cm"
    if paper == "plotter":
        band = TEST_SQUARE + 4.0
        size = (w + 2 * MARGIN, h + 2 * MARGIN + band)
        c = rl_canvas.Canvas(str(tmp), pagesize=(size[0] * CM, size[1] * CM))
        c.setTitle(_latin(title))
        _test_square(c, MARGIN, MARGIN)
        c.setFont("Helvetica-Bold", 16)
        c.drawString((MARGIN + TEST_SQUARE + 2) * CM, (MARGIN + 8) * CM, _latin(title))
        c.setFont("Helvetica", 11)
        c.drawString((MARGIN + TEST_SQUARE + 2) * CM, (MARGIN + 7) * CM, subtitle)
        c.saveState()
        c.translate((MARGIN - x0) * CM, (MARGIN + band - y0) * CM)
        c.scale(CM, CM)
        _draw_pieces(c, pieces, allowance)
        c.restoreState()
        c.showPage()
        c.save()
        os.replace(tmp, path)
        return path

    (pw, ph), rows, cols = tile_grid(extent, paper)
    aw, ah = pw - 2 * MARGIN, ph - 2 * MARGIN
    sx, sy = aw - OVERLAP, ah - OVERLAP
    n_pages = rows * cols + 1
    c = rl_canvas.Canvas(str(tmp), pagesize=(pw * CM, ph * CM))
    c.setTitle(_latin(title))
    # ---- cover: title, test square, page map, pieces
    top = ph - MARGIN - 1.0
    c.setFont("Helvetica-Bold", 16)
    c.drawString(MARGIN * CM, top * CM, _latin(title))
    c.setFont("Helvetica", 10)
    c.drawString(
        MARGIN * CM,
        (top - 0.7) * CM,
        f"{subtitle}; {rows} x {cols} tiles on {paper.upper()}, "
        f"{OVERLAP:g} cm overlap; {n_pages} pages",
    )
    _test_square(c, MARGIN, top - 1.5 - TEST_SQUARE)
    # page map beside or under the square
    map_w = pw - 2 * MARGIN - (TEST_SQUARE + 1.0 if pw > 2 * TEST_SQUARE + 4 else 0)
    map_top = top - 1.5 if map_w < pw - 2 * MARGIN else top - 2.5 - TEST_SQUARE - 0.5
    map_left = pw - MARGIN - map_w
    map_h = max(5.0, map_top - MARGIN - 2.0 - 0.45 * len(pieces))
    full_w = cols * sx + OVERLAP
    full_h = rows * sy + OVERLAP
    k = min(map_w / full_w, map_h / full_h)
    c.saveState()
    c.translate(map_left * CM, (map_top - full_h * k) * CM)
    c.scale(k * CM, k * CM)
    c.translate(-x0, -(y1 - full_h))
    _draw_pieces(c, pieces, allowance, detail=False)
    c.setLineWidth(0.6 / k / CM * 1.0)
    for r in range(rows):
        for col in range(cols):
            left, upper = x0 + col * sx, y1 - r * sy
            c.setStrokeColorRGB(0.1, 0.3, 0.8)
            c.rect(left, upper - ah, aw, ah, stroke=1, fill=0)
            c.setFillColorRGB(0.1, 0.3, 0.8)
            c.setFont("Helvetica-Bold", min(aw, ah) * 0.25)
            c.drawCentredString(left + aw / 2, upper - ah / 2, f"{_row_name(r)}{col + 1}")
    c.restoreState()
    c.setFillColorRGB(0, 0, 0)
    y = min(top - 2.5 - TEST_SQUARE, map_top - full_h * k - 1.0)
    c.setFont("Helvetica-Bold", 10)
    c.drawString(MARGIN * CM, y * CM, "pieces")
    c.setFont("Helvetica", 8)
    for p in pieces:
        y -= 0.45
        if y < MARGIN:
            break
        c.drawString(
            MARGIN * CM, y * CM, _latin(f"{p.name}: {p.cut_note}, {len(p.notches)} notches")
        )
    c.showPage()
    # ---- tiles
    page = 1
    for r in range(rows):
        for col in range(cols):
            page += 1
            left, upper = x0 + col * sx, y1 - r * sy
            c.saveState()
            path_ = c.beginPath()
            path_.rect(MARGIN * CM, MARGIN * CM, aw * CM, ah * CM)
            c.clipPath(path_, stroke=0, fill=0)
            c.translate((MARGIN - left) * CM, (MARGIN + ah - upper) * CM)
            c.scale(CM, CM)
            _draw_pieces(
                c, [p for p in pieces if _meets(p, left, upper - ah, left + aw, upper)], allowance
            )
            _alignment_marks(c, extent, rows, cols, (aw, ah))
            c.restoreState()
            # the overlap bands this tile shares, as thin dashed lines
            c.setDash(3, 3)
            c.setLineWidth(0.4)
            c.setStrokeColorRGB(0.1, 0.3, 0.8)
            if col > 0:
                c.line(
                    (MARGIN + OVERLAP) * CM,
                    MARGIN * CM,
                    (MARGIN + OVERLAP) * CM,
                    (MARGIN + ah) * CM,
                )
            if r > 0:
                c.line(
                    MARGIN * CM,
                    (MARGIN + ah - OVERLAP) * CM,
                    (MARGIN + aw) * CM,
                    (MARGIN + ah - OVERLAP) * CM,
                )
            c.setDash()
            c.setStrokeColorRGB(0.6, 0.6, 0.6)
            c.rect(MARGIN * CM, MARGIN * CM, aw * CM, ah * CM, stroke=1, fill=0)
            c.setFillColorRGB(0.1, 0.3, 0.8)
            label = f"{_row_name(r)}{col + 1}"
            c.setFont("Helvetica-Bold", 14)
            c.drawString((MARGIN + 0.2) * CM, (MARGIN + ah - 0.6) * CM, label)
            c.setFont("Helvetica", 7)
            c.drawRightString(
                (MARGIN + aw) * CM,
                (MARGIN - 0.5) * CM,
                f"tile {label} (row {_row_name(r)}, column {col + 1}), page {page} of {n_pages}; "
                "trim along the dashed line and lay over the previous tile",
            )
            c.setFillColorRGB(0, 0, 0)
            c.showPage()
    c.save()
    os.replace(tmp, path)
    return path
