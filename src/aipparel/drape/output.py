"""A drape written out: the settled garment as GLB or OBJ with the body as its own
node, and the report as JSON. The pictures are drawn by
:func:`aipparel.data.images.draped_images` (the dataset's renderer)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from aipparel.drape.simulate import DrapeResult
from aipparel.pattern.export.mesh import METRES, add_body, panel_material, write_scene


def draped_scene(result: DrapeResult, body: bool = True):
    """A ``trimesh.Scene``: one mesh node per panel (named after it, in its drawing
    colour), the settled positions in metres, y up; the body as the node ``body``."""
    import trimesh

    scene = trimesh.Scene()
    mesh = result.mesh
    for k, name in enumerate(mesh.panels):
        keep = np.flatnonzero(mesh.panel_of_vertex == k)
        faces = mesh.faces[mesh.panel_of_face == k]
        if not len(faces):
            continue
        local = np.full(len(mesh.panel_of_vertex), -1, dtype=np.int64)
        local[keep] = np.arange(len(keep))
        part = trimesh.Trimesh(result.positions[keep] * METRES, local[faces], process=False)
        part.visual = trimesh.visual.TextureVisuals(material=panel_material(k))
        scene.add_geometry(part, node_name=name, geom_name=name)
    if body:
        add_body(scene, SimpleNamespace(vertices=result.body_vertices, faces=result.body_faces))
    return scene


def write_draped(result: DrapeResult, path: str | os.PathLike, body: bool = True) -> Path:
    """The settled garment (and the body) as GLB or OBJ by the suffix of ``path``."""
    return write_scene(draped_scene(result, body), path)


def write_report(result: DrapeResult, path: str | os.PathLike, extra: dict | None = None) -> Path:
    """The report as one JSON object (``extra`` keys first), written whole or not at all."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {**(extra or {}), **result.report.to_json()}
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    os.replace(tmp, path)
    return path
