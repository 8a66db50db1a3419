#!/bin/sh
# Install imuscope's launcher and icon for the current user (no root):
#   sh packaging/install-desktop.sh /path/to/checkout     (the Makefile's install-desktop target)
# The launcher runs the checkout's venv (.venv/bin/imuscope) when it exists, else `imuscope` on PATH.
set -eu
ROOT="${1:-$(cd "$(dirname "$0")/.." && pwd)}"
DATA="${XDG_DATA_HOME:-$HOME/.local/share}"
APPS="$DATA/applications"
ICONS="$DATA/icons/hicolor"
mkdir -p "$APPS" "$ICONS/scalable/apps" "$ICONS/256x256/apps"
cp "$ROOT/assets/imuscope.svg" "$ICONS/scalable/apps/imuscope.svg"
cp "$ROOT/assets/imuscope-256.png" "$ICONS/256x256/apps/imuscope.png"
EXEC="imuscope"
if [ -x "$ROOT/.venv/bin/imuscope" ]; then
    EXEC="$ROOT/.venv/bin/imuscope"
fi
sed "s|^Exec=imuscope|Exec=$EXEC|" "$ROOT/packaging/imuscope.desktop" > "$APPS/imuscope.desktop"
chmod 644 "$APPS/imuscope.desktop"
command -v update-desktop-database >/dev/null 2>&1 && update-desktop-database "$APPS" >/dev/null 2>&1 || true
command -v gtk-update-icon-cache >/dev/null 2>&1 && gtk-update-icon-cache -q "$ICONS" >/dev/null 2>&1 || true
echo "installed $APPS/imuscope.desktop (Exec=$EXEC) and the icon in $ICONS"
