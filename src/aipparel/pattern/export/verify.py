"""Read an export back with the tools its users have and measure it against
the pattern: DXF with ezdxf, SVG with svgpathtools, PDF with pdfplumber, GLB
and OBJ with trimesh. Each function returns its figures (deviations in cm);
``tests/test_export.py`` and ``benchmarks/bench_export.py`` hold them to the
tolerances of the issue (0.01 cm)."""

from __future__ import annotations

import math
import os

import numpy as np
import shapely

from aipparel.pattern.geometry import edge_ends, edge_point, panel_area
from aipparel.pattern.markings import Piece
from aipparel.pattern.spec import Pattern

DENSE = 400  # samples per edge of the true curve


def true_outline(pattern: Pattern, piece: Piece) -> np.ndarray:
    """The sew line sampled densely from the exact edge curves, drawing cm."""
    panel = pattern.panels[piece.name]
    parts = []
    for edge in panel.edges:
        s, e = edge_ends(panel, edge)
        if np.allclose(s, e):
            parts.append(s[None])
            continue
        parts.append(edge_point(s, e, edge.curvature, np.linspace(0, 1, DENSE)))
    return piece.to_drawing(np.vstack(parts))


def _deviation(true_pts: np.ndarray, ring_pts: np.ndarray) -> float:
    """Largest distance between the true curve and a read-back closed line, both ways."""
    ring = shapely.LinearRing(ring_pts)
    a = float(shapely.distance(shapely.points(true_pts), ring).max())
    truth = shapely.LinearRing(true_pts)
    b = float(shapely.distance(shapely.points(ring_pts), truth).max())
    return max(a, b)


def _allowance_error(sew: np.ndarray, cut: np.ndarray, allowance: float) -> float:
    """How far the cut line strays from "the sew line offset outwards by the
    allowance": the cut line must enclose the sew line, and its nearest approach
    to the sew line must be the allowance (mitred corners lie farther out, and a
    dart is bridged, so farther is allowed)."""
    if allowance == 0:
        return _deviation(sew, cut)
    inside = shapely.Polygon(cut).buffer(1e-6).contains(shapely.Polygon(sew).buffer(0))
    if not inside:
        return math.inf
    dense = shapely.get_coordinates(shapely.segmentize(shapely.LinearRing(cut), 0.05))
    d = shapely.distance(shapely.points(dense), shapely.LinearRing(sew))
    return float(abs(d.min() - allowance))


def check_dxf(
    pattern: Pattern, pieces: list[Piece], path: str | os.PathLike, allowance: float
) -> dict:
    from aipparel.pattern.export.dxf import read_pieces

    got = read_pieces(path)
    sew_dev, cut_dev, missing, notches = 0.0, 0.0, [], 0
    for p in pieces:
        layers = got.get(p.name)
        if layers is None or "14" not in layers or "1" not in layers:
            missing.append(p.name)
            continue
        sew_dev = max(sew_dev, _deviation(true_outline(pattern, p), layers["14"][0]))
        cut_dev = max(cut_dev, _allowance_error(layers["14"][0], layers["1"][0], allowance))
        notches += len(layers.get("4", []))
        if not any(t == f"Piece Name: {p.name}" for t in layers.get("1:text", [])):
            missing.append(p.name)
    return {
        "pieces": len(got),
        "missing": missing,
        "sew_deviation_cm": sew_dev,
        "cut_allowance_error_cm": cut_dev,
        "notches": notches,
    }


def check_svg(pattern: Pattern, pieces: list[Piece], path: str | os.PathLike) -> dict:
    import re

    from svgpathtools import svg2paths2

    paths, attrs, svg_attrs = svg2paths2(str(path))
    vb = [float(v) for v in svg_attrs["viewBox"].split()]
    width_mm = float(re.match(r"([\d.]+)mm", svg_attrs["width"]).group(1))
    height_mm = float(re.match(r"([\d.]+)mm", svg_attrs["height"]).group(1))
    by_id = {a.get("id"): pth for pth, a in zip(paths, attrs, strict=True)}
    dev, missing, commands = 0.0, [], set()
    for p in pieces:
        pth = by_id.get(f"sew-{p.index}")
        if pth is None:
            missing.append(p.name)
            continue
        for a in attrs:
            if a.get("id") == f"sew-{p.index}":
                commands |= set(re.findall(r"[A-Za-z]", a["d"]))
        pts = []
        for seg in pth:
            z = np.array([seg.point(t) for t in np.linspace(0, 1, 400)])
            pts.append(np.stack([z.real, -z.imag], axis=1))
        dev = max(dev, _deviation(true_outline(pattern, p), np.vstack(pts)))
    return {
        "pieces": sum(1 for k in by_id if str(k).startswith("sew-")),
        "missing": missing,
        "sew_deviation_cm": dev,
        "mm_per_unit": (width_mm / vb[2] + height_mm / vb[3]) / 2,
        "path_commands": "".join(sorted(commands)),
    }


def check_pdf(path: str | os.PathLike) -> dict:
    import pdfplumber

    from aipparel.pattern.export.pdf import CM, TEST_SQUARE

    with pdfplumber.open(path) as pdf:
        pages = len(pdf.pages)
        first = pdf.pages[0]
        side = TEST_SQUARE * CM
        squares = [
            r
            for r in first.rects
            if abs(r["width"] - side) < 0.05 and abs(r["height"] - side) < 0.05
        ]
        size = (float(first.width), float(first.height))
        text = first.extract_text() or ""
    square_cm = (squares[0]["width"] / CM, squares[0]["height"] / CM) if squares else None
    return {
        "pages": pages,
        "page_cm": (size[0] / CM, size[1] / CM),
        "test_square_cm": square_cm,
        "cover_text": text,
    }


def check_mesh(pattern: Pattern, path: str | os.PathLike, body: bool) -> dict:
    import trimesh

    from aipparel.pattern.placement import rotation_matrix

    loaded = trimesh.load(str(path), force="scene", process=False)
    geoms = dict(loaded.geometry)
    area_err, plane_err, missing = 0.0, 0.0, []
    for name, panel in pattern.panels.items():
        g = geoms.get(name)
        if g is None or not hasattr(g, "faces"):
            missing.append(name)
            continue
        # the geometry in the file is in its node's frame; here nodes carry no transform
        area = float(g.area) * 1e4  # m^2 -> cm^2
        true = panel_area(panel)
        area_err = max(area_err, abs(area - true) / max(true, 1e-9))
        normal = rotation_matrix(panel.rotation)[:, 2]
        offset = np.asarray(panel.translation, dtype=float) @ normal
        plane_err = max(
            plane_err, float(np.abs(np.asarray(g.vertices) * 100 @ normal - offset).max())
        )
    return {
        "meshes": sum(1 for g in geoms.values() if hasattr(g, "faces")),
        "missing": missing,
        "body": "body" in geoms,
        "max_area_error": area_err,
        "max_off_plane_cm": plane_err,
        "stitch_nodes": sum(1 for k in geoms if str(k).startswith("stitch_")),
    }
