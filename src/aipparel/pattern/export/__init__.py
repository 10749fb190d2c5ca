"""Exports for CAD, printing and 3D: DXF (AAMA/ASTM D6673), tiled PDF, SVG at
1:1, GLB and OBJ.

:func:`export_pattern` writes one format; the flat formats (DXF, PDF, SVG)
draw the marked pieces of :mod:`aipparel.pattern.markings` (cut line with the
seam allowance, sew line, grain line, notches, names, cut counts, edge numbers).
"""

from __future__ import annotations

import os
from pathlib import Path

from aipparel.pattern.markings import CORNERS, pieces
from aipparel.pattern.spec import Pattern

FORMATS = ("dxf", "pdf", "svg", "glb", "obj")


def export_pattern(
    pattern: Pattern,
    path: str | os.PathLike,
    to: str | None = None,
    seam_allowance: float = 1.0,
    corners: str = "mitre",
    paper: str = "a4",
    body=None,
    title: str | None = None,
) -> Path:
    """Write ``pattern`` to ``path`` as ``to`` (default: the suffix of ``path``).

    ``seam_allowance`` (cm, 0 for none) and ``corners`` (mitre or square) shape
    the cut line of DXF, PDF and SVG; ``paper`` (a4, letter, a0, plotter) the
    PDF; ``body`` (a mesh with ``vertices`` and ``faces`` in cm) is added to GLB
    and OBJ as its own node."""
    fmt = (to or Path(path).suffix.lstrip(".")).lower()
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    if corners not in CORNERS:
        raise ValueError(f"corners must be one of {', '.join(CORNERS)}, got {corners!r}")
    if not (0 <= seam_allowance <= 10):
        raise ValueError(f"seam allowance must be between 0 and 10 cm, got {seam_allowance:g}")
    if fmt in ("glb", "obj"):
        from aipparel.pattern.export.mesh import write_mesh

        path = Path(path)
        if path.suffix.lower() != f".{fmt}":
            path = path.with_suffix(f".{fmt}")
        return write_mesh(pattern, path, body)
    marked = pieces(pattern, seam_allowance, corners)
    if fmt == "dxf":
        from aipparel.pattern.export.dxf import write_dxf

        return write_dxf(marked, path, seam_allowance)
    if fmt == "svg":
        from aipparel.pattern.export.svg import write_svg

        return write_svg(pattern, marked, path, seam_allowance)
    from aipparel.pattern.export.pdf import write_pdf

    return write_pdf(marked, path, paper, seam_allowance, title or Path(path).stem)


__all__ = ["FORMATS", "export_pattern"]
