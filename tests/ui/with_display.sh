#!/bin/sh
# Runs a GUI test on the current display, or under Xvfb when there is none.
if [ -n "$DISPLAY" ]; then exec "$@"; fi
exec xvfb-run -a -s "-screen 0 1600x1000x24" "$@"
