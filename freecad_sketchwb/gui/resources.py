"""Where the addon's files are: icons live in ``icons/`` at the addon root."""

from __future__ import annotations

import os

__all__ = ["ADDON_ROOT", "ICON_DIR", "icon_path"]

#: The addon folder (the repository root, holding package.xml and InitGui.py).
ADDON_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ICON_DIR = os.path.join(ADDON_ROOT, "icons")


def icon_path(name: str) -> str:
    """Absolute path of ``icons/<name>.svg``."""
    return os.path.join(ICON_DIR, f"{name}.svg")
