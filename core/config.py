"""Where imuscope keeps the user's settings and device profiles.

``IMUSCOPE_CONFIG_DIR`` moves the folder (tests always set it, so they never touch the real
user's files); otherwise ``$XDG_CONFIG_HOME/imuscope`` or ``~/.config/imuscope``.
"""

from __future__ import annotations

import os
from pathlib import Path

CONFIG_DIR_ENV = "IMUSCOPE_CONFIG_DIR"


def config_dir(create: bool = True) -> Path:
    """The user's imuscope config folder (created on first use unless create=False)."""
    override = os.environ.get(CONFIG_DIR_ENV)
    if override:
        path = Path(override)
    else:
        base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
        path = Path(base) / "imuscope"
    if create:
        path.mkdir(parents=True, exist_ok=True)
    return path


def profiles_dir(create: bool = True) -> Path:
    """Folder of per-device profiles, one JSON file per serial."""
    path = config_dir(create) / "profiles"
    if create:
        path.mkdir(parents=True, exist_ok=True)
    return path
