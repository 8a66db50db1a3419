"""No code runs from data; JSON is parsed strictly; the udev rule grants the logged-in user alone."""

import re
from pathlib import Path

import pytest

from core.errors import LogFormatError
from core.jsonio import dumps, load_json_file, loads_strict

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted(p for folder in ("core", "app") for p in (ROOT / folder).rglob("*.py"))

FORBIDDEN = {
    r"\bimport pickle\b|\bfrom pickle\b|\bpickle\.": "pickle runs code from data",
    r"allow_pickle\s*=\s*True": "numpy pickles run code from data",
    r"(?<![\w.])eval\(": "eval runs code from data",
    r"(?<![\w.])exec\(": "exec runs code from data",
    r"\bmarshal\b|\bshelve\b": "marshal/shelve load code objects",
    r"yaml\.load\(": "yaml.load can build arbitrary objects",
}


def test_sources_exist():
    assert len(SOURCES) > 20


@pytest.mark.parametrize("pattern,why", FORBIDDEN.items())
def test_no_code_runs_from_data(pattern, why):
    offenders = []
    for path in SOURCES:
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if re.search(pattern, line.split("#", 1)[0]):
                offenders.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not offenders, f"{why}:\n" + "\n".join(offenders)


def test_every_json_read_goes_through_the_strict_parser():
    loose = [f"{path.relative_to(ROOT)}:{number}" for path in SOURCES if path.name != "jsonio.py"
             for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
             if re.search(r"\bjson\.loads?\(", line.split("#", 1)[0])]
    assert not loose, "JSON read without core.jsonio (NaN and duplicated keys slip through): " + ", ".join(loose)


@pytest.mark.parametrize("text,problem", [
    ('{"offset": NaN}', "NaN"),
    ('{"gain": Infinity}', "Infinity"),
    ('{"a": 1, "a": 2}', "appears twice"),
    ('{"a": [1, 2}', "invalid JSON"),
])
def test_strict_json_refuses_what_plain_json_accepts(text, problem, tmp_path):
    path = tmp_path / "cal.json"
    path.write_text(text)
    with pytest.raises(LogFormatError) as caught:
        load_json_file(path)
    assert problem in str(caught.value) and str(path) in str(caught.value)


def test_strict_json_names_the_line():
    with pytest.raises(LogFormatError, match=r"profile.json:3: invalid JSON"):
        loads_strict('{\n "a": 1,\n "b": }\n', "profile.json")
    assert loads_strict(dumps({"x": [1.5, None]})) == {"x": [1.5, None]}
    with pytest.raises(ValueError):
        dumps({"x": float("nan")})


def test_udev_rule_grants_the_logged_in_user_only():
    rules = list((ROOT / "packaging").glob("*.rules"))
    assert rules, "packaging/ has no udev rule"
    for rule in rules:
        text = "\n".join(l for l in rule.read_text().splitlines() if not l.strip().startswith("#"))
        assert 'ATTRS{idVendor}=="06c2"' in text and 'ATTRS{idProduct}=="0033"' in text
        assert 'TAG+="uaccess"' in text
        assert not re.search(r'MODE\s*=\s*"0?66[0-7]"', text), "world-writable device node"
        assert "GROUP" not in text or "plugdev" not in text
