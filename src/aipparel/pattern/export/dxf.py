"""DXF in the AAMA/ASTM D6673 layout, the exchange format of garment CAD.

One block per piece, inserted once in model space; in each block, by the
standard's layer numbers:

- ``1``: the cut line (boundary), closed polyline; and the piece's text,
  ``Piece Name: ...``, ``Quantity: ...``, ``Annotation: ...``;
- ``4``: notches, short lines cut into the piece from its cut line;
- ``6``: the mirror (fold) line of a piece symmetric about its grain line;
- ``7``: the grain line;
- ``14``: the sew line, closed polyline;
- ``15``: annotation text: edge numbers as ``aipparel validate`` reports them.

Units are centimetres (``$INSUNITS`` 5, metric). Curves are written as
polylines within :data:`aipparel.pattern.markings.OUTLINE_TOLERANCE` of the
true curve. Block names are the piece names with the characters DXF forbids
replaced; the real name is in the ``Piece Name`` text.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from aipparel.pattern.markings import Piece

LAYERS = {
    "1": "boundary (cut line) and piece text",
    "4": "notches",
    "6": "mirror (fold) line",
    "7": "grain line",
    "14": "sew line",
    "15": "annotation text (edge numbers)",
}


def block_name(name: str, used: set[str]) -> str:
    base = re.sub(r'[<>/\\":;?*|=`\s]', "_", name.encode("ascii", "replace").decode()) or "piece"
    out, k = base, 1
    while out.upper() in used:
        k += 1
        out = f"{base}_{k}"
    used.add(out.upper())
    return out


def dxf_document(pieces: list[Piece], allowance: float):
    import ezdxf
    from ezdxf import units

    doc = ezdxf.new("R2000", setup=False)
    doc.units = units.CM
    doc.header["$MEASUREMENT"] = 1
    for name, description in LAYERS.items():
        doc.layers.add(name).description = description
    msp = doc.modelspace()
    used: set[str] = set()
    for p in pieces:
        base = p.cut.min(axis=0) if len(p.cut) else np.zeros(2)
        bx, by = float(base[0]), float(base[1])
        name = block_name(p.name, used)
        blk = doc.blocks.new(name=name, base_point=(0, 0))

        def rel(points, bx=bx, by=by):
            return [(float(x) - bx, float(y) - by) for x, y in points]

        if len(p.cut) >= 2:
            blk.add_lwpolyline(rel(p.cut), close=True, dxfattribs={"layer": "1"})
        if len(p.sew) >= 2:
            blk.add_lwpolyline(rel(p.sew), close=True, dxfattribs={"layer": "14"})
        if np.ptp(p.grain, axis=0).any():
            a, b = rel(p.grain)
            blk.add_line(a, b, dxfattribs={"layer": "7"})
        if p.fold is not None:
            a, b = rel(p.fold)
            blk.add_line(a, b, dxfattribs={"layer": "6"})
        for notch in p.notches:
            a, b = rel(notch.segment())
            blk.add_line(a, b, dxfattribs={"layer": "4"})
        texts = [
            f"Piece Name: {p.name}",
            f"Quantity: {p.quantity}",
            f"Annotation: {p.cut_note}; seam allowance {allowance:g} cm",
        ]
        where = {lab.kind: lab for lab in p.labels}
        anchor = where.get("name")
        ax, ay = anchor.at if anchor else (float(p.sew[:, 0].mean()), float(p.sew[:, 1].mean()))
        height = anchor.height if anchor else 1.0
        for k, text in enumerate(texts):
            blk.add_text(
                text.encode("ascii", "replace").decode(),
                height=height * (1.0 if k == 0 else 0.7),
                dxfattribs={"layer": "1", "insert": (ax - bx, ay - by - k * 1.3 * height)},
            )
        for lab in p.labels:
            if lab.kind == "edge":
                blk.add_text(
                    lab.text,
                    height=lab.height,
                    dxfattribs={"layer": "15", "insert": (lab.at[0] - bx, lab.at[1] - by)},
                )
        msp.add_blockref(name, (bx, by))
    return doc


def write_dxf(pieces: list[Piece], path: str | os.PathLike, allowance: float) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    dxf_document(pieces, allowance).saveas(tmp)
    os.replace(tmp, path)
    return path


def read_pieces(path: str | os.PathLike) -> dict[str, dict[str, list[np.ndarray]]]:
    """What a CAD program reads back: per piece name (from its ``Piece Name``
    text), the entities of each layer in model-space cm (polylines as (N, 2)
    arrays, lines as (2, 2), texts as their strings)."""
    import ezdxf

    doc = ezdxf.readfile(path)
    out: dict[str, dict[str, list]] = {}
    for ref in doc.modelspace().query("INSERT"):
        blk = doc.blocks.get(ref.dxf.name)
        ox, oy = ref.dxf.insert.x, ref.dxf.insert.y
        layers: dict[str, list] = {}
        name = ref.dxf.name
        for e in blk:
            layer = e.dxf.layer
            if e.dxftype() == "LWPOLYLINE":
                pts = np.array([(x + ox, y + oy) for x, y, *_ in e.get_points()])
                layers.setdefault(layer, []).append(pts)
            elif e.dxftype() == "LINE":
                layers.setdefault(layer, []).append(
                    np.array(
                        [
                            [e.dxf.start.x + ox, e.dxf.start.y + oy],
                            [e.dxf.end.x + ox, e.dxf.end.y + oy],
                        ]
                    )
                )
            elif e.dxftype() == "TEXT":
                layers.setdefault(f"{layer}:text", []).append(e.dxf.text)
                if e.dxf.text.startswith("Piece Name: "):
                    name = e.dxf.text[len("Piece Name: ") :]
        out[name] = layers
    return out
