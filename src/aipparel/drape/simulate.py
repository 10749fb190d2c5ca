"""Settle a meshed garment on a body with Newton's VBD cloth solver, and say whether
the drape is sound.

**Engine.** Newton (``newton`` on PyPI, built on NVIDIA Warp), its vertex block
descent solver (:class:`newton.solvers.SolverVBD`), on Warp's CPU backend here and
on CUDA where there is a GPU. The garment is Newton cloth (``add_cloth_mesh``: a
membrane per triangle and a bending term per inner edge); the body is a static
triangle-mesh shape; seams are Newton springs. Nothing here integrates or solves:
this module schedules the engine and measures what it returns.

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
slide off: its median vertex height dropped at most ``max_drop`` cm), and the cloth is not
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
    iterations: int = 10  # VBD iterations per step (5 halves the time; seams close less)
    close_steps: int = 150
    hold_steps: int = 80
    settle_min_steps: int = 60
    settle_max_steps: int = 370
    rest_speed: float = 2.0  # cm/s, 99th percentile vertex speed at rest
    air_damping: float = 20.0  # 1/s: velocities shrink by exp(-air_damping * dt) each step
    density: float = 0.2  # kg/m^2, a light cotton
    stretch_ke: float = 1.0e5
    bend_ke: float = 1.0e-4
    seam_ke: float = 1.0e5  # closing
    seam_hold_ke: float = 3.0e5  # from the hand-over on
    contact_ke: float = 1.0e6
    friction: float = 0.5
    particle_radius: float = 0.4  # cm
    contact_gap: float = 1.0  # cm, detection distance beyond the radius
    anchor_offset: float = 1.5  # cm outside the body for seams that cross it
    time_limit: float = 300.0  # s of wall-clock for the simulation
    # soundness
    max_seam_gap: float = 1.0  # cm
    max_inside: float = 0.005  # share of vertices
    max_stretch: float = 1.5  # 99th percentile of edge length / rest length
    explode_stretch: float = 3.0  # more than 1% of the edges past this: unstable
    max_drop: float = 20.0  # cm: a garment whose median height drops more slid off

    def __post_init__(self) -> None:
        for name in ("resolution", "dt", "density", "stretch_ke", "seam_ke", "contact_ke"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        for name in ("iterations", "close_steps", "settle_max_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)}")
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

        _KERNELS = (closest, damp)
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


def _exit_points(body: BodyQuery, start, chord, offset: float, fallback, reach: float = 0.4):
    """For each seam midpoint ``start`` (m) inside or near the body, the nearest point
    at least ``offset`` outside it along a direction across the seam's ``chord``
    (16 directions in the plane perpendicular to it): over a shoulder rather than
    through it to its front, round the neck rather than into the face. A chord of
    zero length, or no way out within ``reach``, takes ``fallback`` (the nearest
    surface point, pushed out along its normal)."""
    n = len(start)
    c = chord / np.maximum(np.linalg.norm(chord, axis=1, keepdims=True), 1e-12)
    helper = np.where(np.abs(c[:, 1:2]) < 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    u = np.cross(c, helper)
    u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12)  # 0 for a zero chord
    w = np.cross(c, u)
    angles = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
    dirs = np.cos(angles)[None, :, None] * u[:, None] + np.sin(angles)[None, :, None] * w[:, None]
    ts = np.arange(0.005, reach + 1e-9, 0.005)
    pts = start[:, None, None, :] + dirs[:, :, None, :] * ts[None, None, :, None]
    _, signed, _ = body.query(pts.reshape(-1, 3))
    out = signed.reshape(n, len(angles), len(ts)) >= offset
    first = np.where(out.any(axis=2), out.argmax(axis=2), len(ts))  # first step outside
    best = first.min(axis=1)
    which = first.argmin(axis=1)
    found = best < len(ts)
    ok = found & (np.linalg.norm(chord, axis=1) > 1e-6)
    rows = np.arange(n)
    exits = start + dirs[rows, which] * ts[np.minimum(best, len(ts) - 1)][:, None]
    return np.where(ok[:, None], exits, fallback)


def _stretch(edges: np.ndarray, rest_length: np.ndarray, q_cm: np.ndarray) -> np.ndarray:
    """Edge length over rest length, per mesh edge."""
    length = np.linalg.norm(q_cm[edges[:, 0]] - q_cm[edges[:, 1]], axis=1)
    return length / rest_length


def simulate(
    mesh: GarmentMesh,
    body_vertices_cm: np.ndarray,
    body_faces: np.ndarray,
    settings: DrapeSettings = DrapeSettings(),
    progress: Callable[[str, int, int], None] | None = None,
    device: str | None = None,
) -> DrapeResult:
    """Settle ``mesh`` on the body (vertices in cm) and report on it.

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

    # seams whose straight path would cross the body go around it, via an anchor
    body = BodyQuery(body_m, body_faces)
    offset = s.anchor_offset * CM
    if n_p:
        mid = 0.5 * (v0[pairs[:, 0]] + v0[pairs[:, 1]])
        nearest, signed, normal = body.query(mid)
        crossing = signed < offset
        anchors = mid.copy()
        if crossing.any():
            chord = v0[pairs[crossing, 1]] - v0[pairs[crossing, 0]]
            fallback = nearest[crossing] + normal[crossing] * offset
            anchors[crossing] = _exit_points(body, mid[crossing], chord, offset, fallback)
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
    crossing_idx = np.flatnonzero(crossing)
    for k in crossing_idx:  # fixed anchor particles: mass 0
        b.add_particle(wp.vec3(*anchors[k]), wp.vec3(0.0, 0.0, 0.0), 0.0, radius=0.001)
    # springs: [anchor springs (2 per crossing pair)] + [direct springs (1 per pair)]
    for a_idx, k in enumerate(crossing_idx):
        for end in pairs[k]:
            b.add_spring(int(end), n_v + a_idx, s.seam_ke, 0.0, control=0.0)
    for k, (i, j) in enumerate(pairs):
        b.add_spring(int(i), int(j), 0.0 if crossing[k] else s.seam_ke, 0.0, control=0.0)
    shape_cfg = newton.ModelBuilder.ShapeConfig(ke=s.contact_ke, kd=0.0, mu=s.friction)
    b.add_shape_mesh(
        body=-1,
        mesh=newton.Mesh(body_m, np.asarray(body_faces, dtype=np.int32).reshape(-1)),
        cfg=shape_cfg,
    )
    b.color(include_bending=True)
    model = b.finalize(device=device)
    if len(crossing_idx):  # anchors stay where they are: not simulated
        flags = model.particle_flags.numpy()
        flags[n_v:] &= ~int(newton.ParticleFlags.ACTIVE)
        model.particle_flags.assign(flags)
    model.soft_contact_ke = s.contact_ke
    model.soft_contact_kd = 0.0
    model.soft_contact_mu = s.friction
    n_anchor_springs = 2 * len(crossing_idx)
    springs = model.spring_count > 0  # a pattern without stitches has none
    rest0 = model.spring_rest_length.numpy().copy() if springs else None
    stiffness = model.spring_stiffness.numpy().copy() if springs else None
    gravity = model.gravity.numpy().copy()
    model.gravity.assign(np.zeros_like(gravity))

    solver = newton.solvers.SolverVBD(model, iterations=s.iterations)
    pipeline = newton.CollisionPipeline(model, soft_contact_gap=s.contact_gap * CM)
    contacts = pipeline.contacts()
    state_0, state_1, control = model.state(), model.state(), model.control()

    edges = mesh.edges()
    rest_len = np.linalg.norm(v0[edges[:, 0]] - v0[edges[:, 1]], axis=1) / CM
    rest_len = np.maximum(rest_len, 1e-6)
    damp_kernel = _kernels()[1]
    damping = float(np.exp(-s.air_damping * s.dt))
    closing = s.close_steps + s.hold_steps
    total = closing + s.settle_max_steps
    stopped, stable, settled = "steps", True, False
    q_prev = v0
    step = 0
    speed_p99 = 0.0
    for step in range(1, total + 1):
        if springs and step <= s.close_steps and (step % 5 == 0 or step == s.close_steps):
            model.spring_rest_length.assign((rest0 * (1 - step / s.close_steps)).astype(np.float32))
        if springs and step == closing:  # anchored pairs to direct springs; seams stiffened
            k = stiffness.copy()
            k[:n_anchor_springs] = 0.0
            k[n_anchor_springs:] = s.seam_hold_ke
            model.spring_stiffness.assign(k.astype(np.float32))
        if step == closing + 1:
            model.gravity.assign(gravity)
        pipeline.collide(state_0, contacts)
        state_0.clear_forces()
        solver.step(state_0, state_1, control, contacts, s.dt)
        state_0, state_1 = state_1, state_0
        if damping < 1.0:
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
                np.percentile(np.linalg.norm(q - q_prev, axis=1) / (10 * s.dt) / CM, 99)
            )
            if step > closing + s.settle_min_steps:
                if speed_p99 < s.rest_speed:
                    settled, stopped = True, "rest"
                    break
            q_prev = q
        if progress is not None and step % 25 == 0:
            phase = "closing seams" if step <= closing else "settling"
            progress(phase, step, total)
        if time.perf_counter() - t_start > s.time_limit:
            stopped = "time limit"
            break

    q = state_0.particle_q.numpy()[:n_v].astype(float)
    elapsed = time.perf_counter() - t_start
    return DrapeResult(
        mesh=mesh,
        positions=q / CM,
        report=_report(
            mesh, q, body, edges, rest_len, s, stable, settled, stopped, step, elapsed, speed_p99
        ),
        body_vertices=np.asarray(body_vertices_cm, dtype=float),
        body_faces=np.asarray(body_faces, dtype=np.int64),
    )


def _report(mesh, q_m, body, edges, rest_len, s, stable, settled, stopped, steps, elapsed, speed):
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
    drop = float(np.median(mesh.vertices[:, 1]) - np.median(q_cm[:, 1])) if finite else np.inf
    on_body = bool(drop <= s.max_drop)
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
        reasons.append(
            f"seams open: largest gap {gap_max:.2f} cm (stitch {st}) > {s.max_seam_gap:g} cm"
        )
    if inside > s.max_inside:
        reasons.append(
            f"{inside * 100:.2f}% of the garment is inside the body > {s.max_inside * 100:g}%"
        )
    if not on_body:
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
    )


__all__ = ["BodyQuery", "DrapeReport", "DrapeResult", "DrapeSettings", "simulate"]
