"""Drape: a sewing pattern simulated as a garment on a body, on a CPU or a GPU.

``drape(pattern, body="mean_all")`` meshes the pattern's panels, places them
around the body, pairs the vertices of every stitch, closes the seams and
settles the garment under gravity with Newton's VBD cloth solver
(:mod:`aipparel.drape.simulate`), and returns the settled mesh with a report
that says whether the drape is sound. :mod:`aipparel.drape.output` writes it as
GLB, OBJ and JSON; the pictures are drawn by :func:`aipparel.data.images.draped_images`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from aipparel.drape import simulate as _simulation
from aipparel.drape.mesh import GarmentMesh, MeshError, mesh_garment
from aipparel.drape.simulate import DrapeReport, DrapeResult, DrapeSettings
from aipparel.pattern.spec import Pattern


class DrapeError(ValueError):
    """A drape that cannot be started: a pattern that cannot be meshed, an unknown body."""


def drape(
    pattern: Pattern,
    body="mean_all",
    settings: DrapeSettings | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    device: str | None = None,
) -> DrapeResult:
    """Drape ``pattern`` on ``body``: a packaged body's name (GarmentCode's
    ``mean_all`` by default) or any object with ``vertices`` (V, 3) in cm (y up,
    feet at y = 0, facing +z) and ``faces`` (F, 3), closed and wound outward.
    A mesh that would have more than ``settings.max_vertices`` vertices is made
    coarser to about that many (the report's ``resolution`` says what was used).
    """
    s = settings or DrapeSettings()
    if isinstance(body, str):
        from aipparel.garments.body import BodyError, body_mesh

        try:
            body = body_mesh(body)
        except BodyError as err:
            raise DrapeError(str(err)) from None
    try:
        mesh = mesh_garment(pattern, s.resolution)
        if s.max_vertices and len(mesh.vertices) > s.max_vertices:
            # time grows with the vertices: a long dress at 3 cm has 3,900 of them
            coarser = s.resolution * math.sqrt(len(mesh.vertices) / s.max_vertices)
            mesh = mesh_garment(pattern, round(coarser, 2))
    except MeshError as err:
        raise DrapeError(str(err)) from None
    return _simulation.simulate(
        mesh,
        body.vertices,
        body.faces,
        s,
        progress=progress,
        device=device,
        body_parts=getattr(body, "parts", None),
        part_names=tuple(getattr(body, "part_names", ())),
    )


__all__ = [
    "DrapeError",
    "DrapeReport",
    "DrapeResult",
    "DrapeSettings",
    "GarmentMesh",
    "drape",
    "mesh_garment",
]
