"""The udev rule's name puts it before the systemd rule that turns the ``uaccess`` tag into an
ACL (``73-seat-late.rules``): udev reads all rules files in the order of their names, whatever
their folder, so a tag added by a file sorted after it grants nothing."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SYSTEM_RULE_DIRS = (Path("/usr/lib/udev/rules.d"), Path("/lib/udev/rules.d"))
KNOWN_UACCESS_RULE = "73-seat-late.rules"  # systemd's name for it since v209 (src/login/)
APPLIES_UACCESS = re.compile(r'^\s*TAG=="uaccess".*RUN\{builtin\}\+="uaccess"', re.MULTILINE)


def _our_rule() -> Path:
    rules = sorted((ROOT / "packaging").glob("*imuscope*.rules"))
    assert len(rules) == 1, rules
    return rules[0]


def _system_uaccess_rules() -> list[str] | None:
    """Names of the installed rules files that apply the uaccess tag; None without udev rules here."""
    folders = [d for d in SYSTEM_RULE_DIRS if d.is_dir() and any(d.glob("*.rules"))]
    if not folders:
        return None
    return sorted(
        {
            p.name
            for d in folders
            for p in d.glob("*.rules")
            if APPLIES_UACCESS.search(p.read_text(errors="replace"))
        }
    )


def test_the_rule_sets_the_uaccess_tag_before_the_rule_that_applies_it_runs():
    ours = _our_rule().name
    installed = _system_uaccess_rules()
    if installed is None:  # no udev rules on this machine: the name systemd gives the file
        appliers = [KNOWN_UACCESS_RULE]
    elif not installed:
        pytest.skip(
            "this machine's udev rules apply no uaccess tag (no systemd-logind): nothing to order against"
        )
    else:
        appliers = installed
        assert (
            KNOWN_UACCESS_RULE in installed
        )  # what the README and the rule's name were chosen against
    for applier in appliers:
        assert min(ours, applier) == ours, (
            f"{ours} runs after {applier}: its uaccess tag grants nothing"
        )


def test_a_rule_numbered_as_before_would_fail_the_check():
    """The check itself: the old name, 99-…, sorts after 73-seat-late.rules."""
    assert min("99-imuscope-phidget1056.rules", KNOWN_UACCESS_RULE) == KNOWN_UACCESS_RULE


def test_every_reference_names_the_rule_that_ships():
    ours = _our_rule().name
    referring = [
        p
        for p in (
            *ROOT.glob("packaging/**/*"),
            *ROOT.glob("core/**/*.py"),
            *ROOT.glob("app/**/*.py"),
            ROOT / "README.md",
            ROOT / "Makefile",
            ROOT / "pyproject.toml",
        )
        if p.is_file()
    ]
    for path in referring:
        for line in path.read_text(errors="replace").splitlines():
            if "older copy" in line:
                continue  # README-udev says how to remove a copy installed under the old name
            for name in re.findall(r"[\w-]*imuscope-phidget1056\.rules", line):
                assert name == ours, f"{path.relative_to(ROOT)} names {name}, the rule is {ours}"
