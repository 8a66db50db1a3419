"""No code runs from data; JSON is parsed strictly; the udev rule grants the logged-in user alone."""

import re
from pathlib import Path

import pytest

from imuscope.core.errors import LogFormatError
from imuscope.core.files.jsonio import dumps, load_json_file, loads_strict

ROOT = Path(__file__).resolve().parents[3]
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
    loose = [
        f"{path.relative_to(ROOT)}:{number}"
        for path in SOURCES
        if path.name != "jsonio.py"
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if re.search(r"\bjson\.loads?\(", line.split("#", 1)[0])
    ]
    assert not loose, (
        "JSON read without imuscope.core.files.jsonio (NaN and duplicated keys slip through): "
        + ", ".join(loose)
    )


@pytest.mark.parametrize(
    "text,problem",
    [
        ('{"offset": NaN}', "NaN"),
        ('{"gain": Infinity}', "Infinity"),
        ('{"a": 1, "a": 2}', "appears twice"),
        ('{"a": [1, 2}', "invalid JSON"),
    ],
)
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


# --- strict values (issue 20 §3) --------------------------------------------------------------
@pytest.mark.parametrize(
    "text,key,problem",
    [
        (
            '{"gyro": {"offsets_dps": [1e999, 0, 0]}}',
            "gyro.offsets_dps[0]",
            "1e999 is beyond a float's range",
        ),
        ('{"a": -1E400}', "a", "beyond a float's range"),
        ('{"count": ' + "9" * 4000 + "}", "count", "4000-digit number"),
        ('[0, {"x": -' + "1" * 30 + "}]", "[1].x", "30-digit number"),
    ],
)
def test_numbers_beyond_range_are_refused_naming_file_and_key(tmp_path, text, key, problem):
    path = tmp_path / "cal.json"
    path.write_text(text)
    with pytest.raises(LogFormatError) as caught:
        load_json_file(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: {key}: ") and problem in message, message


def test_every_file_kind_has_one_declared_schema():
    from imuscope.core.files import schema

    kinds = {
        "profile": schema.profile_schema(),
        "calibration": schema.calibration_schema(),
        "setup": schema.setup_schema(),
        "log header": schema.header_profile_schema(),
        "markers": schema.MARKERS,
    }
    for kind, declared in kinds.items():
        assert isinstance(declared, schema.Record) and declared.fields, kind
    with pytest.raises(
        schema.SchemaError, match=r"accelerometer\.gain\[0\]: 0 is outside 0\.5 … 2"
    ):
        schema.check(
            kinds["log header"], {"accelerometer": {"offset_g": [0, 0, 0], "gain": [0, 1, 1]}}
        )
    with pytest.raises(schema.SchemaError, match=r"markers\[0\]\.time_s: 'soon' is not a number"):
        schema.check(
            schema.MARKERS, {"imuscope_markers": 1, "markers": [{"number": 1, "time_s": "soon"}]}
        )


@pytest.mark.parametrize("name", ["window_s", "acc_tolerance_g", "gyro_threshold_dps"])
def test_a_file_takes_the_detector_thresholds_the_command_line_takes(name):
    """The same ranges: a value the command line refuses is refused in a header's profile and a
    setup, and the range's ends are taken by all three."""
    from imuscope.core.files import schema
    from imuscope.core.motion.zupt import DETECTOR_PARAMETERS, parse_detector_spec

    parameter = next(p for p in DETECTOR_PARAMETERS if p.name == name)
    for value, fits in (
        (parameter.minimum, True),
        (parameter.maximum, True),
        (parameter.maximum * 1.01, False),
        (parameter.minimum * 0.99, False),
    ):
        try:
            parse_detector_spec(f"hand:{name}={value!r}")
            command_line = True
        except ValueError:
            command_line = False
        checks = []
        for declared, value_in in (
            (schema.header_profile_schema(), {"zupt": {name: value}}),
            (schema.setup_schema(), {"imuscope_setup": 1, "zupt_params": {"hand": {name: value}}}),
        ):
            try:
                schema.check(declared, value_in)
                checks.append(True)
            except schema.SchemaError:
                checks.append(False)
        assert command_line == fits and checks == [fits, fits], (name, value)


def test_a_damaged_profile_is_set_aside_and_never_applied(config_dir):
    from imuscope.core.calibration.profiles import load_profile, profile_path

    path = profile_path("301234")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text('{"profile_version": 1, "serial": "301234", "gyro_offsets_dps": [1e999, 0, 0]}')
    profile = load_profile("301234")
    assert profile.get("gyro_offsets_dps") is None, "the damaged offsets were applied"
    assert len(profile.problems) == 1 and "gyro_offsets_dps[0]" in profile.problems[0]
    assert not path.exists() and len(list(path.parent.glob("301234.json.damaged-*"))) == 1
    path.write_text(
        '{"profile_version": 1, "serial": "301234", "accelerometer": {"offset_g": [0, 0, 0], "gain": [0, 1, 1]}}'
    )
    profile = load_profile("301234")
    assert profile.get("accelerometer") is None and "accelerometer.gain[0]" in profile.problems[0]


@pytest.mark.parametrize(
    "text,key",
    [
        ('{"offsets_dps": ["a", 0, 0]}', "offsets_dps[0]"),
        ('{"offsets_dps": [500, 0, 0]}', "offsets_dps[0]"),
        ('{"offset_g": [0, 0, 0], "gain": [0, 1, 1]}', "gain[0]"),
        ('{"latency_samples": -3, "latency_ms": 12}', "latency_samples"),
    ],
)
def test_a_calibration_out_of_range_is_not_imported(tmp_path, text, key):
    from imuscope.app.cli import main
    from imuscope.core.calibration.profiles import profile_path

    path = tmp_path / "cal.json"
    path.write_text(text)
    assert main(["profile", "SIM-1056", "--import", str(path)]) == 2
    assert not profile_path("SIM-1056").exists()


@pytest.mark.parametrize("value", ["1e999", "-5", "0", '"fast"'])
def test_a_setup_value_out_of_range_is_refused_not_dropped(tmp_path, capsys, value):
    from imuscope.app.cli import main

    log, setup = tmp_path / "walk.csv", tmp_path / "setup.json"
    from imuscope.core.logs import write_log
    from imuscope.core.simulator import simulate

    write_log(log, simulate("walk", duration_s=3.0, seed=1), {"device": "sim"})
    setup.write_text(
        '{"imuscope_setup": 1, "engine": "vqf", "engine_params": {"vqf": {"tauMag": VALUE}}}'.replace(
            "VALUE", value
        )
    )
    assert main(["process", str(log), "--out", str(tmp_path / "r.csv"), "--setup", str(setup)]) == 2
    assert f"{setup}: engine_params.vqf.tauMag: " in capsys.readouterr().err
    assert not (tmp_path / "r.csv").exists()


@pytest.mark.parametrize(
    "entry,key",
    [
        (
            {"accelerometer": {"offset_g": [0, 0, 0], "gain": [0, 1, 1]}},
            "header profile.accelerometer.gain[0]",
        ),
        ({"gyro_offsets_dps": ["x", 0, 0]}, "header profile.gyro_offsets_dps[0]"),
        (
            {"compass": {"offset_gauss": [0, 0, 0], "matrix": [[1, 0, 0], [0, "x", 0], [0, 0, 1]]}},
            "header profile.compass.matrix[1][1]",
        ),
        ({"zupt": {"window_s": 1e6}}, "header profile.zupt.window_s"),
    ],
)
@pytest.mark.parametrize("command", ["process", "score", "report"])
def test_a_log_header_with_a_damaged_profile_is_refused(tmp_path, capsys, entry, key, command):
    from imuscope.app.cli import main
    from imuscope.core.logs import write_log
    from imuscope.core.simulator import simulate

    log = tmp_path / "walk.csv"
    write_log(log, simulate("walk", duration_s=3.0, seed=1), {"device": "sim", "profile": entry})
    out = {
        "process": ["--out", str(tmp_path / "r.csv")],
        "report": ["--out", str(tmp_path / "r.html"), "--no-scores"],
        "score": ["--engines", "seed"],
    }[command]
    assert main([command, str(log), *out]) == 2
    assert f"{log}: {key}: " in capsys.readouterr().err
