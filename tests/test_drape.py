"""Drape: meshing and seam pairing on GarmentCode's examples, and real Newton drapes
of a small generated skirt at a coarse resolution (seconds each, after Warp has
compiled its kernels once; the first compile takes about a minute)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from aipparel.drape.mesh import mesh_garment, segment_counts
from aipparel.garments.generate import generate
from aipparel.pattern.geometry import edge_polyline, panel_area
from aipparel.pattern.placement import to_world
from aipparel.pattern.spec import Stitch, StitchSide, load_pattern

COARSE = 6.0  # cm: the tests' mesh resolution


@pytest.fixture(scope="module")
def skirt():
    """A two-panel skirt from the generator (seed 0, the 21st garment)."""
    garments = list(generate(21, 0))
    pattern = garments[20].pattern
    assert sorted(pattern.panels) == ["skirt_back", "skirt_front"]
    return pattern


def _examples(reference_dir: Path):
    paths = sorted((reference_dir / "garmentcode" / "examples").glob("*_specification.json"))
    assert len(paths) == 4
    return [(p.name, load_pattern(p)) for p in paths]


def test_mesh_covers_every_panel_and_pairs_every_stitch(reference_dir):
    for name, pattern in _examples(reference_dir):
        mesh = mesh_garment(pattern, 3.0)
        counts = segment_counts(pattern, 3.0)
        assert mesh.faces.min() >= 0 and mesh.faces.max() < len(mesh.vertices)
        # every vertex is in a triangle: no free particles
        assert len(np.unique(mesh.faces)) == len(mesh.vertices), name
        for k, pname in enumerate(mesh.panels):
            f = mesh.faces[mesh.panel_of_face == k]
            r = mesh.rest
            a, b, c = r[f[:, 0]], r[f[:, 1]], r[f[:, 2]]
            area = 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]).sum()
            assert area == pytest.approx(panel_area(pattern.panels[pname]), rel=0.02), (name, pname)
            # placed where the pattern puts the panel
            mine = mesh.panel_of_vertex == k
            np.testing.assert_allclose(
                mesh.vertices[mine], to_world(pattern.panels[pname], r[mine]), atol=1e-9
            )
        expected = 0
        for st in pattern.stitches:
            n = counts[st.a.panel][st.a.edge]
            assert n == counts[st.b.panel][st.b.edge]
            expected += n + 1
            edges = len(pattern.panels[st.a.panel].edges)
            if st.a.panel == st.b.panel and (st.a.edge - st.b.edge) % edges in (1, edges - 1):
                expected -= 1  # a dart: its tip ends both edges and is not paired with itself
        assert len(mesh.pairs) == expected, name
        assert mesh.vertices.shape[0] == mesh.rest.shape[0]


def test_stitched_edges_are_cut_alike_along_their_lengths(reference_dir):
    """Paired vertices sit at the same fraction of their two edges' lengths."""
    for _, pattern in _examples(reference_dir):
        mesh = mesh_garment(pattern, 3.0)
        for s, st in enumerate(pattern.stitches[:6]):
            pairs = mesh.pairs[mesh.stitch_of_pair == s]
            for side, column in ((st.a, 0), (st.b, 1)):
                k = mesh.panels.index(side.panel)
                poly = edge_polyline(pattern.panels[side.panel], side.edge, 0.01)
                length = np.linalg.norm(np.diff(poly, axis=0), axis=1).sum()
                pts = mesh.rest[pairs[:, column]]
                assert (mesh.panel_of_vertex[pairs[:, column]] == k).all()
                # consecutive paired points are one segment apart along the edge
                step = np.linalg.norm(np.diff(pts, axis=0), axis=1)
                assert step.max() <= length / (len(pairs) - 1) * 1.0001 + 1e-9


def test_pairing_rule_matches_the_placed_geometry(reference_dir):
    """Edge a runs against edge b unless right_wrong: in GarmentCode's examples that
    pairing puts the ends nearer in 3D than the other way for almost every stitch."""
    agree = total = 0
    for _, pattern in _examples(reference_dir):
        for st in pattern.stitches:
            ends = []
            for side in (st.a, st.b):
                panel = pattern.panels[side.panel]
                w = to_world(panel, edge_polyline(panel, side.edge, 0.1))
                ends.append((w[0], w[-1]))
            (a0, a1), (b0, b1) = ends
            against = np.linalg.norm(a0 - b1) + np.linalg.norm(a1 - b0)
            along = np.linalg.norm(a0 - b0) + np.linalg.norm(a1 - b1)
            rule_says_against = not st.right_wrong
            agree += (against < along) == rule_says_against
            total += 1
    assert total == 110
    assert agree >= 106


def test_resolution_sets_the_edge_length(skirt):
    fine, coarse = mesh_garment(skirt, 2.0), mesh_garment(skirt, 6.0)
    for mesh, h in ((fine, 2.0), (coarse, 6.0)):
        e = mesh.edges()
        length = np.linalg.norm(mesh.rest[e[:, 0]] - mesh.rest[e[:, 1]], axis=1)
        assert 0.6 * h < np.median(length) < 1.2 * h
    assert len(fine.vertices) > 6 * len(coarse.vertices)


def test_bad_resolution_is_refused(skirt):
    from aipparel.drape import DrapeSettings
    from aipparel.drape.mesh import MeshError

    with pytest.raises(MeshError):
        mesh_garment(skirt, 0.0)
    with pytest.raises(ValueError, match="time_limit"):
        DrapeSettings(time_limit=0)


# ----------------------------------------------------------------------- simulation

newton = pytest.importorskip("newton")


@pytest.fixture(scope="module")
def skirt_drape(skirt):
    from aipparel.drape import DrapeSettings, drape

    return drape(skirt, settings=DrapeSettings(resolution=COARSE), device="cpu")


def test_a_skirt_drapes_soundly_and_the_report_is_true(skirt_drape):
    from aipparel.drape.simulate import CM, BodyQuery

    r, rep = skirt_drape, skirt_drape.report
    assert rep.stable and rep.on_body
    assert rep.sound, rep.reasons
    q = r.positions
    assert np.isfinite(q).all()
    # the report's figures, recomputed from the settled positions
    gaps = np.linalg.norm(q[r.mesh.pairs[:, 0]] - q[r.mesh.pairs[:, 1]], axis=1)
    assert rep.seam_gap_max == pytest.approx(gaps.max(), abs=1e-3)
    assert rep.seam_gap_mean == pytest.approx(gaps.mean(), abs=1e-3)
    _, signed, _ = BodyQuery(r.body_vertices * CM, r.body_faces).query(q * CM)
    assert rep.inside_share == pytest.approx(float((signed < 0).mean()), abs=1e-4)
    e = r.mesh.edges()
    stretch = np.linalg.norm(q[e[:, 0]] - q[e[:, 1]], axis=1) / np.linalg.norm(
        r.mesh.vertices[e[:, 0]] - r.mesh.vertices[e[:, 1]], axis=1
    )
    assert rep.stretch_max == pytest.approx(stretch.max(), rel=1e-3)
    # the seams were open before (the panels stand apart) and are closed now
    before = np.linalg.norm(
        r.mesh.vertices[r.mesh.pairs[:, 0]] - r.mesh.vertices[r.mesh.pairs[:, 1]], axis=1
    )
    assert before.mean() > 10 * gaps.mean()
    # it hangs from the hips: its top edge between the hips and the bust
    assert 80 < q[:, 1].max() < 125
    assert rep.steps > 0 and rep.time_s > 0


def test_draped_files_glb_obj_and_pictures(skirt_drape, tmp_path):
    import trimesh
    from PIL import Image

    from aipparel.data.images import draped_images
    from aipparel.drape.output import write_draped, write_report

    glb = write_draped(skirt_drape, tmp_path / "skirt.glb")
    scene = trimesh.load(glb)
    assert set(scene.geometry) == {"skirt_front", "skirt_back", "body"}
    obj = write_draped(skirt_drape, tmp_path / "skirt.obj")
    text = obj.read_text()
    assert "o body" in text and "o skirt_front" in text
    assert (tmp_path / "skirt.mtl").is_file()
    report = json.loads(write_report(skirt_drape, tmp_path / "r.json").read_text())
    assert report["sound"] is True and report["solver"] == "newton SolverVBD"
    pics = draped_images(skirt_drape, size=128)
    import io

    front = np.asarray(Image.open(io.BytesIO(pics.front)).convert("RGB")).astype(int)
    assert front.shape == (128, 128, 3)
    colour = np.abs(front - front.mean(axis=2, keepdims=True)).sum(axis=2) > 40
    assert colour.mean() > 0.05  # the coloured garment fills part of the square


def test_a_stitch_between_incompatible_edges_is_not_sound(skirt):
    from aipparel.drape import DrapeSettings, drape

    # the front's hem sewn to the back's side seam: lengths and places disagree
    front, back = skirt.panels["skirt_front"], skirt.panels["skirt_back"]
    lengths = [
        np.linalg.norm(np.diff(edge_polyline(front, i, 0.1), axis=0), axis=1).sum()
        for i in range(len(front.edges))
    ]
    hem = int(
        np.argmax([edge_polyline(front, i, 0.1)[:, 1].mean() * -1 for i in range(len(front.edges))])
    )
    used = {(s.a.panel, s.a.edge) for s in skirt.stitches} | {
        (s.b.panel, s.b.edge) for s in skirt.stitches
    }
    assert ("skirt_front", hem) not in used and lengths[hem] > 20
    first = skirt.stitches[0]
    other = first.b if first.b.panel == "skirt_back" else first.a
    broken = replace(
        skirt, stitches=(Stitch(StitchSide("skirt_front", hem), other),) + skirt.stitches[1:]
    )
    rep = drape(broken, settings=DrapeSettings(resolution=COARSE), device="cpu").report
    assert not rep.sound
    # the seam may close by crumpling the cloth into the body instead
    signs = ("seams open", "overstretched", "unstable", "inside the body")
    assert any(sign in r for r in rep.reasons for sign in signs), rep.reasons
    assert not math.isnan(rep.seam_gap_max)
    del back


def test_the_time_limit_stops_the_simulation(skirt):
    from aipparel.drape import DrapeSettings, drape

    rep = drape(
        skirt, settings=DrapeSettings(resolution=COARSE, time_limit=0.5), device="cpu"
    ).report
    assert rep.stopped == "time limit"
    assert not rep.sound
    assert any("time limit" in r for r in rep.reasons)
    assert rep.time_s < 10


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "aipparel.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


def test_cli_drape_far_panel_reports_and_exits_1(skirt, tmp_path):
    far = dict(skirt.panels)
    far["skirt_back"] = replace(far["skirt_back"], translation=(0.0, 400.0, -300.0))
    spec = replace(skirt, panels=far).save(tmp_path / "far_specification.json")
    res = _cli("drape", str(spec), "-o", str(tmp_path / "out"), "--resolution", "6", cwd=tmp_path)
    assert res.returncode == 1, res.stderr
    assert "NOT SOUND" in res.stdout and "because" in res.stdout
    report = json.loads((tmp_path / "out" / "far_drape_report.json").read_text())
    assert report["sound"] is False and report["reasons"]
    for suffix in ("_draped.glb", "_draped.obj", "_draped_front.png", "_draped_back.png"):
        assert (tmp_path / "out" / f"far{suffix}").is_file()


def test_cli_drape_bad_input_is_one_line(tmp_path):
    res = _cli("drape", str(tmp_path / "missing.json"), cwd=tmp_path)
    assert res.returncode == 2
    assert len(res.stderr.strip().splitlines()) == 1 and "missing.json" in res.stderr
    broken = tmp_path / "broken.json"
    broken.write_text('{"pattern": {"panels": ')
    res = _cli("drape", str(broken), cwd=tmp_path)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    res = _cli("drape", str(broken), "--resolution", "0", cwd=tmp_path)
    assert res.returncode == 2 and "resolution" in res.stderr


def test_dataset_pictures_from_the_drape():
    """``data build --drape``: a row's pictures show the settled garment, in the
    dataset's frame and size; undraped and draped pictures differ."""
    import io

    from PIL import Image

    from aipparel.data.dataset import make_sample

    garment = list(generate(21, 0))[20]
    plain, _ = make_sample(garment.design, garment_id="skirt", editor=None)
    draped, _ = make_sample(garment.design, garment_id="skirt", editor=None, drape=True)
    assert draped.description == plain.description  # only the pictures change
    a = np.asarray(Image.open(io.BytesIO(plain.front_png)).convert("RGB"), dtype=int)
    b = np.asarray(Image.open(io.BytesIO(draped.front_png)).convert("RGB"), dtype=int)
    assert a.shape == b.shape == (256, 256, 3)
    assert np.abs(a - b).mean() > 5


def test_a_pattern_without_stitches_falls_and_is_reported(skirt):
    from aipparel.drape import DrapeSettings, drape

    loose = replace(skirt, stitches=())
    rep = drape(loose, settings=DrapeSettings(resolution=COARSE), device="cpu").report
    assert rep.seam_pairs == 0 and rep.seam_gap_max == 0.0
    assert not rep.sound and not rep.on_body
    assert any("slid off" in r for r in rep.reasons)


# --- seams that cross the body, waistlines, the body's parts --------------------


def test_body_parts_are_packaged_with_the_mean_body():
    from aipparel.garments.body import body_mesh

    body = body_mesh("mean_all")
    assert body.parts.shape == (len(body.vertices),)
    assert body.part_names[:5] == ("body", "left_arm", "left_leg", "right_arm", "right_leg")
    x = body.vertices[:, 0]
    names = body.part_names
    # GarmentCode's left is the body's left: +x in the patterns' frame
    assert x[body.parts == names.index("left_arm")].mean() > 40
    assert x[body.parts == names.index("right_arm")].mean() < -40
    assert (body.parts == 255).sum() < 0.001 * len(body.parts)
    # the hands hang at the hips, the arms' vertices reach the torso's height
    y = body.vertices[:, 1]
    arm = body.parts == names.index("left_arm")
    assert y[arm].max() > 130 and y[arm].min() < 95


def test_the_hip_girth_under_the_waist_is_the_hips_measurement():
    from aipparel.drape.simulate import _girth_below
    from aipparel.garments.body import MEAN_ALL, body_mesh, derived

    body = body_mesh("mean_all")
    waist = derived(MEAN_ALL)["_waist_level"]
    # the convex girth is the tape measure's: within 2% of GarmentCode's hips
    assert _girth_below(body.vertices, body.faces, waist) == pytest.approx(
        MEAN_ALL["hips"], rel=0.02
    )
    # just under the bust, the widest girth below is still the hips, never less
    assert _girth_below(body.vertices, body.faces, waist + 10) >= MEAN_ALL["hips"] * 0.98


def _two_cylinders():
    """A torso (radius 15 cm round the y axis) and an arm (radius 4 cm at x = -24),
    as one closed mesh in metres, with the vertices' parts."""
    import trimesh

    torso = trimesh.creation.cylinder(radius=0.15, height=1.0, sections=48)
    arm = trimesh.creation.cylinder(radius=0.04, height=1.0, sections=32)
    rot = trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0])  # along y
    torso.apply_transform(rot)
    arm.apply_transform(rot)
    arm.apply_translation([-0.24, 0.0, 0.0])
    vertices = np.vstack([torso.vertices, arm.vertices])
    faces = np.vstack([torso.faces, arm.faces + len(torso.vertices)])
    parts = np.r_[np.zeros(len(torso.vertices)), np.ones(len(arm.vertices))].astype(np.uint8)
    return vertices, faces, parts, ("body", "left_arm")


def _seam_mesh(a, b, label, stitch=None):
    """A GarmentMesh holding only the vertices of seam pairs (``a[k]``, ``b[k]``),
    each end on its own panel of ``label``; the pairs of one stitch unless
    ``stitch`` gives each pair's."""
    from aipparel.drape.mesh import GarmentMesh

    n = len(a)
    return GarmentMesh(
        vertices=np.vstack([a, b]) / 0.01,
        rest=np.zeros((2 * n, 2)),
        faces=np.zeros((0, 3), dtype=np.int64),
        panels=("front", "back"),
        panel_of_vertex=np.r_[np.zeros(n), np.ones(n)].astype(np.int64),
        panel_of_face=np.zeros(0, dtype=np.int64),
        pairs=np.stack([np.arange(n), n + np.arange(n)], axis=1),
        stitch_of_pair=np.zeros(n, dtype=np.int64) if stitch is None else np.asarray(stitch),
        resolution=3.0,
        labels=(label, label),
    )


def test_a_torso_seam_across_an_arm_closes_between_arm_and_torso():
    from aipparel.drape.simulate import (
        BodyQuery,
        _anchor_points,
        _crossing,
        _own_part_distance,
    )

    vertices, faces, parts, names = _two_cylinders()
    body = BodyQuery(vertices, faces)
    # a side seam whose front and back ends stand 20 cm before and behind the
    # arm: its straight path runs through the arm (its midpoint too)
    ys = np.linspace(-0.1, 0.1, 5)
    a = np.stack([np.full(5, -0.24), ys, np.full(5, 0.20)], axis=1)
    b = a * [1, 1, -1]
    assert _crossing(body, a, b, 0.015).all()
    fallback = np.zeros_like(a)
    for label, inward in (("body", True), ("arm", None)):
        mesh = _seam_mesh(a, b, label)
        own = _own_part_distance(mesh, mesh.pairs, vertices, faces, parts, names)
        anchors = _anchor_points(body, a, b, mesh.stitch_of_pair, 0.015, fallback, own_distance=own)
        _, signed, _ = body.query(anchors)
        assert (signed >= 0.015 - 1e-4).all()  # outside, by the offset
        assert np.allclose(anchors[:, 1], ys, atol=0.011)  # in each pair's bisecting plane
        if inward:
            # torso cloth: between the arm (x = -24 +- 4) and the torso (x = -15)
            assert ((anchors[:, 0] > -0.20) & (anchors[:, 0] < -0.15)).all(), anchors
        else:
            # sleeve cloth: round the arm itself, hugging it
            assert (np.abs(anchors[:, 0] + 0.24) < 0.06).all(), anchors


def test_a_seam_goes_round_a_limb_on_one_side():
    from aipparel.drape.simulate import BodyQuery, _anchor_points

    vertices, faces, _, _ = _two_cylinders()
    body = BodyQuery(vertices, faces)
    # chords through the arm, alternately 2 mm in front of and behind its axis
    # along x: on its own, each pair's nearest way out flips from side to side
    n = 9
    ys = np.linspace(-0.2, 0.2, n)
    dx = np.where(np.arange(n) % 2, 0.002, -0.002)
    a = np.stack([-0.24 + dx, ys, np.full(n, 0.2)], axis=1)
    b = a * [1, 1, -1]
    alone = _anchor_points(body, a, b, np.arange(n), 0.015, np.zeros_like(a))
    seam = _anchor_points(body, a, b, np.zeros(n, dtype=np.int64), 0.015, np.zeros_like(a))
    side_alone = np.sign(alone[:, 0] + 0.24)
    side_seam = np.sign(seam[:, 0] + 0.24)
    assert len(set(side_alone)) == 2  # each pair by itself: both sides
    assert len(set(side_seam)) == 1  # one seam: one side


def test_free_waistlines_are_held_and_sewn_ones_are_not(skirt, reference_dir):
    from aipparel.pattern.geometry import edge_length

    m = mesh_garment(skirt, 3.0)
    tops = [
        (name, i)
        for name, p in skirt.panels.items()
        for i, e in enumerate(p.edges)
        if e.label == "lower_interface"
    ]
    assert len(tops) >= 2  # front and back, a pleated top in pieces
    length = sum(
        edge_length(
            skirt.panels[n].vertices[skirt.panels[n].edges[i].start],
            skirt.panels[n].vertices[skirt.panels[n].edges[i].end],
            skirt.panels[n].edges[i].curvature,
        )
        for n, i in tops
    )
    assert m.waist_length == pytest.approx(length, rel=1e-3)
    assert len(m.waistline) > 10
    # every held vertex lies on a top edge: at the panel's highest points
    assert m.vertices[m.waistline, 1].min() > np.percentile(m.vertices[:, 1], 80)
    # a dress hangs from its shoulders: its skirt's top is sewn to the bodice
    dress = load_pattern(
        reference_dir / "garmentcode" / "examples" / "dress_pencil_specification.json"
    )
    assert len(mesh_garment(dress, 3.0).waistline) == 0
    # panels sewn to nothing are not held up either
    assert len(mesh_garment(replace(skirt, stitches=()), 3.0).waistline) == 0


def test_a_waistline_looser_than_the_hips_is_reported(skirt):
    from aipparel.drape import DrapeSettings, drape
    from aipparel.pattern.spec import Panel

    wide = {
        name: replace(p, vertices=tuple((1.4 * x, y) for x, y in p.vertices))
        for name, p in skirt.panels.items()
    }
    assert all(isinstance(p, Panel) for p in wide.values())
    pattern = replace(skirt, panels=wide)
    assert (
        mesh_garment(pattern, COARSE).waist_length > 1.3 * mesh_garment(skirt, COARSE).waist_length
    )
    # the verdict compares the waistline with the hips, however long the drape runs
    short = DrapeSettings(resolution=COARSE, close_steps=20, hold_steps=10, settle_max_steps=30)
    rep = drape(pattern, settings=short, device="cpu").report
    assert not rep.sound and not rep.on_body
    assert any("looser than the body below it" in r for r in rep.reasons), rep.reasons


def test_the_two_seams_of_a_sleeve_go_round_the_arm_on_opposite_sides():
    from aipparel.drape.simulate import BodyQuery, _anchor_points, _tube_sides

    vertices, faces, _, _ = _two_cylinders()
    body = BodyQuery(vertices, faces)
    # a sleeve round the arm (x = -24 cm, along y): its top seam 1 cm over the
    # arm's axis, its underarm seam 1 cm under it (here: +-x), both through the arm
    n = 5
    ys = np.linspace(-0.1, 0.1, n)
    seams = []
    for side in (+1, -1):
        a = np.stack([np.full(n, -0.24 + 0.01 * side), ys, np.full(n, 0.2)], axis=1)
        seams.append((a, a * [1, 1, -1]))
    front = np.vstack([s[0] for s in seams])
    back = np.vstack([s[1] for s in seams])
    m = len(front)
    mesh = _seam_mesh(front, back, "arm", stitch=np.r_[np.zeros(n), np.ones(n)].astype(np.int64))
    crossing = np.ones(m, dtype=bool)
    prefer = _tube_sides(mesh, crossing, mesh.vertices * 0.01)
    assert np.allclose(prefer[:n], [1, 0, 0]) and np.allclose(prefer[n:], [-1, 0, 0])
    anchors = _anchor_points(
        body, front, back, mesh.stitch_of_pair, 0.015, np.zeros_like(front), prefer=prefer
    )
    assert (anchors[:n, 0] > -0.24 + 0.04).all()  # the top seam over the arm
    assert (anchors[n:, 0] < -0.24 - 0.04).all()  # the underarm seam under it
    # torso panels are not tubes round a limb: no preference
    torso = replace(mesh, labels=("body", "body"))
    assert not _tube_sides(torso, crossing, torso.vertices * 0.01).any()


def test_the_seam_schedule_pulls_each_pair_one_way_at_a_time():
    from aipparel.drape.simulate import _SeamSchedule

    # 3 pairs (the first crossing the body), 1 waist spring: 3 * 2 + 3 + 1 springs
    crossing = np.array([True, False, False])
    rest0 = np.array([0.1, 0.1, 0.2, 0.2, 0.3, 0.3, 0.5, 0.4, 0.6, 0.0])
    ke = np.array([1e5, 1e5, 0, 0, 0, 0, 0, 1e5, 1e5, 1e5])
    seams = _SeamSchedule(crossing, rest0, ke, close_steps=100, hand_over=150)
    assert np.allclose(seams.rest_lengths(50), rest0 / 2)
    assert np.allclose(seams.rest_lengths(100), 0) and not seams.ramping(101)
    seams.stiffen(6e5)
    seams.release(149, 6e5)
    k = seams.stiffness_array()
    assert k[0] == k[1] == 1e5 and k[6] == 0  # still round its anchor
    assert k[7] == k[8] == 6e5 and k[9] == 1e5  # the others straight; the waist as built
    seams.release(150, 6e5)
    k = seams.stiffness_array()
    assert k[0] == k[1] == 0 and k[6] == 6e5 and seams.free().all()
    # the third pair caught round a limb at step 200: drawn to a new anchor over
    # 40 steps from where its ends are, held as long again, then straight again
    seams.anchor(np.array([False, False, True]), np.array([[0.05, 0.03]]), 200, 40, 6e5)
    k = seams.stiffness_array()
    assert k[4] == k[5] == 6e5 and k[8] == 0 and seams.times.tolist() == [0, 0, 1]
    assert seams.ramping(220) and np.allclose(seams.rest_lengths(220)[4:6], [0.025, 0.015])
    assert seams.held_after(250).tolist() == [False, False, True]
    seams.release(279, 6e5)
    assert not seams.free()[2]
    seams.release(280, 6e5)
    k = seams.stiffness_array()
    assert seams.free().all() and k[4] == k[5] == 0 and k[8] == 6e5


def test_a_cuff_caught_round_the_wrist_is_drawn_round_it_again():
    from aipparel.drape import DrapeSettings, drape

    # a cropped jacket (seed 0, garment 145) whose right cuff's corner, pulled
    # straight, ends caught either side of the wrist (seams held at 3e5 N/m: the
    # default 6e5 may pull it through the wrist instead, into the body)
    garment = list(generate(145, 0))[144]
    assert garment.id == "rand_801Y02OYU1"
    off = DrapeSettings(reanchor_every=0, seam_hold_ke=3e5)
    caught = drape(garment.pattern, settings=off, device="cpu").report
    assert not caught.sound and caught.seam_gap_max > 3.0 and caught.reanchored == 0
    assert caught.worst_stitches[0]["stitch"] == 6  # the cuff's underside seam
    rep = drape(garment.pattern, settings=replace(off, reanchor_every=20), device="cpu").report
    assert rep.reanchored > 0
    assert rep.seam_gap_max < 1.5, rep.worst_stitches
