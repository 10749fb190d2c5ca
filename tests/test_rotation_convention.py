"""Every reader of a specification's ``rotation`` uses GarmentCode's simulator's
reading, R = Rz @ Ry @ Rx (scipy extrinsic "xyz"), checked on the reference
panels that are rotated about two axes, against scipy computed here.

GarmentCode's builder writes the angles with scipy's intrinsic "XYZ"; on the
collar backs at [90, +-45, 0] the two readings put vertices up to 24 cm apart,
so every assertion below fails under the builder's reading.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aipparel.evaluate.features import pattern_features
from aipparel.pattern import from_spec
from aipparel.pattern.geometry import panel_outline
from aipparel.pattern.placement import (
    euler_to_quaternion,
    garmentcode_panel_order,
    panel_normal,
    panel_universal_translation,
    quaternion_distance,
    quaternion_to_euler,
    rotation_matrix,
    to_world,
)
from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer

pytestmark = pytest.mark.reference


def _simulator(euler) -> Rotation:
    return Rotation.from_euler("xyz", euler, degrees=True)


def _two_axis(reference_records):
    """(record id, pattern, panel name) of every panel with two or more non-zero angles."""
    out = []
    for rec in reference_records:
        pattern = from_spec(rec["specification"])
        for name, panel in pattern.panels.items():
            if sum(abs(float(a)) > 1e-9 for a in panel.rotation) >= 2:
                out.append((rec["id"], pattern, name))
    return out


@pytest.fixture(scope="module")
def two_axis(reference_records):
    return _two_axis(reference_records)


def test_two_axis_panels_exist_and_the_readings_differ_on_collars(two_axis):
    assert len(two_axis) == 709
    collars = [(rid, p, n) for rid, p, n in two_axis if n.endswith("collar_back")]
    assert len(collars) == 104
    worst = 0.0
    for _, pattern, name in collars:
        panel = pattern.panels[name]
        v = np.c_[np.asarray(panel.vertices, dtype=float), np.zeros(len(panel.vertices))]
        builder = Rotation.from_euler("XYZ", panel.rotation, degrees=True).apply(v)
        worst = max(worst, float(np.abs(_simulator(panel.rotation).apply(v) - builder).max()))
    assert worst > 20.0  # cm: the reading matters


def test_world_positions_normals_and_quaternions_of_two_axis_panels(two_axis):
    for rid, pattern, name in two_axis:
        panel = pattern.panels[name]
        rot = _simulator(panel.rotation)
        v = np.asarray(panel.vertices, dtype=float)
        want = rot.apply(np.c_[v, np.zeros(len(v))]) + np.asarray(panel.translation, dtype=float)
        np.testing.assert_allclose(to_world(panel, v), want, atol=1e-9, err_msg=f"{rid} {name}")
        np.testing.assert_allclose(rotation_matrix(panel.rotation), rot.as_matrix(), atol=1e-14)
        np.testing.assert_allclose(panel_normal(panel), rot.as_matrix()[:, 2], atol=1e-14)
        q = euler_to_quaternion(panel.rotation)
        assert q[3] >= 0
        assert quaternion_distance(q, rot.as_quat()) < 1e-14
        # Euler -> quaternion -> Euler lands on the same matrix (the angles may differ)
        back = quaternion_to_euler(q)
        np.testing.assert_allclose(rotation_matrix(back), rot.as_matrix(), atol=1e-12)


def test_universal_translation_of_two_axis_panels(two_axis):
    """The highest of the four box side mid-points in 3D, computed here with scipy."""
    for rid, pattern, name in two_axis[::7]:
        panel = pattern.panels[name]
        v = np.asarray(panel.vertices, dtype=float)
        (x0, y0), (x1, y1) = v.min(axis=0), v.max(axis=0)
        mids = np.array(
            [
                [(x0 + x1) / 2, y1, 0],
                [(x0 + x1) / 2, y0, 0],
                [x0, (y0 + y1) / 2, 0],
                [x1, (y0 + y1) / 2, 0],
            ]
        )
        world = _simulator(panel.rotation).apply(mids) + np.asarray(panel.translation)
        top = world[np.isclose(world[:, 1], world[:, 1].max(), atol=1e-9, rtol=0)]
        got = panel_universal_translation(panel)
        assert min(np.linalg.norm(top - got, axis=1)) < 1e-9, (rid, name)


def test_builder_panel_order_reproduces_garmentcode_on_all_references(reference_records):
    """GarmentCode orders panels by where its own reading of the angles puts them;
    with the builder's intrinsic reading 43 of the 1,500 orders came out different."""
    for rec in reference_records:
        pattern = from_spec(rec["specification"])
        assert garmentcode_panel_order(pattern.panels) == list(
            rec["specification"]["pattern"]["panel_order"]
        ), rec["id"]


def test_tokens_and_metrics_read_two_axis_panels_as_the_simulator(two_axis):
    tok = PatternTokenizer(build_text_tokenizer())
    seen = set()
    for rid, pattern, name in two_axis:
        if not name.endswith("collar_back") or rid in seen or len(seen) >= 6:
            continue
        seen.add(rid)
        enc = tok.encode(pattern)
        decoded = tok.decode(enc.ids, enc.params).pattern
        for pname, panel in pattern.panels.items():
            got = decoded.panels[pname]
            outline = panel_outline(panel)
            # the decoded panel's local frame differs; the placed outline does not
            shift = np.asarray(got.vertices[0], dtype=float) - np.asarray(
                panel.vertices[0], dtype=float
            )
            np.testing.assert_allclose(
                to_world(got, outline + shift),
                _simulator(panel.rotation).apply(np.c_[outline, np.zeros(len(outline))])
                + np.asarray(panel.translation),
                atol=1e-8,
                err_msg=f"{rid} {pname}",
            )
        feats = pattern_features(pattern)[name]
        assert (
            quaternion_distance(
                feats.quaternion, _simulator(pattern.panels[name].rotation).as_quat()
            )
            < 1e-14
        )
    assert len(seen) == 6
