"""Exports read back by the tools their users have: DXF by ezdxf, SVG by
svgpathtools, PDF by pdfplumber, GLB and OBJ by trimesh; markings; the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from typer.testing import CliRunner

from aipparel.cli import app
from aipparel.garments.body import body_mesh
from aipparel.garments.generate import generate
from aipparel.pattern.export import export_pattern, verify
from aipparel.pattern.export.pdf import PAPERS, packed_for, tile_grid
from aipparel.pattern.markings import cut_line, overlapping_labels, pieces
from aipparel.pattern.spec import Edge, Panel, Pattern, Stitch, StitchSide, from_spec, load_pattern

runner = CliRunner()
TOL = 0.01  # cm, the tolerance for a CAD round trip


@pytest.fixture(scope="module")
def examples(reference_dir: Path) -> list[tuple[str, Pattern]]:
    folder = reference_dir / "garmentcode" / "examples"
    return [
        (p.name.removesuffix("_specification.json"), load_pattern(p))
        for p in sorted(folder.glob("*.json"))
    ]


@pytest.fixture(scope="module")
def generated() -> list[tuple[str, Pattern]]:
    return [(g.id, g.pattern) for g in generate(3, seed=11)]


def _check_flat(pattern: Pattern, tmp_path: Path, allowance: float) -> None:
    marked = pieces(pattern, allowance)
    dxf = export_pattern(pattern, tmp_path / "p.dxf", seam_allowance=allowance)
    got = verify.check_dxf(pattern, marked, dxf, allowance)
    assert got["missing"] == [] and got["pieces"] == len(pattern.panels)
    assert got["sew_deviation_cm"] <= TOL
    assert got["cut_allowance_error_cm"] <= TOL
    assert got["notches"] == sum(len(p.notches) for p in marked) > 0
    svg = export_pattern(pattern, tmp_path / "p.svg", seam_allowance=allowance)
    got = verify.check_svg(pattern, marked, svg)
    assert got["missing"] == [] and got["pieces"] == len(pattern.panels)
    assert got["sew_deviation_cm"] <= TOL
    assert got["mm_per_unit"] == pytest.approx(10.0, abs=1e-3)  # 1 user unit = 1 cm = 10 mm


@pytest.mark.reference
@pytest.mark.parametrize("allowance", [0.0, 1.0])
def test_examples_round_trip_dxf_and_svg(examples, tmp_path: Path, allowance: float) -> None:
    for _name, pattern in examples:
        _check_flat(pattern, tmp_path, allowance)


def test_generated_round_trip_dxf_and_svg(generated, tmp_path: Path) -> None:
    for _name, pattern in generated:
        _check_flat(pattern, tmp_path, 1.0)


@pytest.mark.reference
def test_svg_keeps_true_curves(examples, tmp_path: Path) -> None:
    """Arcs as A, Beziers as Q/C, not polylines (the hoodie has arcs)."""
    commands = set()
    for _name, pattern in examples:
        svg = export_pattern(pattern, tmp_path / "p.svg", seam_allowance=0)
        commands |= set(verify.check_svg(pattern, pieces(pattern), svg)["path_commands"])
    assert {"A", "Q", "C", "L"} <= commands


@pytest.mark.reference
def test_pdf_tiles_with_a_true_10_cm_square(examples, tmp_path: Path) -> None:
    name, pattern = examples[0]
    for paper in ("a4", "letter"):
        out = export_pattern(pattern, tmp_path / f"{paper}.pdf", paper=paper, seam_allowance=1.0)
        got = verify.check_pdf(out)
        assert got["test_square_cm"] == pytest.approx((10.0, 10.0), abs=1e-3)
        marked = packed_for(pieces(pattern, 1.0), paper)
        pts = np.vstack([p.cut for p in marked])
        extent = (*(pts.min(axis=0) - 0.5), *(pts.max(axis=0) + 0.5))
        (pw, ph), rows, cols = tile_grid(extent, paper)
        assert got["pages"] == rows * cols + 1  # the cover, then the tiles
        assert sorted(got["page_cm"]) == pytest.approx(sorted(PAPERS[paper]), abs=1e-3)
        assert "10 cm x 10 cm" in got["cover_text"]
    one = verify.check_pdf(export_pattern(pattern, tmp_path / "big.pdf", paper="plotter"))
    assert one["pages"] == 1 and one["test_square_cm"] == pytest.approx((10.0, 10.0), abs=1e-3)


@pytest.mark.reference
def test_glb_and_obj_hold_every_panel_and_the_body(examples, tmp_path: Path) -> None:
    for _name, pattern in examples:
        for fmt in ("glb", "obj"):
            out = export_pattern(pattern, tmp_path / f"p.{fmt}", body=body_mesh())
            got = verify.check_mesh(pattern, out, True)
            assert got["missing"] == [] and got["body"]
            assert got["meshes"] == len(pattern.panels) + 1
            assert got["max_area_error"] < 0.01  # triangulated area within 1% of the panel's
            assert got["max_off_plane_cm"] < 1e-3  # placed in the panel's plane
            if fmt == "glb":
                assert got["stitch_nodes"] == len(pattern.stitches)


def _square(name: str, x: float = 0.0) -> Panel:
    v = ((x, 0.0), (x + 10.0, 0.0), (x + 10.0, 10.0), (x, 10.0))
    return Panel(name, v, tuple(Edge(i, (i + 1) % 4) for i in range(4)), (x, 100.0, 0.0))


def test_seam_allowance_corners() -> None:
    sew = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], dtype=float)
    mitre = shapely.Polygon(cut_line(sew, 1.0, "mitre"))
    assert mitre.area == pytest.approx(144.0)  # a 12 x 12 square: mitred corners
    square = shapely.Polygon(cut_line(sew, 1.0, "square"))
    assert 140.0 < square.area < 144.0  # corners cut off square, at the allowance
    assert square.contains(shapely.Polygon(sew))
    corner = shapely.Point(10, 0)  # cut square at the allowance's distance from the corner
    assert square.exterior.distance(corner) == pytest.approx(1.0)
    tip = shapely.Point(10.95, -0.95)  # inside a mitred corner, beyond a squared one
    assert mitre.contains(tip) and not square.contains(tip)
    assert np.array_equal(cut_line(sew, 0.0), sew)
    with pytest.raises(ValueError, match="seam allowance"):
        cut_line(sew, -1.0)


def test_markings_notches_pairs_and_labels() -> None:
    left, right = _square("left"), _square("right", 30.0)
    pattern = Pattern(
        {"left": left, "right": right},
        (Stitch(StitchSide("left", 1), StitchSide("right", 3)),),
    )
    marked = {p.name: p for p in pieces(pattern, 1.0)}
    # notches at both ends and the middle of each stitched edge, cut into the allowance
    assert [len(marked[n].notches) for n in ("left", "right")] == [3, 3]
    for n in ("left", "right"):
        poly = shapely.Polygon(marked[n].cut)
        for notch in marked[n].notches:
            assert poly.exterior.distance(shapely.Point(notch.at)) < 1e-6  # on the cut line
            assert poly.contains(shapely.Point(notch.segment()[1]))  # cutting inwards
    # two identical squares are mirror images of each other; each is its own mirror too
    assert marked["left"].mirror_of == "right" and marked["left"].on_fold
    assert marked["left"].cut_note == "cut 1 on fold (pair: right)"
    labels = [lab for p in marked.values() for lab in p.labels]
    assert {lab.text for lab in labels if lab.kind == "edge"} == {"e0", "e1", "e2", "e3"}
    assert overlapping_labels(labels) == []


@pytest.mark.reference
def test_example_labels_do_not_overlap(examples) -> None:
    for name, pattern in examples:
        labels = [lab for p in pieces(pattern) for lab in p.labels]
        edges = sum(len(p.edges) for p in pattern)
        assert sum(lab.kind == "edge" for lab in labels) == edges  # every edge numbered
        overlaps = overlapping_labels(labels)
        assert len(overlaps) <= 0.02 * len(labels), (name, overlaps)


# --------------------------------------------------------------------------- CLI


def _write(tmp_path: Path, pattern: Pattern, name: str = "p_specification.json") -> Path:
    path = tmp_path / name
    pattern.save(path)
    return path


def test_cli_export_writes_each_format(generated, tmp_path: Path) -> None:
    spec = _write(tmp_path, generated[0][1])
    for fmt in ("dxf", "pdf", "svg", "glb", "obj"):
        out = tmp_path / f"out.{fmt}"
        r = runner.invoke(app, ["export", str(spec), "-o", str(out), "--seam-allowance", "1.5"])
        assert r.exit_code == 0, r.output
        assert out.stat().st_size > 0 and f"wrote {out}" in r.output
    r = runner.invoke(app, ["export", str(spec), "--to", "dxf", "-o", str(tmp_path / "x.cad")])
    assert r.exit_code == 0 and (tmp_path / "x.cad").is_file()


def test_cli_export_bad_input(generated, tmp_path: Path) -> None:
    spec = _write(tmp_path, generated[0][1])
    cases = [
        (["export", str(spec), "-o", str(tmp_path / "o.xyz")], 2, "pass --to"),
        (
            ["export", str(tmp_path / "missing.json"), "-o", str(tmp_path / "o.dxf")],
            2,
            "missing.json",
        ),
        (
            ["export", str(spec), "-o", str(tmp_path / "o.dxf"), "--seam-allowance", "-1"],
            2,
            "--seam-allowance",
        ),
        (["export", str(spec), "-o", str(tmp_path / "o.glb"), "--body", "giant"], 2, "--body"),
    ]
    broken = tmp_path / "broken.json"
    broken.write_text('{"pattern": {"panels": ')
    cases.append((["export", str(broken), "-o", str(tmp_path / "o.dxf")], 2, "broken.json"))
    for args, code, needle in cases:
        r = runner.invoke(app, args)
        assert r.exit_code == code, (args, r.output)
        assert needle in r.output and "Traceback" not in r.output
        assert len(r.output.strip().splitlines()) == 1


def test_render_force_draws_faults(tmp_path: Path) -> None:
    spec = json.loads(_write(tmp_path, Pattern({"a": _square("a")})).read_text())
    spec["pattern"]["panels"]["a"]["vertices"][2] = [10.0, -5.0]  # edges 1 and 3 now cross
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(spec))
    assert from_spec(spec)  # loads, but is invalid
    r = runner.invoke(app, ["render", str(bad), "-o", str(tmp_path / "bad.png")])
    assert r.exit_code == 1 and not (tmp_path / "bad.png").exists()
    r = runner.invoke(
        app, ["render", str(bad), "-o", str(tmp_path / "bad.png"), "--force", "--markings"]
    )
    assert r.exit_code == 0, r.output
    assert "faults drawn in red" in r.output
    from PIL import Image

    img = np.asarray(Image.open(tmp_path / "bad.png").convert("RGB")).astype(int)
    red = (img[..., 0] > 180) & (img[..., 1] < 60) & (img[..., 2] < 60)
    assert red.sum() > 50  # the crossing edge and the message are drawn in red
