#!/bin/sh
# Build the one-folder app with PyInstaller (if installed) and check it starts and reaches a 1056 on
# both transports: `imuscope --version`, then `imuscope devices` must load hidapi and libusb from
# the bundle (no "unavailable"), and record 1 s from the fake hid 1056 through the frozen driver.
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
APP="$ROOT/dist/imuscope/imuscope"
OUTPUT="$("$APP" --version)"
echo "smoke_test: dist/imuscope/imuscope --version -> $OUTPUT"
case "$OUTPUT" in
    imuscope*) ;;
    *) echo "smoke_test: unexpected output" >&2; exit 1 ;;
esac
# Run from elsewhere with a clean environment: only the bundle's libraries may be used.
DEVICES="$(cd / && env -u PYTHONPATH "$APP" devices)"
echo "$DEVICES" | grep '^#'
if echo "$DEVICES" | grep -q 'unavailable'; then
    echo "smoke_test: a USB transport's library did not load from the bundle" >&2
    exit 1
fi
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
(cd / && env -u PYTHONPATH IMUSCOPE_CONFIG_DIR="$TMP/config" \
    IMUSCOPE_HID_MODULE=imuscope.core.devices.usb.fake_hid:realtime_fake_hid \
    "$APP" record "$TMP/hid.csv" --seconds 1 --device hid://)
ROWS="$(grep -vc '^#' "$TMP/hid.csv")"
echo "smoke_test: 1 s recorded through hid:// (fake hid 1056, frozen driver): $ROWS lines"
[ "$ROWS" -ge 200 ] || { echo "smoke_test: too few samples" >&2; exit 1; }
