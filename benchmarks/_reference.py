"""What the benchmarks share: the reference data's location and one-core pinning."""

from __future__ import annotations

import argparse
import gzip
import json
import os
import sys
from pathlib import Path

DEFAULT_REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference"


def parser(doc: str, repeat: int) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--reference", type=Path, default=DEFAULT_REFERENCE)
    ap.add_argument("--repeat", type=int, default=repeat, help="best of N passes")
    return ap


def specification_texts(reference: Path) -> list[str]:
    """The 1,500 reference specifications as JSON text; exits 2 when absent."""
    src = reference / "garmentcode" / "patterns.jsonl.gz"
    if not src.exists():
        print(
            f"error: {src}: not found (the benchmark needs the shared reference data)",
            file=sys.stderr,
        )
        sys.exit(2)
    with gzip.open(src, "rt") as fh:
        return [json.dumps(json.loads(line)["specification"]) for line in fh]


def one_core() -> None:
    """Pin the process to one CPU, so figures are per core."""
    if hasattr(os, "sched_setaffinity"):
        try:
            os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
        except OSError:
            pass
