"""benchmarks/write_docs.py: a benchmark's page holds what the script printed, when and where it
ran; a failing script gets a page that says so."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load_writer():
    spec = importlib.util.spec_from_file_location(
        "write_docs", ROOT / "benchmarks" / "write_docs.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_page_holds_the_scripts_output_and_a_failure_says_so(tmp_path, monkeypatch):
    writer = load_writer()
    monkeypatch.setattr(writer, "DOCS", tmp_path)
    monkeypatch.setattr(
        writer, "BENCHMARKS", {"fine": ([], False, "a figure"), "broken": ([], False, "fails")}
    )
    scripts = {
        "fine": "print('tuned 1.23 x faster than vqf')",
        "broken": "import sys; print('half way', file=sys.stderr); sys.exit(3)",
    }
    monkeypatch.setattr(
        writer,
        "command_for",
        lambda name, arguments, display: [sys.executable, "-c", scripts[name]],
    )
    page = writer.run_one("fine").read_text(encoding="utf-8")
    assert "tuned 1.23 x faster than vqf" in page and "python benchmarks/fine.py" in page
    assert "cores" in page and "commit" in page and "do not edit by hand" in page
    failed = writer.run_one("broken").read_text(encoding="utf-8")
    assert "The run failed** (exit status 3)" in failed and "half way" in failed


def test_every_benchmark_listed_exists():
    writer = load_writer()
    for name in writer.BENCHMARKS:
        assert (ROOT / "benchmarks" / f"{name}.py").is_file(), name
