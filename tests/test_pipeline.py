"""aipparel.generate and `aipparel generate`: the task from the inputs, the files
written, valid samples first, and one clear line for bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import aipparel
from aipparel.cli import app
from aipparel.demo import flared_skirt
from aipparel.model.generation import Generated
from aipparel.model.pipeline import GenerateError, generate
from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer

runner = CliRunner()


@pytest.fixture(scope="module")
def model_dir(tiny_model_dir) -> Path:
    return tiny_model_dir


def test_every_task_from_its_inputs(model_dir, tmp_path) -> None:
    skirt = flared_skirt()
    picture = tmp_path / "pic.png"
    from PIL import Image

    Image.new("RGB", (80, 80), (200, 120, 90)).save(picture)
    cases = {
        "description": dict(text="a long skirt"),
        "occasion": dict(occasion="a garden party"),
        "image": dict(image=picture),
        "image_text": dict(image=picture, text="like this, but longer"),
        "edit": dict(pattern=skirt, instruction="make it shorter"),
    }
    for task, kw in cases.items():
        (r,) = generate(model=model_dir, max_new_tokens=24, **kw)
        assert r.task == task and isinstance(r.pattern, aipparel.Pattern)
        assert "you make sewing patterns" in r.prompt
    assert aipparel.generate is generate


def test_valid_samples_come_first(model_dir, monkeypatch) -> None:
    from aipparel.model.pipeline import load_model

    model = load_model(model_dir)
    good, bad = flared_skirt(), aipparel.Pattern(panels={}, stitches=())
    monkeypatch.setattr(
        model, "generate", lambda prompts, **kw: [Generated(bad), Generated(good), Generated(bad)]
    )
    out = generate("a skirt", model=model, num_samples=3)
    assert [r.valid for r in out] == [True, False, False] and out[0].pattern is good


def test_the_command_writes_every_output(model_dir, tmp_path) -> None:
    out = tmp_path / "out"
    r = runner.invoke(app, ["generate", "--text", "a long skirt", "--model", str(model_dir),
                            "--out", str(out), "--num-samples", "2", "--seed", "3"])  # fmt: skip
    assert r.exit_code == 0, r.output
    for stem in ("garment", "garment_2"):
        assert (out / f"{stem}_specification.json").exists()
        assert (out / f"{stem}_prompt.txt").read_text().strip()
        report = json.loads((out / f"{stem}_findings.json").read_text())
        assert report["task"] == "description" and isinstance(report["valid"], bool)
    assert str(out / "garment_specification.json") in r.output


@pytest.mark.parametrize(
    "args, message",
    [
        (["--text", "  "], "text: empty"),
        (["--instruction", "shorter"], "an edit needs the pattern"),
        (["--image", "nope.png"], "--image: nope.png: no such file"),
        ([], "nothing to generate from"),
        (["--text", "x", "--num-samples", "0"], "num_samples"),
    ],
)
def test_bad_input_is_one_line(model_dir, args, message) -> None:
    r = runner.invoke(app, ["generate", "--model", str(model_dir), *args])
    assert r.exit_code == 2 and message in r.output, r.output
    assert "Traceback" not in r.output


def test_unreadable_picture_and_pattern(model_dir, tmp_path) -> None:
    junk = tmp_path / "junk.png"
    junk.write_text("not a picture")
    with pytest.raises(GenerateError, match="not a readable picture"):
        generate(image=junk, model=model_dir)
    broken = tmp_path / "broken.json"
    broken.write_text("{")
    r = runner.invoke(app, ["generate", "--model", str(model_dir), "--pattern", str(broken),
                            "--instruction", "shorter"])  # fmt: skip
    assert r.exit_code == 2 and "broken.json" in r.output and "Traceback" not in r.output
    r = runner.invoke(app, ["generate", "--model", str(tmp_path), "--text", "a skirt"])
    assert r.exit_code == 2 and "not a saved AIpparel model" in r.output


def test_a_repeated_panel_ends_the_pattern_cleanly() -> None:
    """What generation does when the model starts a panel it already wrote: the
    stream is cut before that panel, closed, and decodes with no problem."""
    from aipparel.model.generation import end_before_last_panel
    from aipparel.tokenizer import vocab as V

    tok = PatternTokenizer(build_text_tokenizer())
    skirt = flared_skirt()
    enc = tok.encode(skirt)
    ids = [int(t) for t in enc.ids]
    params = [row for row in enc.params]
    end = ids.index(tok.id(V.PATTERN_END))
    body = ids[:end]
    # the model goes on: a panel that repeats the first name and opens a stitch tag
    first = body.index(tok.id(V.PANEL_START))
    name_end = body.index(tok.id(V.MOVE), first)
    repeat = body[first:name_end] + [
        tok.id(V.MOVE),
        tok.id("<pattern_cmd_LINE>"),
        tok.id("<stitch_tag_107>"),
    ]
    ids2 = body + repeat
    params2 = params[:end] + [np.zeros(V.N_CHANNELS)] * len(repeat)
    eos = tok.text.eos_token_id
    cut_ids, cut_params = end_before_last_panel(tok, ids2, params2, eos)
    assert cut_ids[: len(body)] == body and cut_ids[len(body)] == tok.id(V.PATTERN_END)
    assert len(cut_ids) == len(cut_params)
    d = tok.decode(np.array(cut_ids), np.stack(cut_params))
    assert not d.problems and d.pattern.same_as(tok.decode(enc.ids, enc.params).pattern)
    # a tag whose partner was in the dropped panel is left unstitched
    tag = tok.id("<stitch_tag_106>")
    lone = body + [tok.id(V.PANEL_START)]
    k = max(i for i, t in enumerate(body) if t in {tok.id(x) for x in V.STITCH_TAGS})
    lone[k] = tag
    out, _ = end_before_last_panel(tok, lone, params[: len(lone)], eos)
    assert tag not in out and tok.id(V.STITCH_NULL) in out
