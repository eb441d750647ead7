#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# with-display.sh COMMAND...: runs COMMAND with an X display for VTK's OpenGL windows (the host-view tests). With a
# usable $DISPLAY it runs there; otherwise on a private Xvfb (Mesa's llvmpipe) that the X server numbers itself
# (-displayfd), so tests started side by side by ctest -j never race for a display number as xvfb-run -a can.
set -u
if [ -n "${DISPLAY:-}" ] && command -v xdpyinfo >/dev/null 2>&1 && xdpyinfo >/dev/null 2>&1; then exec "$@"; fi
command -v Xvfb >/dev/null || { echo "with-display.sh: Xvfb is not installed (Debian package xvfb)" >&2; exit 1; }
fifo=$(mktemp -u /tmp/obscura-xvfb.XXXXXX); mkfifo "$fifo"
Xvfb -displayfd 3 -screen 0 1280x1024x24 -nolisten tcp 3>"$fifo" 2>/dev/null &
server=$!
read -r number <"$fifo"; rm -f "$fifo"
trap 'kill $server 2>/dev/null; wait $server 2>/dev/null' EXIT
[ -n "$number" ] || { echo "with-display.sh: Xvfb did not start" >&2; exit 1; }
DISPLAY=":$number" "$@"
