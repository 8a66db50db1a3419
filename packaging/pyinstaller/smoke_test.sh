#!/bin/sh
# Build the one-folder app with PyInstaller (if installed) and check it starts: `imuscope --version`.
# Exit 0 and a note when PyInstaller is not installed (it is not a default dependency).
set -eu
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
PY="${PYTHON:-$ROOT/.venv/bin/python}"
if ! "$PY" -c "import PyInstaller" >/dev/null 2>&1; then
    echo "smoke_test: PyInstaller is not installed (pip install pyinstaller); nothing built"
    exit 0
fi
cd "$ROOT"
"$PY" -m PyInstaller --noconfirm --log-level WARN --distpath "$ROOT/dist" --workpath "$ROOT/build/pyinstaller" \
    packaging/pyinstaller/imuscope.spec
OUTPUT="$("$ROOT/dist/imuscope/imuscope" --version)"
echo "smoke_test: dist/imuscope/imuscope --version -> $OUTPUT"
case "$OUTPUT" in
    imuscope*) exit 0 ;;
    *) echo "smoke_test: unexpected output" >&2; exit 1 ;;
esac
