"""What panel names and stitches determine: seam edge labels and ``right_wrong``
flags, restored on the reference patterns after both were stripped, and through
a token round trip."""

from __future__ import annotations

from collections import Counter
from dataclasses import replace

import pytest

from aipparel.demo import flared_skirt
from aipparel.pattern import from_spec
from aipparel.pattern.names import lapel_right_wrong, restore_seams, seam_edge_label
from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer


def _bare(pattern):
    """The pattern without edge labels and right_wrong flags."""
    return pattern.replace(
        panels={
            n: replace(p, edges=tuple(replace(e, label=None) for e in p.edges))
            for n, p in pattern.panels.items()
        },
        stitches=tuple(replace(s, right_wrong=False) for s in pattern.stitches),
    )


def _score(original, restored, tally: Counter) -> None:
    for name, panel in original.panels.items():
        for a, b in zip(panel.edges, restored.panels[name].edges, strict=True):
            tally["labels"] += a.label is not None
            if b.label is not None:
                tally["right" if b.label == a.label else "wrong"] += 1
    flags = {s.key()[0]: s.right_wrong for s in original.stitches}
    for s in restored.stitches:
        tally["flags"] += flags[s.key()[0]]
        if s.right_wrong:
            tally["flag_right" if flags[s.key()[0]] else "flag_wrong"] += 1


@pytest.mark.reference
def test_restore_seams_on_all_references(reference_records):
    tally: Counter = Counter()
    for rec in reference_records:
        original = from_spec(rec["specification"])
        _score(original, restore_seams(_bare(original)), tally)
    # every restored label and flag is right; half the labels (the stitched
    # edges' ones) and every flag come back
    assert tally["wrong"] == 0 and tally["flag_wrong"] == 0
    assert tally["labels"] == 18701 and tally["right"] == 9352
    assert tally["flags"] == 520 and tally["flag_right"] == 520


@pytest.mark.reference
def test_decoder_restores_order_labels_and_flags(reference_records):
    tok = PatternTokenizer(build_text_tokenizer())
    tally: Counter = Counter()
    for rec in reference_records[::15]:
        original = from_spec(rec["specification"])
        enc = tok.encode(original)
        restored = tok.decode(enc.ids, enc.params).pattern
        assert restored.panel_order == original.panel_order, rec["id"]
        _score(original, restored, tally)
        bare = tok.decode(enc.ids, enc.params, restore=False).pattern
        assert all(e.label is None for p in bare.panels.values() for e in p.edges)
        assert not any(s.right_wrong for s in bare.stitches)
    assert tally["right"] > 0 and tally["wrong"] == 0
    assert tally["flag_right"] == tally["flags"] > 0 and tally["flag_wrong"] == 0


def test_seam_rules():
    assert seam_edge_label("wb_front", "left_ftorso") == "lower_interface"
    assert seam_edge_label("skirt_panel_3", "right_btorso") == "lower_interface"
    assert seam_edge_label("left_ftorso", "left_collar_front") == "left_collar"
    assert seam_edge_label("right_btorso", "right_hood") == "right_collar"
    assert seam_edge_label("right_btorso", "right_sleeve_b") == "right_armhole"
    assert seam_edge_label("right_ftorso", "right_sleeve_f") is None  # not decidable
    assert seam_edge_label("left_ftorso", "right_collar_front") is None  # other side
    assert seam_edge_label("skirt_front", "skirt_back") is None
    turtle = {frozenset({"left_collar_front", "right_collar_front"}), frozenset({"left_collar_front", "left_ftorso"})}  # fmt: skip
    assert lapel_right_wrong(turtle, set()) == set()
    lapel = {
        frozenset({"left_collar_front", "left_ftorso"}),
        frozenset({"left_collar_back", "left_btorso"}),
        frozenset({"left_collar_back", "left_collar_front"}),
    }
    standing = lapel_right_wrong(lapel, set())
    lying = lapel_right_wrong(lapel, {"left_collar_back"})
    assert frozenset({"left_collar_front", "left_ftorso"}) in standing & lying
    assert frozenset({"left_collar_back", "left_collar_front"}) in standing - lying
    assert frozenset({"left_collar_back", "left_btorso"}) in lying - standing


def test_other_names_come_back_unchanged():
    skirt = flared_skirt()
    assert restore_seams(_bare(skirt)) == _bare(skirt)
