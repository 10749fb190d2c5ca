"""Front and back pictures of a garment for the dataset: shaded panels on a body.

GarmentCodeData pairs every pattern with renders of the garment draped on a body
by a cloth simulator. Draping takes 4 to 16 s a garment on a CPU
(:mod:`aipparel.drape`; :func:`draped_images` draws a drape), so by default
the dataset stands in a simpler picture: each panel is put where the pattern
places it in 3D (its rotation and translation, the flat panels around the body
before draping), in
front of GarmentCode's mean body (:func:`aipparel.garments.body.body_mesh`), and
both are drawn by one small renderer:

- **Camera.** Orthographic, turned :data:`AZIMUTH` degrees about the vertical
  axis (toward the wearer's left in the front view, the wearer's right in the
  back view, which is the front camera turned half a turn) and raised
  :data:`ELEVATION` degrees, looking slightly down. A straight-on view sees the
  hood's side panels and the lapel's back pieces exactly edge-on, as lines; this
  small turn gives them area (a third of it for the hood) while the front
  panels keep 93% of their width (see docs/dataset.md, "Pictures", for the
  measurement that chose the angles).
- **Shading.** Every surface is a set of planar polygons with an outward normal
  (a panel's is its plane's normal, signed by the winding of its outline; a
  mesh's triangles follow their winding). The side facing the camera is the
  outside or the inside of the garment, drawn in the panel's colour or in a
  darker, greyer one; either is lit by a Lambert term for a light fixed to the
  camera, up and to the right, so panels at different angles read as 3D. Placed
  panels are drawn one-sided by default (``insides=False``): GarmentCode puts a
  garment's front and back panels 45 cm apart, so a turned camera would see the
  inside of each back panel beside the front one, where a worn garment has
  nothing; a draped mesh, drawn two-sided, shows its inside only through its
  openings.
- **Visibility.** A z-buffer (:func:`_fill_polygons`, compiled by numba): each
  pixel shows the nearest surface, so the body hides the back panels where the
  front ones do not cover it and shows through the gaps between parts. Seams
  (where one panel meets another, the body or the background) are drawn as thin
  dark lines.
- **Frame.** The garment alone fills the square with a :data:`MARGIN` on every
  side, the same frame for the front and the back views (the body may be cut
  by the edge, the garment never). :attr:`GarmentImages.frame` keeps the scale:
  ``(x_min, y_min, side)`` in cm in the camera's picture plane, so a point ``p``
  (cm) lands at pixel ``to_pixels(p, view, frame, size)``. ``frame="body"`` gives
  the old fixed square around the body (:data:`BODY_FRAME`) instead.

The core (:func:`render`) draws any list of :class:`Surface` (flat placed panels
from :func:`panel_surface`, a triangle mesh from :func:`mesh_surface`), so a
draped garment mesh can be drawn the same way later. Pictures are drawn at
:data:`SUPERSAMPLE` times the size and reduced, and the same pattern always
gives the same PNG bytes. The body is projected, shaded and rasterised once per
view into a fine depth map (:func:`_body_backdrop`), pasted into each picture;
what a garment costs is its own panels, the compositing and the PNG encoding.
"""

from __future__ import annotations

import functools
import math
import struct
import zlib
from dataclasses import dataclass, replace

import numba
import numpy as np
from PIL import Image

from aipparel.garments.body import BodyMesh, body_mesh
from aipparel.pattern.geometry import panel_outline
from aipparel.pattern.placement import panel_normal, to_world
from aipparel.pattern.render import panel_colour
from aipparel.pattern.spec import Pattern

__all__ = [
    "AZIMUTH",
    "BODY_FRAME",
    "DEFAULT_SIZE",
    "ELEVATION",
    "GarmentImages",
    "Surface",
    "camera",
    "garment_frame",
    "garment_images",
    "mesh_surface",
    "panel_surface",
    "project_points",
    "render",
    "render_view",
    "to_pixels",
    "visible_panels",
]

#: (x_min, y_min, side) in cm: the fixed square around the mean body for
#: ``frame="body"``, from below the feet to above the head
BODY_FRAME = (-100.0, -20.0, 200.0)
DEFAULT_SIZE = 256
SUPERSAMPLE = 2
#: camera turn about the vertical axis and its rise, in degrees
AZIMUTH = 22.0
ELEVATION = 10.0
#: empty share of the side on each side of the garment in a fitted frame
MARGIN = 0.04
BACKGROUND = (255, 255, 255)
OUTLINE = np.array([70, 62, 60], dtype=np.int64)
#: light direction in the camera's frame (right, up, toward the viewer): from the
#: upper right, the side the camera has turned to, so the side panels it sees are lit
LIGHT = (0.45, 0.55, 1.0)
AMBIENT = 0.42
BODY_RGB = (214, 206, 198)
#: the inside of a panel: its colour mixed with this grey, then darkened
INSIDE_GREY = (120, 120, 128)
INSIDE_MIX = 0.45
INSIDE_DARK = 0.72
#: zlib level of the PNGs (rows unfiltered): 1 takes 0.8 ms for a 256 px picture,
#: where Pillow's encoder (adaptive row filters) takes 2.0 ms at any level; the
#: files are 7% larger (20.9 against 19.6 kB on 40 reference patterns)
PNG_LEVEL = 1
#: outline tolerance in cm for panel outlines
TOLERANCE = 0.4

VIEWS = ("front", "back")


@dataclass(frozen=True)
class GarmentImages:
    """The two PNG files of one garment, as bytes, and the frame they share.

    ``frame``: ``(x_min, y_min, side)`` in cm in each view's picture plane
    (:func:`project_points`): the square's lower left corner and its side, so
    ``side / size`` is cm per pixel.
    """

    front: bytes
    back: bytes
    frame: tuple[float, float, float]


# --------------------------------------------------------------------------- camera


@functools.lru_cache(maxsize=32)
def camera(
    view: str, azimuth: float = AZIMUTH, elevation: float = ELEVATION
) -> tuple[np.ndarray, np.ndarray]:
    """(M, light) of a view: ``M`` (3, 3) maps world cm to (u right, v up, w toward
    the viewer) cm, orthographic; ``light``: the unit world direction toward the light.
    """
    if view not in VIEWS:
        raise ValueError(f"view must be 'front' or 'back', got {view!r}")
    az = math.radians(azimuth + (180.0 if view == "back" else 0.0))
    el = math.radians(elevation)
    toward = np.array([math.sin(az) * math.cos(el), math.sin(el), math.cos(az) * math.cos(el)])
    right = np.array([math.cos(az), 0.0, -math.sin(az)])
    up = np.cross(toward, right)
    m = np.vstack([right, up, toward])
    light = m.T @ np.asarray(LIGHT, dtype=float)
    m.flags.writeable = False
    light = light / np.linalg.norm(light)
    light.flags.writeable = False
    return m, light


def project_points(points, view: str, m: np.ndarray | None = None) -> np.ndarray:
    """World points (N, 3) cm -> (N, 3): (u, v) in the view's picture plane, w depth."""
    mat = camera(view)[0] if m is None else m
    return np.asarray(points, dtype=float).reshape(-1, 3) @ mat.T


def to_pixels(points, view: str, frame: tuple[float, float, float], size: int) -> np.ndarray:
    """World points (N, 3) cm -> (N, 2) pixel (column, row) in a ``size`` picture
    with ``frame`` (rows grow downward; pixel ``(c, r)`` covers [c, c+1) x [r, r+1))."""
    uv = project_points(points, view)[:, :2]
    x0, y0, side = frame
    out = np.empty((len(uv), 2))
    out[:, 0] = (uv[:, 0] - x0) / side * size
    out[:, 1] = (y0 + side - uv[:, 1]) / side * size
    return out


# --------------------------------------------------------------------------- surfaces


@dataclass(frozen=True, eq=False)
class Surface:
    """Planar polygons in world cm: polygon ``i`` is ``points[index[offsets[i]:
    offsets[i+1]]]``, facing ``normals[i]`` (outward, unit), drawn in
    ``outside[i]`` / ``inside[i]`` (RGB 0..255) by which side the camera sees.
    ``group``: polygons of one group draw no seam between them (a panel, a body).
    ``one_sided``: only the outside is drawn (a closed mesh, whose inside never shows;
    flat placed panels by default, see :func:`render_view`).
    """

    points: np.ndarray
    index: np.ndarray
    offsets: np.ndarray
    normals: np.ndarray
    outside: np.ndarray
    inside: np.ndarray
    group: np.ndarray
    one_sided: bool = False
    #: the name of group ``base + i`` (panels), where known
    names: tuple[str, ...] = ()


def _inside_colour(rgb: np.ndarray) -> np.ndarray:
    grey = np.asarray(INSIDE_GREY, dtype=float)
    return (rgb * (1 - INSIDE_MIX) + grey * INSIDE_MIX) * INSIDE_DARK


def _hex_rgb(colour: str) -> tuple[int, int, int]:
    return int(colour[1:3], 16), int(colour[3:5], 16), int(colour[5:7], 16)


def panel_surface(pattern: Pattern, group_base: int = 1) -> Surface:
    """The pattern's panels as placed in 3D, one polygon (and one group) per panel,
    coloured by panel order (:func:`aipparel.pattern.render.panel_colour`)."""
    pts, offsets, normals, colours, names = [], [0], [], [], []
    for k, name in enumerate(pattern.ordered_panel_names()):
        panel = pattern.panels[name]
        outline = panel_outline(panel, TOLERANCE)
        if len(outline) < 3:
            continue
        x, y = outline[:, 0], outline[:, 1]
        area = float(x[:-1] @ y[1:] - x[1:] @ y[:-1] + x[-1] * y[0] - x[0] * y[-1])
        if area == 0:
            continue
        pts.append(to_world(panel, outline))
        offsets.append(offsets[-1] + len(outline))
        normals.append(panel_normal(panel, 1 if area > 0 else -1))
        colours.append(_hex_rgb(panel_colour(k)))
        names.append(name)
    n = len(normals)
    rgb = np.asarray(colours, dtype=float).reshape(n, 3)
    return Surface(
        points=np.vstack(pts) if pts else np.zeros((0, 3)),
        index=np.arange(offsets[-1], dtype=np.int64),
        offsets=np.asarray(offsets, dtype=np.int64),
        normals=np.asarray(normals, dtype=float).reshape(n, 3),
        outside=rgb,
        inside=_inside_colour(rgb),
        group=np.arange(group_base, group_base + n, dtype=np.int64),
        names=tuple(names),
    )


def mesh_surface(
    vertices, faces, rgb=BODY_RGB, group=0, one_sided: bool = True, names: tuple[str, ...] = ()
) -> Surface:
    """A triangle mesh (vertices (V, 3) cm, faces (F, 3), counter-clockwise seen from
    outside) as one group of polygons in one colour, or ``rgb`` (F, 3) and
    ``group`` (F,) per face."""
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces, dtype=np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    n = np.cross(b - a, c - a)
    length = np.linalg.norm(n, axis=1)
    keep = length > 0
    f, n = f[keep], n[keep] / length[keep, None]
    colours = np.broadcast_to(np.asarray(rgb, dtype=float), (len(keep), 3))[keep]
    groups = np.broadcast_to(np.asarray(group, dtype=np.int64), (len(keep),))[keep]
    return Surface(
        points=v,
        index=f.reshape(-1),
        offsets=np.arange(0, 3 * len(f) + 1, 3, dtype=np.int64),
        normals=n,
        outside=np.ascontiguousarray(colours),
        inside=_inside_colour(colours),
        group=np.ascontiguousarray(groups),
        one_sided=one_sided,
        names=names,
    )


@dataclass(frozen=True, eq=False)
class _Projected:
    """A surface seen by one camera: picture-plane points, the polygons kept, the
    plane of each (w = a u + b v + c, cm) and its shaded colour and group."""

    uvw: np.ndarray
    index: np.ndarray
    offsets: np.ndarray
    planes: np.ndarray
    rgb: np.ndarray
    group: np.ndarray
    shade: np.ndarray


def _project(surface: Surface, m: np.ndarray, light: np.ndarray) -> _Projected:
    """``surface`` seen by the camera ``m`` lit from ``light``: see :class:`_Projected`."""
    uvw = surface.points @ m.T
    towards = m[2]  # the world direction toward the viewer
    facing = surface.normals @ towards
    keep = facing > 1e-9 if surface.one_sided else np.abs(facing) > 1e-9
    counts = np.diff(surface.offsets)
    index = surface.index[np.repeat(keep, counts)]
    offsets = np.concatenate([[0], np.cumsum(counts[keep])]).astype(np.int64)
    normals = surface.normals[keep]
    front = facing[keep] > 0
    seen = np.where(front[:, None], normals, -normals)
    lambert = np.clip(seen @ light, 0.0, 1.0)
    shade = AMBIENT + (1 - AMBIENT) * lambert
    base = np.where(front[:, None], surface.outside[keep], surface.inside[keep])
    rgb = np.clip(np.rint(base * shade[:, None]), 0, 255).astype(np.uint8)
    # the plane through the polygon's first point: w = w0 - (nu (u - u0) + nv (v - v0)) / nw
    nv = normals @ m.T  # a rotation keeps normals
    first = uvw[index[offsets[:-1]]] if len(index) else np.zeros((0, 3))
    a = -nv[:, 0] / nv[:, 2]
    b = -nv[:, 1] / nv[:, 2]
    c = first[:, 2] - a * first[:, 0] - b * first[:, 1]
    return _Projected(
        uvw=uvw,
        index=index,
        offsets=offsets,
        planes=np.column_stack([a, b, c]) if len(a) else np.zeros((0, 3)),
        rgb=rgb,
        group=surface.group[keep],
        shade=shade,
    )


@dataclass(frozen=True, eq=False)
class _Backdrop:
    """A surface drawn once into a fine grid (``res`` cm per cell, top left corner
    ``(u0, v_top)`` in the picture plane): its depth and polygon ids (-1: empty),
    pasted into each picture by nearest cell instead of being rasterised again."""

    depth: np.ndarray
    ids: np.ndarray
    rgb: np.ndarray
    u0: float
    v_top: float
    res: float


#: cm per cell of the body's cached depth map (finer than a picture's pixel at
#: twice 256 px unless the garment is under 77 cm across)
BACKDROP_RES = 0.15
#: cm: the blur that smooths the body's facets in its cached picture
BODY_SMOOTH = 0.6


@functools.lru_cache(maxsize=8)
def _body_backdrop(name: str, view: str, azimuth: float, elevation: float) -> _Backdrop:
    mesh: BodyMesh = body_mesh(name)
    m, light = camera(view, azimuth, elevation)
    pr = _project(mesh_surface(mesh.vertices, mesh.faces, BODY_RGB, group=0), m, light)
    res = BACKDROP_RES
    lo, hi = pr.uvw[:, :2].min(axis=0) - res, pr.uvw[:, :2].max(axis=0) + res
    w, h = (int(math.ceil(d / res)) for d in hi - lo)
    u0, v_top = float(lo[0]), float(lo[1] + h * res)
    zbuf = np.full((h, w), -np.inf)
    ids = np.full((h, w), -1, dtype=np.int32)
    _fill_polygons(*_pixel_space(pr, u0, v_top, res), zbuf, ids, 0)
    # smooth the facets: the shade of each cell, blurred over the body (not its
    # edge), quantised to 256 levels of one colour, so the ids become levels
    from scipy.ndimage import gaussian_filter

    mask = ids >= 0
    shade = np.where(mask, pr.shade[np.maximum(ids, 0)], 0.0)
    sigma = BODY_SMOOTH / res
    blurred = gaussian_filter(shade, sigma) / np.maximum(gaussian_filter(mask * 1.0, sigma), 1e-6)
    levels = np.where(mask, np.clip(np.rint(blurred * 255), 0, 255), -1).astype(np.int32)
    lut = np.rint(np.outer(np.arange(256) / 255, BODY_RGB)).astype(np.uint8)
    return _Backdrop(zbuf.astype(np.float32), levels, lut, u0, v_top, res)


def _pixel_space(pr: _Projected, x0: float, top: float, s: float):
    """(pixel points, index, offsets, pixel planes) of ``pr`` in a grid of ``s`` cm
    cells whose top left corner is ``(x0, top)``."""
    px = np.empty((len(pr.uvw), 2))
    px[:, 0] = (pr.uvw[:, 0] - x0) / s
    px[:, 1] = (top - pr.uvw[:, 1]) / s
    # w = A u + B v + C with u = x0 + s x, v = top - s y
    a, b, c = pr.planes[:, 0], pr.planes[:, 1], pr.planes[:, 2]
    planes = np.column_stack([a * s, -b * s, c + a * x0 + b * top])
    return px, pr.index, pr.offsets, planes


# --------------------------------------------------------------------------- rasterisation


@numba.njit(cache=True)
def _fill_polygons(px, index, offsets, planes, zbuf, ibuf, first_id):  # pragma: no cover
    """Scan-convert polygons into a z-buffer (larger w is nearer).

    ``px``: (N, 2) pixel (x, y) of the points; polygon ``p`` is
    ``px[index[offsets[p]:offsets[p+1]]]`` (even-odd rule), its depth
    ``planes[p, 0] * x + planes[p, 1] * y + planes[p, 2]``. A pixel is covered when
    its centre is inside; it takes ``first_id + p`` in ``ibuf`` when nearer than
    what is there.
    """
    h, w = zbuf.shape
    longest = 3
    for p in range(offsets.shape[0] - 1):
        longest = max(longest, offsets[p + 1] - offsets[p])
    xs = np.empty(longest + 1)
    for p in range(offsets.shape[0] - 1):
        s, e = offsets[p], offsets[p + 1]
        n = e - s
        if n < 3:
            continue
        ymin, ymax = 1e30, -1e30
        for i in range(s, e):
            y = px[index[i], 1]
            ymin = min(ymin, y)
            ymax = max(ymax, y)
        r0 = max(0, int(math.ceil(ymin - 0.5)))
        r1 = min(h - 1, int(math.floor(ymax - 0.5)))
        pa, pb, pc = planes[p, 0], planes[p, 1], planes[p, 2]
        for r in range(r0, r1 + 1):
            yc = r + 0.5
            k = 0
            for i in range(n):
                q0 = index[s + i]
                q1 = index[s + (i + 1) % n]
                y0, y1 = px[q0, 1], px[q1, 1]
                if (y0 <= yc) != (y1 <= yc):
                    x0, x1 = px[q0, 0], px[q1, 0]
                    xs[k] = x0 + (yc - y0) * (x1 - x0) / (y1 - y0)
                    k += 1
            for i in range(1, k):  # insertion sort: a handful of crossings
                v = xs[i]
                j = i - 1
                while j >= 0 and xs[j] > v:
                    xs[j + 1] = xs[j]
                    j -= 1
                xs[j + 1] = v
            for m in range(0, k - 1, 2):
                c0 = max(0, int(math.ceil(xs[m] - 0.5)))
                c1 = min(w - 1, int(math.ceil(xs[m + 1] - 0.5)) - 1)
                base = pb * yc + pc
                for c in range(c0, c1 + 1):
                    z = pa * (c + 0.5) + base
                    if z > zbuf[r, c]:
                        zbuf[r, c] = z
                        ibuf[r, c] = first_id + p


@numba.njit(cache=True)
def _compose(ibuf, lut, glut, outline, factor, out):  # pragma: no cover
    """The picture from the z-buffer's ids: each pixel's colour ``lut[id + 1]``, seams
    (a pixel beside one of another group, one of the two a garment's, group > 0) in
    ``outline``, then every ``factor`` x ``factor`` block averaged into ``out``."""
    h, w = ibuf.shape
    g = np.empty((h, w), dtype=np.int32)
    seam = np.zeros((h, w), dtype=np.bool_)
    for i in range(h):
        for j in range(w):
            g[i, j] = glut[ibuf[i, j] + 1]
        for j in range(w - 1):
            a, b = g[i, j], g[i, j + 1]
            if a != b and (a > 0 or b > 0):
                seam[i, j] = True
                seam[i, j + 1] = True
        if i > 0:
            for j in range(w):
                a, b = g[i - 1, j], g[i, j]
                if a != b and (a > 0 or b > 0):
                    seam[i - 1, j] = True
                    seam[i, j] = True
    n = factor * factor
    half = n // 2
    o0, o1, o2 = outline[0], outline[1], outline[2]
    for r in range(out.shape[0]):
        for c in range(out.shape[1]):
            acc0, acc1, acc2 = half, half, half
            for i in range(r * factor, r * factor + factor):
                for j in range(c * factor, c * factor + factor):
                    if seam[i, j]:
                        acc0 += o0
                        acc1 += o1
                        acc2 += o2
                    else:
                        slot = ibuf[i, j] + 1
                        acc0 += lut[slot, 0]
                        acc1 += lut[slot, 1]
                        acc2 += lut[slot, 2]
            out[r, c, 0] = acc0 // n
            out[r, c, 1] = acc1 // n
            out[r, c, 2] = acc2 // n


@numba.njit(cache=True)
def _paste(zbuf, ibuf, depth, ids, u0, v_top, res, x0, top, s, first_id):  # pragma: no cover
    """Copy a backdrop's nearest cell into every pixel (centre) it covers."""
    h, w = zbuf.shape
    bh, bw = ids.shape
    cols = np.empty(w, dtype=np.int64)
    j0, j1 = w, 0
    for j in range(w):
        cols[j] = int(math.floor((x0 + (j + 0.5) * s - u0) / res))
        if 0 <= cols[j] < bw:
            j0 = min(j0, j)
            j1 = max(j1, j + 1)
    for i in range(h):
        bi = int(math.floor((v_top - (top - (i + 0.5) * s)) / res))
        if bi < 0 or bi >= bh:
            continue
        for j in range(j0, j1):
            bj = cols[j]
            k = ids[bi, bj]
            if k >= 0 and depth[bi, bj] > zbuf[i, j]:
                zbuf[i, j] = depth[bi, bj]
                ibuf[i, j] = first_id + k


def rasterise(
    projected: list[_Projected],
    frame: tuple[float, float, float],
    big: int,
    backdrop: _Backdrop | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The z-buffer pass: (ids (big, big) int32, colours (K + 1, 3), groups (K + 1,))
    where pixel ``(r, c)`` shows polygon ``ids[r, c]`` (-1: background, row 0 of the
    tables); the backdrop's cells come first, then each projected surface's polygons."""
    x0, y0, side = frame
    s = side / big
    top = y0 + side
    zbuf = np.full((big, big), -np.inf)
    ibuf = np.full((big, big), -1, dtype=np.int32)
    colours = [np.asarray([BACKGROUND], dtype=np.uint8)]
    groups = [np.asarray([-1], dtype=np.int32)]
    first = 0
    if backdrop is not None:
        b = backdrop
        _paste(zbuf, ibuf, b.depth, b.ids, b.u0, b.v_top, b.res, x0, top, s, 0)
        colours.append(b.rgb)
        groups.append(np.zeros(len(b.rgb), dtype=np.int32))
        first = len(b.rgb)
    for pr in projected:
        if len(pr.planes) == 0:
            continue
        _fill_polygons(*_pixel_space(pr, x0, top, s), zbuf, ibuf, first)
        colours.append(pr.rgb)
        groups.append(pr.group.astype(np.int32))
        first += len(pr.planes)
    return ibuf, np.concatenate(colours), np.concatenate(groups)


def render(
    projected: list[_Projected],
    frame: tuple[float, float, float],
    size: int,
    backdrop: _Backdrop | None = None,
) -> Image.Image:
    """Rasterise projected surfaces (over a cached ``backdrop``, group 0) into a
    ``size`` RGB picture of ``frame``.

    Draws at ``SUPERSAMPLE`` times the size with a z-buffer, darkens seams between
    groups where a garment group (> 0) is on one side, then averages down.
    """
    ibuf, lut, groups = rasterise(projected, frame, size * SUPERSAMPLE, backdrop)
    out = np.empty((size, size, 3), dtype=np.uint8)
    _compose(ibuf, lut.astype(np.int64), groups, OUTLINE, SUPERSAMPLE, out)
    return Image.fromarray(out, "RGB")


# --------------------------------------------------------------------------- garments


def _panel_bounds(surface: Surface, views=VIEWS) -> tuple[np.ndarray, np.ndarray] | None:
    """The (lo, hi) corners of what the views draw of ``surface``, in picture-plane cm."""
    uv = []
    counts = np.diff(surface.offsets)
    for view in views:
        m = camera(view)[0]
        pts = surface.points
        if surface.one_sided:
            shown = np.repeat(surface.normals @ m[2] > 1e-9, counts)
            pts = pts[surface.index[shown]]
        uv.append(pts @ m[:2].T)
    uv = np.vstack(uv)
    if len(uv) == 0:
        return None
    return uv.min(axis=0), uv.max(axis=0)


def garment_frame(pattern: Pattern, surface: Surface | None = None) -> tuple[float, float, float]:
    """The fitted frame ``(x_min, y_min, side)`` (cm): the square around what the
    front and back pictures show of the garment (its projections; a one-sided
    surface, the default, only the panels facing each camera), with :data:`MARGIN`
    of the side free on each side."""
    surf = replace(panel_surface(pattern), one_sided=True) if surface is None else surface
    bounds = _panel_bounds(surf)
    if bounds is None:
        return BODY_FRAME
    lo, hi = bounds
    side = float(max(hi - lo)) / (1 - 2 * MARGIN) + 1e-6
    centre = (lo + hi) / 2
    return float(centre[0] - side / 2), float(centre[1] - side / 2), side


def _frame_of(pattern: Pattern, surface: Surface, frame) -> tuple[float, float, float]:
    if isinstance(frame, tuple):
        x0, y0, side = (float(v) for v in frame)
        if not side > 0:
            raise ValueError(f"frame side must be positive, got {side}")
        return x0, y0, side
    if frame == "fit":
        return garment_frame(pattern, surface)
    if frame == "body":
        return BODY_FRAME
    raise ValueError(f"frame must be 'fit', 'body' or (x_min, y_min, side), got {frame!r}")


def render_view(
    pattern: Pattern,
    view: str,
    size: int = DEFAULT_SIZE,
    frame: str | tuple[float, float, float] = "fit",
    body: str | None = "mean_all",
    surface: Surface | None = None,
    insides: bool = False,
) -> Image.Image:
    """The ``front`` or ``back`` picture as an RGB ``size`` x ``size`` image.

    ``frame``: ``"fit"`` (the garment's :func:`garment_frame`), ``"body"``
    (:data:`BODY_FRAME`) or ``(x_min, y_min, side)`` in cm. ``body``: the body mesh
    drawn behind the garment (None: none). ``surface``: the pattern's
    :func:`panel_surface` when already made. ``insides``: also draw the panels the
    camera sees from inside (off by default: the placed panels stand apart, so the
    inside of a back panel would show beside the front one, where a worn garment
    has none; a draped mesh shows its inside only through its openings).
    """
    if size < 8:
        raise ValueError(f"size must be at least 8 px, got {size}")
    m, light = camera(view)
    surf = panel_surface(pattern) if surface is None else surface
    if not insides and not surf.one_sided:
        surf = replace(surf, one_sided=True)
    fixed = _frame_of(pattern, surf, frame)
    backdrop = None if body is None else _body_backdrop(body, view, AZIMUTH, ELEVATION)
    return render([_project(surf, m, light)], fixed, size, backdrop)


def visible_panels(
    pattern: Pattern,
    view: str,
    size: int = DEFAULT_SIZE,
    frame: str | tuple[float, float, float] = "fit",
    body: str | None = "mean_all",
    insides: bool = False,
) -> dict[str, int]:
    """{panel name: pixels it shows} in the ``view`` picture (before the reduction to
    ``size``: counts are of the ``SUPERSAMPLE`` times larger grid), for checks."""
    m, light = camera(view)
    surf = replace(panel_surface(pattern), one_sided=not insides)
    fixed = _frame_of(pattern, surf, frame)
    backdrop = None if body is None else _body_backdrop(body, view, AZIMUTH, ELEVATION)
    ibuf, _, groups = rasterise([_project(surf, m, light)], fixed, size * SUPERSAMPLE, backdrop)
    g = groups[ibuf + 1]
    counts = np.bincount(g[g > 0], minlength=len(surf.names) + 1)
    return {n: int(counts[i + 1]) for i, n in enumerate(surf.names) if counts[i + 1]}


def png_bytes(img: Image.Image) -> bytes:
    """An 8-bit RGB PNG of the picture: the rows unfiltered, deflated at
    :data:`PNG_LEVEL` (what any PNG reader reads; written here because Pillow's
    encoder always spends its time choosing row filters)."""
    a = np.asarray(img.convert("RGB"), dtype=np.uint8)
    h, w, _ = a.shape
    raw = np.zeros((h, 3 * w + 1), dtype=np.uint8)  # each row: filter byte 0, then RGB
    raw[:, 1:] = a.reshape(h, 3 * w)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data))
            + kind
            + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
        )

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)  # 8-bit truecolour
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw.tobytes(), PNG_LEVEL))
        + chunk(b"IEND", b"")
    )


def garment_images(
    pattern: Pattern,
    size: int = DEFAULT_SIZE,
    frame: str | tuple[float, float, float] = "fit",
    body: str | None = "mean_all",
    insides: bool = False,
) -> GarmentImages:
    """Front and back PNGs of ``pattern`` in one frame (see the module docstring)."""
    surf = replace(panel_surface(pattern), one_sided=not insides)
    fixed = _frame_of(pattern, surf, frame)
    return GarmentImages(
        front=png_bytes(render_view(pattern, "front", size, fixed, body, surf, insides)),
        back=png_bytes(render_view(pattern, "back", size, fixed, body, surf, insides)),
        frame=fixed,
    )


def draped_surface(result) -> Surface:
    """A settled drape (:class:`aipparel.drape.DrapeResult`) as one surface: its
    triangles, one group per panel in the panel's colour, drawn two-sided (the
    inside shows only through the garment's openings)."""
    mesh = result.mesh
    panel = np.asarray(mesh.panel_of_face, dtype=np.int64)
    palette = np.asarray([_hex_rgb(panel_colour(k)) for k in range(len(mesh.panels))], dtype=float)
    return mesh_surface(
        result.positions,
        mesh.faces,
        rgb=palette[panel].reshape(-1, 3),
        group=panel + 1,
        one_sided=False,
        names=tuple(mesh.panels),
    )


def draped_images(
    result,
    size: int = DEFAULT_SIZE,
    frame: str | tuple[float, float, float] = "fit",
    body: str | None = "mean_all",
) -> GarmentImages:
    """Front and back PNGs of a settled drape, with the renderer, cameras and
    framing of :func:`garment_images` (``frame="fit"``: the draped garment fills the
    square)."""
    surf = draped_surface(result)
    fixed = _frame_of(None, surf, frame)  # "fit" frames the surface alone
    pictures = []
    for view in VIEWS:
        m, light = camera(view)
        backdrop = None if body is None else _body_backdrop(body, view, AZIMUTH, ELEVATION)
        pictures.append(png_bytes(render([_project(surf, m, light)], fixed, size, backdrop)))
    return GarmentImages(front=pictures[0], back=pictures[1], frame=fixed)
