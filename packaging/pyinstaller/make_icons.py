"""Make the Windows .ico and the macOS .icns of the app icon from assets/imuscope.svg.

The SVG is drawn at 1024 px with Qt's SVG renderer (offscreen, no display needed); without
QtSvg the 256 px PNG is scaled instead. Pillow writes both files (it writes .icns on any system).
Run: .venv/bin/python packaging/pyinstaller/make_icons.py   (writes next to this script)
"""

from __future__ import annotations

import io
import os
import sys
from pathlib import Path

from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
ICO_SIZES = [(16, 16), (24, 24), (32, 32), (48, 48), (64, 64), (128, 128), (256, 256)]


def render_svg(path: Path, size: int) -> Image.Image | None:
    """The SVG drawn at size × size (RGBA), or None without QtSvg."""
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    try:
        from PySide6.QtCore import QBuffer, QByteArray, QIODevice
        from PySide6.QtGui import QGuiApplication, QImage, QPainter
        from PySide6.QtSvg import QSvgRenderer
    except ImportError:
        return None
    app = QGuiApplication.instance() or QGuiApplication(sys.argv[:1])  # noqa: F841 - Qt needs it alive
    renderer = QSvgRenderer(str(path))
    if not renderer.isValid():
        return None
    image = QImage(size, size, QImage.Format.Format_ARGB32)
    image.fill(0)
    painter = QPainter(image)
    renderer.render(painter)
    painter.end()
    data = QByteArray()
    buffer = QBuffer(data)
    buffer.open(QIODevice.OpenModeFlag.WriteOnly)
    image.save(buffer, "PNG")
    return Image.open(io.BytesIO(bytes(data))).convert("RGBA")


def main() -> int:
    big = render_svg(ROOT / "assets" / "imuscope.svg", 1024)
    source = "assets/imuscope.svg at 1024 px"
    if big is None:
        big = (
            Image.open(ROOT / "assets" / "imuscope-256.png")
            .convert("RGBA")
            .resize((1024, 1024), Image.LANCZOS)
        )
        source = "assets/imuscope-256.png scaled to 1024 px"
    big.save(HERE / "imuscope.ico", sizes=ICO_SIZES)
    big.save(HERE / "imuscope.icns")  # Pillow writes 16–1024 px (incl. @2x) entries
    print(f"wrote {HERE / 'imuscope.ico'} and {HERE / 'imuscope.icns'} from {source}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
