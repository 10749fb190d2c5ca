"""``aipparel tokenize``: token text, token-count statistics, input forms, bad input,
and any Hugging Face tokenizer folder via ``--tokenizer``.

In process with typer's ``CliRunner`` on ``aipparel.cli.app``; one success and one
failure through a real ``python -m aipparel.cli`` subprocess (the ``main()``
entry point). Bad input exits 2 with exactly one line on stderr, never a traceback.
"""

from __future__ import annotations

import gzip
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from aipparel.cli import app
from aipparel.demo import flared_skirt
from aipparel.tokenizer import PatternTokenizer, build_text_tokenizer
from aipparel.tokenizer import vocab as V
from aipparel.tokenizer.text import load_text_tokenizer

runner = CliRunner()
SCHEMES = ("aipparel", "no_regression", "dresscode")
STAT_KEYS = ("mean", "median", "p95", "max", "count")


def invoke(*args):
    return runner.invoke(app, ["tokenize", *map(str, args)])


def _lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip()]


def _rows(stdout: str) -> list[tuple[str, int, str]]:
    """(id, count, text) of each output line; each must have exactly three fields."""
    out = []
    for line in stdout.splitlines():
        pid, count, text = line.split("\t")
        out.append((pid, int(count), text))
    return out


@pytest.fixture(scope="module")
def builtin() -> PatternTokenizer:
    return PatternTokenizer(build_text_tokenizer())


@pytest.fixture()
def skirt_file(tmp_path) -> Path:
    return flared_skirt().save(tmp_path / "skirt_specification.json")


def _specs() -> dict[str, dict]:
    return {
        "short": flared_skirt(length=40).to_spec(),
        "long": flared_skirt(length=90, flare=25).to_spec(),
    }


def _write_jsonl(path: Path, rows: list) -> Path:
    text = "".join(json.dumps(r) + "\n" for r in rows)
    if path.name.endswith(".gz"):
        with gzip.open(path, "wt", encoding="utf-8") as f:
            f.write(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- token text


def test_tokenize_prints_id_count_and_token_text(skirt_file, builtin):
    result = invoke(skirt_file)
    assert result.exit_code == 0, result.output
    assert result.stderr == ""
    [(pid, count, text)] = _rows(result.stdout)
    assert pid == "skirt"  # the file stem without _specification
    enc = builtin.encode(flared_skirt())
    assert count == len(enc)
    assert text.startswith(V.PATTERN_START) and text.endswith(V.PATTERN_END)
    assert text == builtin.to_text(enc.ids)
    # the text is the token stream: it encodes back to the same ids and decodes
    assert list(builtin.text.encode(text, add_special_tokens=False)) == enc.ids.tolist()
    decoded = builtin.decode_text(text)
    assert set(decoded.pattern.panels) == set(flared_skirt().panels)
    assert {p.code for p in decoded.problems} == {
        "missing_parameters"
    }  # values are not in the text


def test_tokenize_several_inputs_keeps_their_order(tmp_path):
    files = []
    for name, spec in _specs().items():
        files.append(tmp_path / f"{name}.json")
        files[-1].write_text(json.dumps(spec))
    result = invoke(*files[::-1])
    assert result.exit_code == 0, result.output
    assert [r[0] for r in _rows(result.stdout)] == ["long", "short"]


def test_tokenize_stats_text_table(skirt_file):
    result = invoke("--stats", skirt_file)
    assert result.exit_code == 0, result.output
    lines = _lines(result.stdout)
    assert lines[0] == "1 patterns, tokens per pattern"
    assert lines[1].split() == ["scheme", "mean", "median", "p95", "max", "count"]
    assert [line.split()[0] for line in lines[2:]] == list(SCHEMES)
    assert all(line.split()[-1] == "1" for line in lines[2:])


@pytest.mark.reference
def test_tokenize_stats_json_on_the_reference_set(reference_dir):
    """The paper's sequence-length comparison on the 1,500 reference patterns."""
    path = reference_dir / "garmentcode" / "patterns.jsonl.gz"
    if not path.exists():
        pytest.skip(f"{path} not found")
    result = invoke("--stats", "--json", path)
    assert result.exit_code == 0, result.output
    [line] = _lines(result.stdout)
    stats = json.loads(line)
    for scheme in SCHEMES:
        for key in STAT_KEYS:
            assert key in stats[scheme], (scheme, key)
        assert stats[scheme]["count"] == 1500
    a, nr, dc = (stats[s] for s in SCHEMES)
    assert a["median"] <= a["p95"] <= a["max"]
    assert a["mean"] <= 250 and a["max"] <= 838  # AIpparel's GCD-MM figures
    assert nr["mean"] > a["mean"]
    assert dc["mean"] > nr["mean"]


# --------------------------------------------------------------------------- input forms


def test_tokenize_a_folder(tmp_path, builtin):
    folder = tmp_path / "specs"
    for name, spec in _specs().items():  # GarmentCodeData's <id>/<id>_specification.json
        (folder / name).mkdir(parents=True)
        (folder / name / f"{name}_specification.json").write_text(json.dumps(spec))
    (folder / "notes.txt").write_text("not a specification")
    result = invoke(folder)
    assert result.exit_code == 0, result.output
    rows = _rows(result.stdout)
    assert [r[0] for r in rows] == ["long", "short"]  # sorted paths
    for pid, count, text in rows:
        enc = builtin.encode(
            flared_skirt(**({"length": 40} if pid == "short" else {"length": 90, "flare": 25}))
        )
        assert count == len(enc) and text == builtin.to_text(enc.ids)


@pytest.mark.parametrize("suffix", [".jsonl", ".jsonl.gz"])
def test_tokenize_json_lines(tmp_path, suffix):
    specs = _specs()
    path = _write_jsonl(
        tmp_path / f"rows{suffix}",
        [
            {"id": f"p{k}", "specification": spec, "caption": "a skirt"}
            for k, spec in enumerate(specs.values())
        ],
    )
    result = invoke(path)
    assert result.exit_code == 0, result.output
    rows = _rows(result.stdout)
    assert [r[0] for r in rows] == ["p0", "p1"]
    # the same patterns as separate files give the same lines
    files = []
    for name, spec in specs.items():
        files.append(tmp_path / f"{name}.json")
        files[-1].write_text(json.dumps(spec))
    alone = _rows(invoke(*files).stdout)
    assert [r[1:] for r in rows] == [r[1:] for r in alone]


def test_tokenize_jsonl_and_gz_give_identical_output(tmp_path):
    rows = [{"id": name, "specification": spec} for name, spec in _specs().items()]
    plain = invoke(_write_jsonl(tmp_path / "a.jsonl", rows))
    packed = invoke(_write_jsonl(tmp_path / "b.jsonl.gz", rows))
    assert plain.exit_code == packed.exit_code == 0
    assert plain.stdout == packed.stdout


# Regression, fixed: a JSON Lines row with no "id" gets the id "<stem>:<line>" where the stem is
# Path.stem, so rows.jsonl gives "rows:1" but rows.jsonl.gz gives "rows.jsonl:1".
# Fix: in collection._jsonl_records strip .jsonl / .jsonl.gz / .ndjson from the name.
def test_rows_without_id_get_the_same_id_from_jsonl_and_gz(tmp_path):
    spec = flared_skirt().to_spec()
    a = _rows(invoke(_write_jsonl(tmp_path / "rows.jsonl", [{"specification": spec}])).stdout)
    b = _rows(invoke(_write_jsonl(tmp_path / "rows.jsonl.gz", [{"specification": spec}])).stdout)
    assert a[0][0] == "rows:1"
    assert b[0][0] == a[0][0]


# Regression, fixed: the output is "id<TAB>count<TAB>text" with no escaping, so an id (a JSON
# Lines "id") or a panel name holding a tab or newline breaks the one-line,
# three-field format. Fix: escape (json.dumps) or refuse such ids/names.
@pytest.mark.parametrize("where", ["id", "name"])
def test_output_stays_one_line_of_three_fields(tmp_path, where):
    spec = flared_skirt().to_spec()
    pid = "a\tb" if where == "id" else "p"
    if where == "name":
        panels = spec["pattern"]["panels"]
        panels["odd\nname"] = panels.pop("wb_front")
        spec["pattern"]["stitches"] = [
            [
                {**side, "panel": "odd\nname" if side["panel"] == "wb_front" else side["panel"]}
                for side in st
            ]
            for st in spec["pattern"]["stitches"]
        ]
        spec["pattern"]["panel_order"] = [
            n if n != "wb_front" else "odd\nname" for n in spec["pattern"]["panel_order"]
        ]
    result = invoke(_write_jsonl(tmp_path / "rows.jsonl", [{"id": pid, "specification": spec}]))
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert len(lines) == 1 and len(lines[0].split("\t")) == 3, lines


# --------------------------------------------------------------------------- bad input


def _bad_cases(tmp_path: Path, skirt_file: Path):
    """(name, argv, fragments the one stderr line must contain)."""
    good = json.dumps({"id": "ok", "specification": flared_skirt().to_spec()})
    broken = tmp_path / "broken.jsonl"
    broken.write_text(good + "\n{not json\n")
    nospec = tmp_path / "nospec.jsonl"
    nospec.write_text(good + "\n" + json.dumps({"id": "x", "caption": "no pattern here"}) + "\n")
    invalid = flared_skirt().to_spec()
    invalid["pattern"]["panels"]["skirt_front"]["edges"][1]["endpoints"] = [1, "two"]
    bad_spec = tmp_path / "invalid.jsonl"
    bad_spec.write_text(good + "\n\n" + json.dumps({"id": "bad", "specification": invalid}) + "\n")
    not_object = tmp_path / "list.jsonl"
    not_object.write_text("[1, 2]\n")
    empty_dir = tmp_path / "empty"
    (empty_dir / "sub").mkdir(parents=True)
    (empty_dir / "sub" / "readme.txt").write_text("nothing")
    empty_jsonl = tmp_path / "empty.jsonl"
    empty_jsonl.write_text("\n\n")
    truncated = tmp_path / "cut.jsonl.gz"
    truncated.write_bytes(gzip.compress((good + "\n").encode() * 3)[:-40])
    a_file = tmp_path / "tokenizer.txt"
    a_file.write_text("not a folder")
    empty_tok = tmp_path / "no_tokenizer"
    empty_tok.mkdir()
    dangling = flared_skirt().to_spec()
    dangling["pattern"]["stitches"][0][1]["panel"] = "sleeve"
    dangling_file = tmp_path / "dangling.json"
    dangling_file.write_text(json.dumps(dangling))
    missing = tmp_path / "missing.json"
    return [
        ("missing file", [missing], [str(missing), "not found"]),
        ("missing jsonl", [tmp_path / "gone.jsonl"], ["gone.jsonl", "not found"]),
        ("missing among good files", [skirt_file, missing], [str(missing), "not found"]),
        ("broken JSON line", [broken], [str(broken), "line 2", "invalid JSON"]),
        ("row with no specification", [nospec], [str(nospec), "line 2", "specification"]),
        (
            "invalid specification in JSONL",
            [bad_spec],
            [f"{bad_spec}:3", "panels.skirt_front.edges[1].endpoints[1]"],
        ),
        ("row that is not an object", [not_object], [str(not_object), "line 1", "object"]),
        ("folder with no .json", [empty_dir], [str(empty_dir)]),
        ("empty JSON Lines file", [empty_jsonl], [str(empty_jsonl)]),
        ("truncated gzip", [truncated], [str(truncated), "cannot read"]),
        (
            "stitch to a missing panel",
            [dangling_file],
            [str(dangling_file), "stitches[0][1].panel"],
        ),
        ("--tokenizer is a file", ["--tokenizer", a_file, skirt_file], [str(a_file), "tokenizer"]),
        (
            "--tokenizer is missing",
            ["--tokenizer", tmp_path / "nope", skirt_file],
            ["nope", "tokenizer"],
        ),
        (
            "--tokenizer folder is empty",
            ["--tokenizer", empty_tok, skirt_file],
            [str(empty_tok), "tokenizer"],
        ),
    ]


BAD_NAMES = [
    "missing file",
    "missing jsonl",
    "missing among good files",
    "broken JSON line",
    "row with no specification",
    "invalid specification in JSONL",
    "row that is not an object",
    "folder with no .json",
    "empty JSON Lines file",
    "truncated gzip",
    "stitch to a missing panel",
    "--tokenizer is a file",
    "--tokenizer is missing",
    "--tokenizer folder is empty",
]


@pytest.mark.parametrize("case", BAD_NAMES)
@pytest.mark.parametrize("stats", [False, True], ids=["text", "stats"])
def test_bad_input_exits_2_with_one_line(tmp_path, skirt_file, case, stats):
    cases = {name: (argv, fragments) for name, argv, fragments in _bad_cases(tmp_path, skirt_file)}
    assert set(cases) == set(BAD_NAMES)
    argv, fragments = cases[case]
    result = invoke(*(["--stats", "--json"] if stats else []), *argv)
    assert "Traceback" not in result.stdout + result.stderr
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(
        result.exception
    )
    assert result.exit_code == 2, result.output
    lines = _lines(result.stderr)
    assert len(lines) == 1, lines
    assert lines[0].startswith("error: ")
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert result.stdout == ""


def test_no_input_is_a_usage_error():
    result = invoke()
    assert result.exit_code == 2
    assert "Traceback" not in result.output


# --------------------------------------------------------------------------- a real process


def _run(*args, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "aipparel.cli", "tokenize", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
        env=dict(os.environ),
    )


def test_subprocess_tokenize(skirt_file, tmp_path):
    proc = _run(skirt_file, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # not even transformers' "PyTorch was not found" notice
    [(pid, count, text)] = _rows(proc.stdout)
    assert pid == "skirt" and count > 0
    assert text.startswith(V.PATTERN_START) and text.endswith(V.PATTERN_END)


def test_subprocess_bad_input(tmp_path):
    bad = tmp_path / "rows.jsonl"
    bad.write_text("{oops\n")
    proc = _run(bad, cwd=tmp_path)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stdout + proc.stderr
    lines = _lines(proc.stderr)
    assert len(lines) == 1 and str(bad) in lines[0] and "line 1" in lines[0], lines


# --------------------------------------------------------------------------- any HF tokenizer

TRAINING_TEXT = [
    "skirt_front skirt_back wb_front wb_back",
    "a flared skirt with a waistband",
    "left_ftorso right_ftorso left_sleeve_f right_sleeve_f",
]


def _train(kind: str):
    from tokenizers import Tokenizer, decoders, models, pre_tokenizers, trainers
    from transformers import PreTrainedTokenizerFast

    special = ["<unk>", "<pad>", "</s>"]
    if kind == "wordlevel":
        t = Tokenizer(models.WordLevel(unk_token="<unk>"))
        t.pre_tokenizer = pre_tokenizers.WhitespaceSplit()
        t.train_from_iterator(TRAINING_TEXT, trainers.WordLevelTrainer(special_tokens=special))
    else:
        t = Tokenizer(models.Unigram())
        t.pre_tokenizer = pre_tokenizers.Metaspace()
        t.decoder = decoders.Metaspace()
        trainer = trainers.UnigramTrainer(vocab_size=60, special_tokens=special, unk_token="<unk>")
        t.train_from_iterator(TRAINING_TEXT * 5, trainer)
    return PreTrainedTokenizerFast(
        tokenizer_object=t, unk_token="<unk>", pad_token="<pad>", eos_token="</s>"
    )


@pytest.fixture(params=["wordlevel", "unigram"])
def hf_dir(request, tmp_path) -> Path:
    folder = tmp_path / f"{request.param}_tokenizer"
    _train(request.param).save_pretrained(folder)
    return folder


def test_tokenize_with_a_tokenizer_folder(hf_dir, skirt_file, builtin):
    result = invoke("--tokenizer", hf_dir, skirt_file)
    assert result.exit_code == 0, result.output
    assert result.stderr == ""
    [(pid, count, text)] = _rows(result.stdout)
    tok = PatternTokenizer(load_text_tokenizer(hf_dir))
    enc = tok.encode(flared_skirt())
    assert count == len(enc) and text == tok.to_text(enc.ids)
    assert text.startswith(V.PATTERN_START) and text.endswith(V.PATTERN_END)
    assert count != len(builtin.encode(flared_skirt()))  # the folder's tokenizer was used
    stats = invoke("--stats", "--json", "--tokenizer", hf_dir, skirt_file)
    assert stats.exit_code == 0, stats.output
    assert json.loads(stats.stdout)["aipparel"]["max"] == count


def test_a_tokenizer_folder_round_trips_the_skirt(hf_dir):
    tok = PatternTokenizer(load_text_tokenizer(hf_dir))
    skirt = flared_skirt()
    enc = tok.encode(skirt)
    d = tok.decode(enc.ids, enc.params)
    assert d.ok, d.problems
    _same_structure(d.pattern, skirt)
    for name, panel in skirt.panels.items():
        got = d.pattern.panels[name]
        for attr in ("vertices", "translation", "rotation"):
            np.testing.assert_allclose(
                getattr(got, attr), getattr(panel, attr), atol=1e-6, err_msg=f"{name}.{attr}"
            )
    # the token text alone (no values) keeps the structure
    d = tok.decode_text(tok.to_text(enc.ids))
    assert {p.code for p in d.problems} == {"missing_parameters"}
    _same_structure(d.pattern, skirt)


def _same_structure(got, want) -> None:
    assert set(got.panels) == set(want.panels)
    for name, panel in want.panels.items():
        assert [e.kind for e in got.panels[name].edges] == [e.kind for e in panel.edges], name
    assert {s.key() for s in got.stitches} == {s.key() for s in want.stitches}


def test_the_builtin_tokenizer_round_trips_the_skirt(builtin):
    skirt = flared_skirt()
    enc = builtin.encode(skirt)
    d = builtin.decode(enc.ids, enc.params)
    assert d.ok, d.problems
    _same_structure(d.pattern, skirt)
