"""The fuzzer (benchmarks/fuzz.py), seeded and short: broken specifications made
from GarmentCode's examples and broken token streams through every entry point
end in a value or a documented error, never a crash, a hang or a memory blow-up."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_a_seeded_fuzz_run_finds_no_crash_hang_or_blow_up(reference_dir) -> None:
    examples = reference_dir / "garmentcode" / "examples"
    r = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "fuzz.py"), "--specs", "150",
         "--streams", "150", "--seed", "11", "--examples", str(examples), "--timeout", "20"],
        capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    report = json.loads(r.stdout.strip().splitlines()[-1])
    if "skipped" in report:
        pytest.skip(report["skipped"])
    totals = report["totals"]
    assert totals["crash"] == 0 and totals["hang"] == 0 and totals["memory"] == 0, report["crashes"]
    assert totals["clean_error"] > 50 and totals["ok"] > 300  # it did break things, and run them
    assert report["workers_lost"] == {"spec": 0, "stream": 0}
