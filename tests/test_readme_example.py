"""The README's Python example runs as written, on a recording made here: a simulated walk with
two markers, one of them noted beside the log."""

from __future__ import annotations

import re
from pathlib import Path

from imuscope.core.logs.markers import Marker, recorded_markers, save_markers
from imuscope.core.logs import open_log
from tests.support.recordings import marked_recording

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_example() -> str:
    text = README.read_text(encoding="utf-8")
    found = re.search(r"<!-- python-example -->\n```python\n(.*?)```", text, re.S)
    assert found, "the README has lost its Python example"
    return found.group(1)


def test_the_readme_python_example_runs_and_prints_what_it_says(tmp_path, monkeypatch, capsys):
    path = marked_recording(tmp_path / "walk.csv", "walk", 20.0, seed=2, presses=(1000, 4000))
    recorded = recorded_markers(open_log(path).read_all())
    save_markers(path, [Marker(1, recorded[0].time_s, "start", True), recorded[1]], recorded)
    monkeypatch.chdir(tmp_path)
    exec(compile(readme_example(), "README.md", "exec"), {})  # noqa: S102 - our own README, on purpose
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].startswith("path ") and " m from its start" in lines[1]
    assert " strides, 1.4" in lines[2] and " m a stride" in lines[2]  # the simulated 1.4 m strides
    assert lines[3].startswith("1 → 2: path ")
