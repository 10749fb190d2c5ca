"""The pattern in 3D: GLB (glTF binary) and OBJ, with trimesh.

Every panel is triangulated (a constrained Delaunay triangulation of its
outline, shapely) and placed as the simulator places it (rotation
``R = Rz @ Ry @ Rx`` about the local origin, then the translation). One mesh
node per panel, named after it, in the colour the drawings give it; one line
node per stitch (``stitch_K``) holding its two edges in the same colour, so the
pairs can be read off; the body mesh, when given, as the node ``body``.
Units are metres (glTF's), y up, the body facing +z.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import shapely

from aipparel.pattern.geometry import edge_polyline, panel_outline
from aipparel.pattern.placement import to_world
from aipparel.pattern.spec import Pattern

METRES = 0.01  # cm -> m


def _rgba(hex_colour: str, alpha: int = 255) -> list[int]:
    h = hex_colour.lstrip("#")
    return [int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16), alpha]


def triangulate(outline: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 2), faces (F, 3)) of a polygon's constrained Delaunay
    triangulation; faces wound as the outline is."""
    poly = shapely.Polygon(outline)
    if not poly.is_valid:
        poly = poly.buffer(0)
    if poly.is_empty or poly.area <= 0:
        return np.zeros((0, 2)), np.zeros((0, 3), dtype=np.int64)
    tris = shapely.constrained_delaunay_triangles(poly)
    verts: dict[tuple[float, float], int] = {}
    faces = []
    for tri in tris.geoms:
        ring = list(tri.exterior.coords)[:3]
        faces.append([verts.setdefault((round(x, 9), round(y, 9)), len(verts)) for x, y in ring])
    v = np.array(list(verts), dtype=float).reshape(-1, 2)
    f = np.array(faces, dtype=np.int64).reshape(-1, 3)
    # wind every face like the outline (counter-clockwise outlines face +z)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    x, y = outline[:, 0], outline[:, 1]
    ccw = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)) >= 0
    flip = (cross < 0) if ccw else (cross > 0)
    f[flip] = f[flip][:, ::-1]
    return v, f


def pattern_scene(pattern: Pattern, body=None):
    """A ``trimesh.Scene`` of the placed panels, the stitches and the body."""
    import trimesh

    from aipparel.pattern.render import stitch_colour

    scene = trimesh.Scene()
    order = pattern.ordered_panel_names()
    for k, name in enumerate(order):
        panel = pattern.panels[name]
        v2, f = triangulate(panel_outline(panel, tolerance=0.02))
        if not len(f):
            continue
        v3 = to_world(panel, v2) * METRES
        mesh = trimesh.Trimesh(v3, f, process=False)
        mesh.visual = trimesh.visual.TextureVisuals(material=panel_material(k))
        scene.add_geometry(mesh, node_name=name, geom_name=name)
    for k, st in enumerate(pattern.stitches):
        lines = []
        for side in (st.a, st.b):
            panel = pattern.panels.get(side.panel)
            if panel is None or not 0 <= side.edge < len(panel.edges):
                continue
            lines.append(to_world(panel, edge_polyline(panel, side.edge, tolerance=0.1)) * METRES)
        if not lines:
            continue
        from trimesh.path.entities import Line

        vertices = np.vstack(lines)
        starts = np.cumsum([0] + [len(line) for line in lines[:-1]])
        entities = [
            Line(np.arange(s, s + len(line))) for s, line in zip(starts, lines, strict=True)
        ]
        path = trimesh.path.Path3D(entities=entities, vertices=vertices, process=False)
        path.colors = np.array([_rgba(stitch_colour(k))] * len(path.entities), dtype=np.uint8)
        scene.add_geometry(path, node_name=f"stitch_{k}", geom_name=f"stitch_{k}")
    if body is not None:
        add_body(scene, body)
    return scene


def panel_material(k: int):
    """The glTF material of the ``k``-th panel: its drawing colour, two-sided, matte."""
    from trimesh.visual.material import PBRMaterial

    from aipparel.pattern.render import panel_colour

    return PBRMaterial(
        name=f"panel_{k}",
        baseColorFactor=_rgba(panel_colour(k)),
        doubleSided=True,
        metallicFactor=0.0,
        roughnessFactor=0.9,
    )


def add_body(scene, body) -> None:
    """Add the body mesh (``vertices`` in cm, ``faces``) to ``scene`` as the node ``body``."""
    import trimesh
    from trimesh.visual.material import PBRMaterial

    material = PBRMaterial(name="body", baseColorFactor=[200, 200, 205, 255], metallicFactor=0.0)
    mesh = trimesh.Trimesh(
        np.asarray(body.vertices, dtype=float) * METRES, np.asarray(body.faces), process=False
    )
    mesh.visual = trimesh.visual.TextureVisuals(material=material)
    scene.add_geometry(mesh, node_name="body", geom_name="body")


def write_mesh(pattern: Pattern, path: str | os.PathLike, body=None) -> Path:
    """GLB or OBJ by the suffix of ``path``."""
    return write_scene(pattern_scene(pattern, body), path)


def write_scene(scene, path: str | os.PathLike) -> Path:
    """A ``trimesh.Scene`` as GLB or OBJ (beside its MTL) by the suffix of ``path``,
    written whole or not at all."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".glb", ".obj"):
        raise ValueError(f"{path}: unknown 3D format {suffix!r}; use .glb or .obj")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}{suffix}")
    if suffix == ".glb":
        tmp.write_bytes(scene.export(file_type="glb"))
    else:  # OBJ beside its MTL (one material per object, so that viewers colour them)
        obj, mtl = _obj_text(scene, path.with_suffix(".mtl").name)
        mtl_path = path.with_suffix(".mtl")
        mtl_tmp = mtl_path.with_name(f".{mtl_path.name}.tmp-{os.getpid()}")
        mtl_tmp.write_text(mtl)
        os.replace(mtl_tmp, mtl_path)
        tmp.write_text(obj)
    os.replace(tmp, path)
    return path


def _obj_text(scene, mtl_name: str) -> tuple[str, str]:
    """One OBJ object (``o NAME``, material ``NAME``) per panel and the body,
    vertices in metres; and the MTL text with each object's colour."""
    lines = ["# sewing pattern panels in 3D, metres, y up", f"mtllib {mtl_name}"]
    mtl = ["# colours of the panels and the body"]
    base = 1
    for name, geom in scene.geometry.items():
        if not hasattr(geom, "faces"):
            continue
        safe = "".join(ch if ch.isascii() and not ch.isspace() else "_" for ch in name) or "panel"
        rgba = getattr(getattr(geom.visual, "material", None), "baseColorFactor", None)
        r, g, b = (
            (np.asarray(rgba[:3], dtype=float) / 255.0) if rgba is not None else (0.8, 0.8, 0.8)
        )
        mtl += [f"newmtl {safe}", f"Kd {r:.4f} {g:.4f} {b:.4f}", "Ka 0 0 0", "d 1", ""]
        lines += [f"o {safe}", f"usemtl {safe}"]
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in geom.vertices]
        lines += [f"f {a + base} {b_ + base} {c + base}" for a, b_, c in geom.faces]
        base += len(geom.vertices)
    return "\n".join(lines) + "\n", "\n".join(mtl) + "\n"
