"""Settle a meshed garment on a body with Newton's VBD cloth solver, and say whether
the drape is sound.

**Engine.** Newton (``newton`` on PyPI, built on NVIDIA Warp), its vertex block
descent solver (:class:`newton.solvers.SolverVBD`), on Warp's CPU backend here and
on CUDA where there is a GPU. The garment is Newton cloth (``add_cloth_mesh``: a
membrane per triangle, and a bending term per inner edge where ``bend_ke`` > 0);
the body is a static triangle-mesh shape; seams are Newton springs. Nothing
here integrates or solves: this module schedules the engine and measures what it
returns.

**Schedule** (SI units inside, cm outside; ``dt`` = 1/300 s):

1. *Closing* (no gravity, ``close_steps``): every pair of stitched vertices is
   drawn together by a stiff spring whose rest length shrinks from the pair's
   distance to zero. A seam whose straight path would cross the body (its
   midpoint is inside the body or less than ``anchor_offset`` from it: a shoulder
   seam, a hood's neckline) is drawn instead to a fixed point ``anchor_offset``
   outside the body, the nearest one across the seam (over the shoulder, not
   through it to its front), so the cloth wraps around the body, not through it.
2. *Holding* (``hold_steps``, still no gravity): the seams finish closing. At its
   end the anchored pairs are handed over to direct springs of zero length.
   From the end of the ramp on, every ``reanchor_every`` steps, a pair still open
   whose ends are caught either side of a limb (its straight path runs through
   the body) is drawn round it through a fresh anchor again (``_SeamSchedule``).
3. *Settling* (gravity on, ``settle_min_steps`` to ``settle_max_steps``): until
   the garment is at rest (the 99th percentile vertex speed under
   ``rest_speed``) or the step budget or ``time_limit`` is spent.

**Parameters**, chosen by measurement on GarmentCode's pencil dress
(``docs/drape.md`` has the runs): contacts ten times stiffer than the seam springs
(``contact_ke`` 1e6 against ``seam_ke`` 1e5) keep the cloth out of the body while
the seams close; softer contacts (1e3 to 1e5) let the springs pull 1 to 28% of the
vertices inside it, after which the garment slides through the body under gravity.
Softer seams (1e3 to 1e4) leave gaps of 7 to 14 cm.

**Soundness** (:class:`DrapeReport`): the simulation stayed stable (no NaN, no
vertex thrown away, no edge stretched past ``explode_stretch``), the seams are
closed (largest gap at most ``max_seam_gap`` cm), the garment is out of the body
(at most ``max_inside`` of its vertices inside), it stays on the body (it did not
slide off: the median height of its held waistline, or of all its vertices where
nothing is held, dropped at most ``max_drop`` cm), and the cloth is not
overstretched (the 99th percentile of edge stretch at most ``max_stretch``; the
largest is reported too, a single sliver edge at a dart tip can reach 2 to 4).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from aipparel.drape.mesh import GarmentMesh

CM = 0.01  # cm -> m


@dataclass(frozen=True)
class DrapeSettings:
    """What the drape does; the defaults are the measured ones (module docstring)."""

    resolution: float = 3.0  # cm, mesh edge length
    max_vertices: int = 3000  # a finer mesh is coarsened to about this many (0: never)
    dt: float = 1.0 / 300.0  # s per step
    settle_dt: float = 0.0  # s per step under gravity (0: dt; 2 dt cut 600 steps to 415)
    iterations: int = 10  # VBD iterations per step (5 halves the time; seams close less)
    close_steps: int = 150
    hold_steps: int = 80
    settle_min_steps: int = 60
    settle_max_steps: int = 370
    rest_speed: float = 2.0  # cm/s, 99th percentile vertex speed at rest
    air_damping: float = 20.0  # 1/s: velocities shrink by exp(-air_damping * dt) each step
    density: float = 0.2  # kg/m^2, a light cotton
    stretch_ke: float = 1.0e5
    bend_ke: float = 0.0  # bending stiffness per inner edge (0: none; 1e-4 doubled the time)
    seam_ke: float = 1.0e5  # closing
    seam_hold_ke: float = 6.0e5  # from the hand-over on (3e5 left 1.0-1.1 cm gaps on tight fits)
    contact_ke: float = 1.0e6
    friction: float = 0.5
    particle_radius: float = 0.4  # cm
    contact_gap: float = 1.0  # cm, detection distance beyond the radius
    anchor_offset: float = 1.5  # cm outside the body for seams that cross it
    reanchor_every: int = 20  # steps between looks for pairs caught round a limb (0: never)
    reanchor_steps: int = 40  # such a pair is drawn to a new anchor over this, held as long again
    max_reanchors: int = 4  # times a pair may be drawn round again
    hold_waist: bool = True  # the waistline held at the waist's height (GarmentCode's attachment)
    waist_ke: float = 1.0e5  # N/m per waistline vertex, vertically
    time_limit: float = 300.0  # s of wall-clock for the simulation
    # soundness
    max_seam_gap: float = 1.0  # cm
    max_inside: float = 0.005  # share of vertices
    max_stretch: float = 1.5  # 99th percentile of edge length / rest length
    explode_stretch: float = 3.0  # more than 1% of the edges past this: unstable
    max_drop: float = 20.0  # cm: a garment (or its held waistline) dropping more slid off

    def __post_init__(self) -> None:
        for name in ("resolution", "dt", "density", "stretch_ke", "seam_ke", "contact_ke"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        for name in ("iterations", "close_steps", "settle_max_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)}")
        if not self.settle_dt >= 0:
            raise ValueError(f"settle_dt must be 0 (dt) or positive, got {self.settle_dt}")
        if not self.time_limit > 0:
            raise ValueError(f"time_limit must be positive, got {self.time_limit}")


@dataclass
class DrapeReport:
    """Whether the drape works, with the figures that say so (lengths in cm)."""

    sound: bool
    reasons: list[str]
    seam_gap_max: float
    seam_gap_mean: float
    inside_share: float
    stretch_max: float
    stretch_p99: float
    stretch_mean: float
    stable: bool
    settled: bool
    on_body: bool
    steps: int
    time_s: float
    speed_p99: float  # cm/s at the end: the 99th percentile vertex speed
    stopped: str  # "rest", "steps", "time limit", "unstable"
    vertices: int
    triangles: int
    seam_pairs: int
    resolution: float
    worst_stitches: list[dict] = field(default_factory=list)
    reanchored: int = 0  # times a seam pair caught round a limb was drawn round it again
    solver: str = "newton SolverVBD"

    def to_json(self) -> dict:
        return asdict(self)


@dataclass
class DrapeResult:
    """The settled garment: ``positions`` (V, 3) cm for ``mesh``'s vertices."""

    mesh: GarmentMesh
    positions: np.ndarray
    report: DrapeReport
    body_vertices: np.ndarray
    body_faces: np.ndarray


_KERNELS = None


def _kernels():
    """The Warp kernels of the body query (closest point, signed distance) and of
    the velocity damping, defined once Warp is imported."""
    global _KERNELS
    if _KERNELS is None:
        import warp as wp

        @wp.kernel
        def closest(
            mesh: wp.uint64,
            points: wp.array(dtype=wp.vec3),
            nearest: wp.array(dtype=wp.vec3),
            distance: wp.array(dtype=float),
            direction: wp.array(dtype=wp.vec3),
        ):
            i = wp.tid()
            q = wp.mesh_query_point_sign_winding_number(mesh, points[i], 100.0)
            if q.result:
                p = wp.mesh_eval_position(mesh, q.face, q.u, q.v)
                nearest[i] = p
                distance[i] = q.sign * wp.length(points[i] - p)
                direction[i] = wp.mesh_eval_face_normal(mesh, q.face)
            else:
                nearest[i] = points[i]
                distance[i] = 100.0
                direction[i] = wp.vec3(0.0, 1.0, 0.0)

        @wp.kernel
        def damp(velocity: wp.array(dtype=wp.vec3), factor: float):
            i = wp.tid()
            velocity[i] = velocity[i] * factor

        @wp.kernel
        def follow(
            q: wp.array(dtype=wp.vec3),
            vertex: wp.array(dtype=int),
            anchor: wp.array(dtype=int),
            height: wp.array(dtype=float),
        ):
            # an anchor under or over its vertex, at a fixed height: the spring
            # between them pulls the vertex up or down only
            i = wp.tid()
            p = q[vertex[i]]
            q[anchor[i]] = wp.vec3(p[0], height[i], p[2])

        _KERNELS = (closest, damp, follow)
    return _KERNELS


def _warp():
    import warp as wp

    wp.config.log_level = wp.LOG_ERROR  # no banner, no kernel-cache chatter
    wp.init()
    return wp


class BodyQuery:
    """Signed distances to a closed body mesh (metres; negative inside)."""

    def __init__(self, vertices_m: np.ndarray, faces: np.ndarray):
        wp = _warp()
        self._wp = wp
        self.mesh = wp.Mesh(
            points=wp.array(np.asarray(vertices_m, dtype=np.float32), dtype=wp.vec3),
            indices=wp.array(np.asarray(faces, dtype=np.int32).reshape(-1), dtype=int),
        )

    def query(self, points_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        wp = self._wp
        n = len(points_m)
        nearest = wp.zeros(n, dtype=wp.vec3)
        signed = wp.zeros(n, dtype=float)
        normal = wp.zeros(n, dtype=wp.vec3)
        wp.launch(
            _kernels()[0],
            dim=n,
            inputs=[self.mesh.id, wp.array(np.asarray(points_m, dtype=np.float32), dtype=wp.vec3)],
            outputs=[nearest, signed, normal],
        )
        return nearest.numpy(), signed.numpy(), normal.numpy()


def _crossing(body: BodyQuery, a, b, offset: float) -> np.ndarray:
    """Pairs whose straight seam would run through the body: a point of the segment
    ``a``-``b`` (m) inside it, or its midpoint closer than ``offset`` to it."""
    f = np.linspace(0.0, 1.0, 21)
    pts = a[:, None] * (1 - f[None, :, None]) + b[:, None] * f[None, :, None]
    _, signed, _ = body.query(pts.reshape(-1, 3))
    signed = signed.reshape(len(a), len(f))
    return (signed[:, 1:-1] < 0).any(axis=1) | (signed[:, len(f) // 2] < offset)


def _anchor_points(
    body: BodyQuery,
    a,
    b,
    stitch,
    offset: float,
    fallback,
    reach: float = 0.4,
    turn_cost: float = 0.01,
    directions: int = 16,
    own_distance: Callable[[np.ndarray], np.ndarray] | None = None,
    prefer: np.ndarray | None = None,
    prefer_cost: float = 0.05,
):
    """Anchors (m) for pairs whose seam crosses the body: for the pair of ends ``a``,
    ``b``, a point ``offset`` outside the body in the plane that bisects them, from
    which both ends are reached without passing through the body (over a shoulder
    rather than through it to its front, round the neck rather than into the face).

    Of the ``directions`` ways out of each pair's midpoint, a seam (the pairs of one
    ``stitch``, in order along it) takes the one that is shortest in all, at a cost
    of ``turn_cost`` m for each 1/``directions`` turn between neighbouring pairs: so
    a seam round an arm goes round it on one side, not half over and half under.
    ``own_distance`` maps (n, K, 3) points to their distance (m) from the body parts
    the pair's panels belong on; it is added to each way's length, so a torso seam
    that crosses an arm goes between the arm and the torso, not round the arm's
    outside. ``prefer`` (n, 3): a side each pair would rather take (zero for none);
    a way costs up to ``prefer_cost`` m more the further it turns from it. A pair
    with no way out within ``reach`` takes ``fallback`` (the nearest surface point,
    pushed out along its normal)."""
    n, k_dirs = len(a), directions
    mid, chord = 0.5 * (a + b), b - a
    length = np.linalg.norm(chord, axis=1)
    c = chord / np.maximum(length, 1e-12)[:, None]
    angles = np.linspace(0.0, 2 * np.pi, k_dirs, endpoint=False)
    dirs = np.zeros((n, k_dirs, 3))
    for st in np.unique(stitch):  # one frame per seam, so direction k means the same
        rows = np.flatnonzero(stitch == st)
        cs = c[rows] * np.where(c[rows] @ c[rows[0]] < 0, -1.0, 1.0)[:, None]
        axis = cs.sum(axis=0)
        axis = axis / np.linalg.norm(axis) if np.linalg.norm(axis) > 1e-9 else np.array([0, 0, 1.0])
        helper = np.array([0.0, 1.0, 0.0]) if abs(axis[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
        u = np.cross(axis, helper)
        u /= np.linalg.norm(u)
        w = np.cross(axis, u)
        world = np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * w  # (K, 3)
        proj = (
            world[None, :, :]
            - np.einsum("kj,rj->rk", world, c[rows])[:, :, None] * c[rows][:, None, :]
        )
        norm = np.linalg.norm(proj, axis=2, keepdims=True)
        dirs[rows] = np.where(norm > 1e-6, proj / np.maximum(norm, 1e-12), world[None])
    ts = np.arange(0.005, reach + 1e-9, 0.005)
    cand = mid[:, None, None, :] + dirs[:, :, None, :] * ts[None, None, :, None]  # n,K,T,3
    f = np.array([0.25, 0.5, 0.75])
    ends = np.stack([a, b], axis=1)  # n,2,3
    # points on the two legs end -> candidate, away from the ends (which may start inside)
    legs = (
        ends[:, None, None, :, None, :] * (1 - f)[None, None, None, None, :, None]
        + cand[:, :, :, None, None, :] * f[None, None, None, None, :, None]
    )  # n,K,T,2,F,3
    _, s_cand, _ = body.query(cand.reshape(-1, 3))
    _, s_legs, _ = body.query(legs.reshape(-1, 3))
    s_cand = s_cand.reshape(n, k_dirs, len(ts))
    s_legs = s_legs.reshape(n, k_dirs, len(ts), -1)
    out = s_cand >= offset
    clear = out & (s_legs >= 0).all(axis=3)
    big = len(ts)

    def first(mask):
        return np.where(mask.any(axis=2), mask.argmax(axis=2), big)

    t_clear, t_out = first(clear), first(out)
    step = ts[1] - ts[0] if len(ts) > 1 else 0.005
    # cost of each way out, in m: clear ones first, then merely outside ones
    cost = np.where(
        t_clear < big,
        t_clear * step,
        np.where(t_out < big, t_out * step + 2 * reach, 10 * reach),
    )
    t_pick = np.where(t_clear < big, t_clear, t_out)
    if own_distance is not None:
        ways = mid[:, None, :] + dirs * ts[np.minimum(t_pick, big - 1)][:, :, None]
        cost = cost + own_distance(ways)
    if prefer is not None:
        cost = cost + prefer_cost * 0.5 * (1.0 - np.einsum("nkj,nj->nk", dirs, prefer))
    choice = np.zeros(n, dtype=np.int64)
    ring = np.arange(k_dirs)
    turn = np.abs(ring[:, None] - ring[None, :])
    turn = np.minimum(turn, k_dirs - turn) * turn_cost  # K,K
    for st in np.unique(stitch):
        rows = np.flatnonzero(stitch == st)
        total = cost[rows[0]].copy()
        back = np.zeros((len(rows), k_dirs), dtype=np.int64)
        for r in range(1, len(rows)):
            options = total[:, None] + turn  # from k (rows) to k' (cols)
            back[r] = options.argmin(axis=0)
            total = options.min(axis=0) + cost[rows[r]]
        k = int(total.argmin())
        for r in range(len(rows) - 1, -1, -1):
            choice[rows[r]] = k
            k = int(back[r, k])
    idx = np.arange(n)
    tt = t_pick[idx, choice]
    found = (tt < big) & (length > 1e-6)
    exits = mid + dirs[idx, choice] * ts[np.minimum(tt, big - 1)][:, None]
    return np.where(found[:, None], exits, fallback)


#: the body parts the cloth of a panel belongs on, by the panel's label (GarmentCode's
#: panel labels and body segmentation: torso panels on the torso, sleeves on the arms)
PARTS_OF_LABEL = {
    "body": ("body",),
    "arm": ("left_arm", "right_arm"),
    "leg": ("left_leg", "right_leg"),
}


def _own_part_distance(mesh: GarmentMesh, pairs, body_m, body_faces, body_parts, part_names):
    """For the seam ``pairs``: a function from (n, K, 3) points (m), and optionally
    the indices of the n pairs they belong to (all of them in order by default), to
    their distance from the body surface of the parts the pair's two panels belong
    on (the nearer of the two); 0 where a panel has no label the body knows. None
    without a segmented body or panel labels."""
    if body_parts is None or not any(mesh.labels):
        return None
    faces = np.asarray(body_faces, dtype=np.int64)
    parts = {}
    for label, names in PARTS_OF_LABEL.items():
        codes = [part_names.index(n) for n in names if n in part_names]
        on = np.isin(np.asarray(body_parts), codes)[faces].all(axis=1)  # faces of those parts
        if on.any():
            parts[label] = BodyQuery(body_m, faces[on])  # open: only its distances are used
    if not parts:
        return None
    panel_label = [mesh.labels[k] for k in mesh.panel_of_vertex]
    ends = [[panel_label[i] for i in pair] for pair in pairs]

    def distance(points: np.ndarray, which: np.ndarray | None = None) -> np.ndarray:
        # ``which``: the indices into ``pairs`` of the rows of ``points`` (all by default)
        n, k = points.shape[:2]
        own = ends if which is None else [ends[int(i)] for i in which]
        out = np.full((n, k), np.inf)
        for label, part in parts.items():
            rows = [r for r in range(n) if label in own[r]]
            if rows:
                nearest, _, _ = part.query(points[rows].reshape(-1, 3))
                d = np.linalg.norm(nearest - points[rows].reshape(-1, 3), axis=1)
                out[rows] = np.minimum(out[rows], d.reshape(len(rows), k))
        return np.where(np.isfinite(out), out, 0.0)

    return distance


def _tube_sides(mesh: GarmentMesh, crossing: np.ndarray, v0: np.ndarray) -> np.ndarray:
    """For the crossing pairs of a sleeve or a trouser leg (two panels labelled
    ``arm`` or ``leg`` sewn by two or more seams into a tube round a limb): the side
    each seam belongs on, away from the nearest of the tube's other seams (the top
    seam over the arm, the underarm seam under it), perpendicular to the pair's
    chord; zero for other pairs."""
    pairs = mesh.pairs
    out = np.zeros((len(pairs), 3))
    if not mesh.labels:
        return out
    panel = mesh.panel_of_vertex
    key = [tuple(sorted((int(panel[i]), int(panel[j])))) for i, j in pairs]
    seams: dict[tuple, set] = {}
    for k, st in enumerate(mesh.stitch_of_pair):
        seams.setdefault(key[k], set()).add(int(st))
    mids = 0.5 * (v0[pairs[:, 0]] + v0[pairs[:, 1]])
    for k in np.flatnonzero(crossing):
        pa, pb = key[k]
        if pa == pb or {mesh.labels[pa], mesh.labels[pb]} - {"arm", "leg"}:
            continue
        others = [st for st in seams[key[k]] if st != mesh.stitch_of_pair[k]]
        if not others:
            continue
        rows = np.flatnonzero(np.isin(mesh.stitch_of_pair, others))
        rows = rows[[key[r] == key[k] for r in rows]]
        nearest = mids[rows][np.argmin(np.linalg.norm(mids[rows] - mids[k], axis=1))]
        away = mids[k] - nearest  # from the nearest point of the tube's other seams
        chord = v0[pairs[k, 1]] - v0[pairs[k, 0]]
        c = chord / max(np.linalg.norm(chord), 1e-12)
        away -= (away @ c) * c
        norm = np.linalg.norm(away)
        if norm > 1e-6:
            out[k] = away / norm
    return out


def _girth_below(body_vertices_cm, body_faces, top: float, depth: float = 40.0) -> float:
    """The body's largest girth (cm, the convex hull of its horizontal cross-section,
    arms left out) from height ``top`` down to ``depth`` below it: the hips under a
    waist. A waistline longer than this passes over them."""
    import trimesh
    from scipy.spatial import ConvexHull

    mesh = trimesh.Trimesh(np.asarray(body_vertices_cm), np.asarray(body_faces), process=False)
    centre = float(np.asarray(body_vertices_cm, dtype=float)[:, 0].mean())
    best = 0.0
    for y in top - np.arange(0.0, depth + 1e-9, 2.0):
        sec = mesh.section(plane_origin=(0.0, y, 0.0), plane_normal=(0.0, 1.0, 0.0))
        if sec is None:
            continue
        loops = [loop for loop in sec.discrete if abs(loop[:, 0].mean() - centre) < 25.0]
        if loops:
            points = np.vstack(loops)[:, [0, 2]]
            if len(points) >= 3:
                best = max(best, float(ConvexHull(points).area))  # in 2D: the perimeter
    return best


def _stretch(edges: np.ndarray, rest_length: np.ndarray, q_cm: np.ndarray) -> np.ndarray:
    """Edge length over rest length, per mesh edge."""
    length = np.linalg.norm(q_cm[edges[:, 0]] - q_cm[edges[:, 1]], axis=1)
    return length / rest_length


#: where unused anchor particles wait (m): far from the body, so that the collision
#: pipeline finds no contacts for them
PARKED = np.array([0.0, 100.0, 0.0])


def _move_particles(states, index: np.ndarray, points: np.ndarray) -> None:
    """Put the (fixed) particles ``index`` at ``points`` (m) in every state."""
    for state in states:
        q = state.particle_q.numpy()
        q[index] = points
        state.particle_q.assign(q)


class _SeamSchedule:
    """How each seam pair pulls, step by step: straight (its direct spring) or round
    the body through its anchor (its two anchor springs), and the springs' rest
    lengths, which shrink to zero over a ramp.

    Spring layout: pair ``k``'s anchor springs are ``2k`` and ``2k + 1``, its direct
    spring ``2n + k`` (``n`` pairs); any springs after those (the waist's) are left
    as built. At the start the ``crossing`` pairs pull through their anchors until
    ``hand_over``, and every seam spring's rest length shrinks from its built length
    to zero over the first ``close_steps``.
    """

    def __init__(self, crossing, rest0, stiffness, close_steps: int, hand_over: int):
        self.n = n = len(crossing)
        self.stiffness = np.asarray(stiffness, dtype=np.float64).copy()
        self.ramp_from = np.asarray(rest0, dtype=np.float64).copy()
        self.t0 = np.zeros(len(self.ramp_from))
        self.t1 = np.full(len(self.ramp_from), float(close_steps))
        self.t1[3 * n :] = 0.0  # the waist springs: no ramp
        self.anchored = np.asarray(crossing, dtype=bool).copy()
        self.until = np.where(self.anchored, hand_over, -1)
        self.times = np.zeros(n, dtype=np.int64)  # re-anchorings per pair
        self.changed = False

    def free(self) -> np.ndarray:
        return ~self.anchored

    def held_after(self, step: int) -> np.ndarray:
        return self.anchored & (self.until > step)

    def ramping(self, step: int) -> bool:
        return bool((self.t1 >= step).any())

    def rest_lengths(self, step: int) -> np.ndarray:
        span = np.maximum(self.t1 - self.t0, 1.0)
        share = np.clip((self.t1 - step) / span, 0.0, 1.0)
        return (self.ramp_from * share).astype(np.float32)

    def stiffness_array(self) -> np.ndarray:
        self.changed = False
        return self.stiffness.astype(np.float32)

    def stiffen(self, ke: float) -> None:
        """Every pair that pulls straight now pulls with ``ke``."""
        free = np.flatnonzero(~self.anchored)
        self.stiffness[2 * self.n + free] = ke
        self.changed = True

    def release(self, step: int, ke: float) -> np.ndarray:
        """Anchored pairs whose time is up pull straight, with ``ke``; returns them."""
        due = np.flatnonzero(self.anchored & (self.until <= step))
        if len(due):
            self.anchored[due] = False
            self.stiffness[2 * due] = self.stiffness[2 * due + 1] = 0.0
            self.stiffness[2 * self.n + due] = ke
            self.changed = True
        return due

    def anchor(self, mask, reach, step: int, steps: int, ke: float) -> None:
        """The pairs ``mask`` pull through their anchors (``reach`` (m, 2) the
        distances of their two ends from it) with ``ke``, the rest lengths
        shrinking over ``steps`` and held for as long again."""
        k = np.flatnonzero(mask)
        self.anchored[k] = True
        self.until[k] = step + 2 * steps
        self.times[k] += 1
        for end in (0, 1):
            spring = 2 * k + end
            self.stiffness[spring] = ke
            self.ramp_from[spring] = reach[:, end]
            self.t0[spring], self.t1[spring] = step, step + steps
        self.stiffness[2 * self.n + k] = 0.0
        self.ramp_from[2 * self.n + k] = 0.0
        self.changed = True


def simulate(
    mesh: GarmentMesh,
    body_vertices_cm: np.ndarray,
    body_faces: np.ndarray,
    settings: DrapeSettings = DrapeSettings(),
    progress: Callable[[str, int, int], None] | None = None,
    device: str | None = None,
    body_parts: np.ndarray | None = None,
    part_names: tuple[str, ...] = (),
) -> DrapeResult:
    """Settle ``mesh`` on the body (vertices in cm) and report on it.

    ``body_parts`` (V,) and ``part_names``: the body's segmentation (each vertex's
    index into ``part_names``), where it has one: seams that cross the body then
    go round it on the side of the parts their panels belong on (``PARTS_OF_LABEL``).

    ``progress(phase, step, total)`` is called every 25 steps. ``device``: a Warp
    device ("cpu", "cuda:0"); the default is Warp's (a GPU where there is one).
    """
    wp = _warp()
    import newton

    s = settings
    t_start = time.perf_counter()
    v0 = np.asarray(mesh.vertices, dtype=float) * CM
    body_m = np.asarray(body_vertices_cm, dtype=np.float32) * CM
    faces = np.asarray(mesh.faces, dtype=np.int64)
    pairs = np.asarray(mesh.pairs, dtype=np.int64)
    n_v, n_p = len(v0), len(pairs)

    # seams whose straight path would cross the body go around it, via an anchor:
    # every pair has an anchor particle (fixed, not simulated) and two springs to
    # it, used by the pairs that cross the body now and by those found later with
    # the body between their ends (see ``_SeamSchedule``)
    body = BodyQuery(body_m, body_faces)
    offset = s.anchor_offset * CM
    own = (
        _own_part_distance(mesh, pairs, body_m, body_faces, body_parts, part_names) if n_p else None
    )

    def anchors_for(mask: np.ndarray, pos: np.ndarray) -> np.ndarray:
        """Anchors (m) for the pairs ``mask`` of the vertices at ``pos`` (m)."""
        a, b = pos[pairs[mask, 0]], pos[pairs[mask, 1]]
        nearest, _, normal = body.query(0.5 * (a + b))
        rows = np.flatnonzero(mask)
        return _anchor_points(
            body,
            a,
            b,
            mesh.stitch_of_pair[mask],
            offset,
            nearest + normal * offset,
            own_distance=None if own is None else (lambda p: own(p, rows)),
            prefer=_tube_sides(mesh, mask, pos)[mask],
        )

    if n_p:
        a, b = v0[pairs[:, 0]], v0[pairs[:, 1]]
        crossing = _crossing(body, a, b, offset)
        anchors = np.tile(PARKED, (n_p, 1))
        if crossing.any():
            anchors[crossing] = anchors_for(crossing, v0)
    else:
        crossing = np.zeros(0, dtype=bool)
        anchors = np.zeros((0, 3))

    b = newton.ModelBuilder(up_axis=newton.Axis.Y, gravity=(0.0, -9.81, 0.0))
    b.add_cloth_mesh(
        pos=wp.vec3(0.0, 0.0, 0.0),
        rot=wp.quat_identity(),
        scale=1.0,
        vel=wp.vec3(0.0, 0.0, 0.0),
        vertices=[wp.vec3(*p) for p in v0],
        indices=faces.reshape(-1).tolist(),
        density=s.density,
        tri_ke=s.stretch_ke,
        tri_ka=s.stretch_ke,
        tri_kd=1.0e-5,
        edge_ke=s.bend_ke,
        edge_kd=0.0,
        particle_radius=s.particle_radius * CM,
    )
    waist = np.asarray(mesh.waistline, dtype=np.int64) if s.hold_waist else np.zeros(0, int)
    # fixed anchor particles (mass 0): one per seam pair, then one per waist vertex
    for k in range(n_p):
        b.add_particle(wp.vec3(*anchors[k]), wp.vec3(0.0, 0.0, 0.0), 0.0, radius=0.001)
    for i in waist:
        b.add_particle(wp.vec3(*v0[i]), wp.vec3(0.0, 0.0, 0.0), 0.0, radius=0.001)
    waist_anchor = n_v + n_p + np.arange(len(waist))
    # springs: [anchor springs (2 per pair: 2k, 2k + 1)] + [direct springs (1 per
    # pair)] + [waist springs (1 per waist vertex)]; a pair pulls through one or the other
    for k in range(n_p):
        for end in pairs[k]:
            b.add_spring(int(end), n_v + k, s.seam_ke if crossing[k] else 0.0, 0.0, control=0.0)
    for k, (i, j) in enumerate(pairs):
        b.add_spring(int(i), int(j), 0.0 if crossing[k] else s.seam_ke, 0.0, control=0.0)
    for i, a_idx in zip(waist, waist_anchor, strict=True):
        b.add_spring(int(i), int(a_idx), s.waist_ke, 0.0, control=0.0)
    shape_cfg = newton.ModelBuilder.ShapeConfig(ke=s.contact_ke, kd=0.0, mu=s.friction)
    b.add_shape_mesh(
        body=-1,
        mesh=newton.Mesh(body_m, np.asarray(body_faces, dtype=np.int32).reshape(-1)),
        cfg=shape_cfg,
    )
    b.color(include_bending=s.bend_ke > 0)  # without bending, edges need not colour apart
    model = b.finalize(device=device)
    if model.particle_count > n_v:  # anchors are not simulated
        flags = model.particle_flags.numpy()
        flags[n_v:] &= ~int(newton.ParticleFlags.ACTIVE)
        model.particle_flags.assign(flags)
    model.soft_contact_ke = s.contact_ke
    model.soft_contact_kd = 0.0
    model.soft_contact_mu = s.friction
    springs = model.spring_count > 0  # a pattern without stitches has none
    seams = (
        _SeamSchedule(
            crossing,
            model.spring_rest_length.numpy(),
            model.spring_stiffness.numpy(),
            s.close_steps,
            s.close_steps + s.hold_steps,
        )
        if springs
        else None
    )
    gravity = model.gravity.numpy().copy()
    model.gravity.assign(np.zeros_like(gravity))

    solver = newton.solvers.SolverVBD(model, iterations=s.iterations)
    pipeline = newton.CollisionPipeline(model, soft_contact_gap=s.contact_gap * CM)
    contacts = pipeline.contacts()
    state_0, state_1, control = model.state(), model.state(), model.control()

    edges = mesh.edges()
    rest_len = np.linalg.norm(v0[edges[:, 0]] - v0[edges[:, 1]], axis=1) / CM
    rest_len = np.maximum(rest_len, 1e-6)
    damp_kernel, follow_kernel = _kernels()[1:]
    if len(waist):
        follow_args = [
            wp.array(waist.astype(np.int32), dtype=int, device=model.device),
            wp.array(waist_anchor.astype(np.int32), dtype=int, device=model.device),
            # all at the waistline's top, where the pattern puts the waist (as
            # GarmentCode holds it at the body's waist level)
            wp.array(np.full(len(waist), v0[waist, 1].max(), np.float32), device=model.device),
        ]
    settle_dt = s.settle_dt or s.dt
    closing = s.close_steps + s.hold_steps
    total = closing + s.settle_max_steps
    stopped, stable, settled = "steps", True, False
    q_prev = v0
    step = 0
    speed_p99 = 0.0
    reanchored = 0  # times a pair was drawn round the body again during the drape
    seams_pending = False  # pairs still drawn through an anchor after the closing
    for step in range(1, total + 1):
        if seams is not None and seams.ramping(step) and step % 5 == 0:
            model.spring_rest_length.assign(seams.rest_lengths(step))
        if seams is not None:
            if step == closing:  # the seams stiffened for the rest of the drape
                seams.stiffen(s.seam_hold_ke)
            done = seams.release(step, s.seam_hold_ke if step >= closing else s.seam_ke)
            if len(done):
                _move_particles((state_0, state_1), n_v + done, np.tile(PARKED, (len(done), 1)))
            if seams.changed:
                model.spring_stiffness.assign(seams.stiffness_array())
        if step == closing + 1:
            model.gravity.assign(gravity)
        if len(waist):
            wp.launch(follow_kernel, dim=len(waist), inputs=[state_0.particle_q, *follow_args])
        pipeline.collide(state_0, contacts)
        state_0.clear_forces()
        dt = s.dt if step <= closing else settle_dt
        solver.step(state_0, state_1, control, contacts, dt)
        state_0, state_1 = state_1, state_0
        if s.air_damping > 0:
            damping = float(np.exp(-s.air_damping * dt))
            wp.launch(damp_kernel, dim=model.particle_count, inputs=[state_0.particle_qd, damping])
        if step % 10 == 0 or step == total:
            q = state_0.particle_q.numpy()[:n_v].astype(float)
            if not np.isfinite(q).all() or np.abs(q).max() > 10.0:
                stable, stopped = False, "unstable"
                break
            torn = _stretch(edges, rest_len, q / CM) > s.explode_stretch
            if torn.mean() > 0.01:
                stable, stopped = False, "unstable"
                break
            speed_p99 = float(
                np.percentile(np.linalg.norm(q - q_prev, axis=1) / (10 * dt) / CM, 99)
            )
            if step > closing + s.settle_min_steps and not seams_pending:
                if speed_p99 < s.rest_speed:
                    settled, stopped = True, "rest"
                    break
            if (
                seams is not None
                and s.reanchor_every
                and step >= s.close_steps
                and step % s.reanchor_every == 0
                and step + 2 * s.reanchor_steps <= total
            ):
                # pairs held apart by the body (their ends caught either side of a limb)
                # are drawn round it through an anchor again, as at the start
                gap = np.linalg.norm(q[pairs[:, 0]] - q[pairs[:, 1]], axis=1) / CM
                caught = seams.free() & (gap > s.max_seam_gap) & (seams.times < s.max_reanchors)
                if caught.any():
                    caught[caught] = _crossing(body, q[pairs[caught, 0]], q[pairs[caught, 1]], 0.0)
                if caught.any():
                    points = anchors_for(caught, q)
                    idx = n_v + np.flatnonzero(caught)
                    _move_particles((state_0, state_1), idx, points)
                    reach = np.linalg.norm(q[pairs[caught]] - points[:, None, :], axis=2)
                    seams.anchor(
                        caught,
                        reach,
                        step,
                        s.reanchor_steps,
                        s.seam_hold_ke if step >= closing else s.seam_ke,
                    )
                    reanchored += int(caught.sum())
            seams_pending = seams is not None and seams.held_after(closing).any()
            q_prev = q
        if progress is not None and step % 25 == 0:
            phase = "closing seams" if step <= closing else "settling"
            progress(phase, step, total)
        if time.perf_counter() - t_start > s.time_limit:
            stopped = "time limit"
            break

    q = state_0.particle_q.numpy()[:n_v].astype(float)
    hip_girth = 0.0  # a waistline held at the waist must not be looser than the hips
    if len(waist):
        hip_girth = _girth_below(body_vertices_cm, body_faces, float(v0[waist, 1].max() / CM))
    run = (stable, settled, stopped, step, time.perf_counter() - t_start, speed_p99)
    return DrapeResult(
        mesh=mesh,
        positions=q / CM,
        report=_report(mesh, q, body, edges, rest_len, s, run, hip_girth, reanchored),
        body_vertices=np.asarray(body_vertices_cm, dtype=float),
        body_faces=np.asarray(body_faces, dtype=np.int64),
    )


def _report(mesh, q_m, body, edges, rest_len, s, run, hip_girth, reanchored=0):
    """The report on the settled positions ``q_m`` (m); ``run``: (stable, settled,
    stopped, steps, elapsed s, 99th percentile speed cm/s) of the simulation."""
    stable, settled, stopped, steps, elapsed, speed = run
    finite = np.isfinite(q_m).all()
    stable = stable and finite
    q_cm = q_m / CM if finite else np.nan_to_num(q_m / CM)
    pairs = mesh.pairs
    gaps = (
        np.linalg.norm(q_cm[pairs[:, 0]] - q_cm[pairs[:, 1]], axis=1) if len(pairs) else np.zeros(0)
    )
    if finite:
        _, signed, _ = body.query(q_m)
        inside = float((signed < 0).mean())
    else:
        inside = 1.0
    stretch = _stretch(edges, rest_len, q_cm)
    # how far the garment came down: its held waistline where it has one (a wide
    # skirt placed flat hangs lower than it was placed without sliding), else its
    # median vertex
    held = mesh.waistline if s.hold_waist and len(mesh.waistline) else slice(None)
    drop = float(np.median(mesh.vertices[held, 1]) - np.median(q_cm[held, 1])) if finite else np.inf
    on_body = bool(drop <= s.max_drop)
    loose = None  # (waistline, hips) where a held waistline is looser than the hips
    if hip_girth and mesh.waist_length > hip_girth + 2 * np.pi * s.particle_radius:
        loose, on_body = (mesh.waist_length, hip_girth), False
    worst = []
    if len(gaps):
        per = {}
        for g, st in zip(gaps, mesh.stitch_of_pair, strict=True):
            per[int(st)] = max(per.get(int(st), 0.0), float(g))
        for st, g in sorted(per.items(), key=lambda kv: -kv[1])[:5]:
            worst.append({"stitch": st, "gap_cm": round(g, 3)})
    reasons = []
    if not stable:
        reasons.append("the simulation became unstable (NaN, a vertex thrown away, or torn cloth)")
    if stopped == "time limit":
        reasons.append(f"stopped by the {s.time_limit:g} s time limit after {steps} steps")
    gap_max = float(gaps.max()) if len(gaps) else 0.0
    if gap_max > s.max_seam_gap:
        st = worst[0]["stitch"] if worst else -1
        why = ""
        if finite:  # both ends of the widest gap on the body: the cloth there is too small
            ends = q_m[pairs[int(np.argmax(gaps))]]
            _, touch, _ = body.query(ends)
            if (touch < (s.particle_radius + s.contact_gap) * CM).all():
                why = (
                    ": both sides of it rest on the body, which is in the way"
                    " (too tight a fit there, or the cloth caught on it)"
                )
        reasons.append(
            f"seams open: largest gap {gap_max:.2f} cm (stitch {st}) > {s.max_seam_gap:g} cm{why}"
        )
    if inside > s.max_inside:
        reasons.append(
            f"{inside * 100:.2f}% of the garment is inside the body > {s.max_inside * 100:g}%"
        )
    if loose is not None:
        reasons.append(
            f"the waistline ({loose[0]:.0f} cm) is looser than the body below it"
            f" ({loose[1]:.0f} cm at its widest): held at the waist here, it would slide off"
        )
    elif not on_body:
        reasons.append(
            f"the garment slid off the body (it dropped {drop:.0f} cm > {s.max_drop:g} cm)"
        )
    smax = float(stretch.max()) if len(stretch) else 1.0
    p99 = float(np.percentile(stretch, 99)) if len(stretch) else 1.0
    if p99 > s.max_stretch:
        reasons.append(
            f"cloth overstretched: 1% of the edges at {p99:.2f} times their length or more"
            f" > {s.max_stretch:g}"
        )
    return DrapeReport(
        sound=not reasons,
        reasons=reasons,
        seam_gap_max=round(gap_max, 4),
        seam_gap_mean=round(float(gaps.mean()) if len(gaps) else 0.0, 4),
        inside_share=round(inside, 5),
        stretch_max=round(smax, 4),
        stretch_p99=round(p99, 4),
        stretch_mean=round(float(stretch.mean()) if len(stretch) else 1.0, 4),
        stable=bool(stable),
        settled=bool(settled),
        on_body=on_body,
        steps=int(steps),
        time_s=round(elapsed, 2),
        speed_p99=round(float(speed), 3),
        stopped=stopped,
        vertices=len(mesh.vertices),
        triangles=len(mesh.faces),
        seam_pairs=len(pairs),
        resolution=mesh.resolution,
        worst_stitches=worst,
        reanchored=int(reanchored),
    )


__all__ = ["BodyQuery", "DrapeReport", "DrapeResult", "DrapeSettings", "simulate"]
