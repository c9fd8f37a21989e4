#!/bin/sh
# Run a command that renders through ParaView's X-only OpenGL (pvpython, pvbatch,
# paraview, pvserver, also under mpiexec): as is when DISPLAY is set, else inside Xvfb.
# ParaView 5.11 of Debian has neither EGL nor OSMesa, so these tests keep an X server
# even where the rest of the suite renders headless.
if [ -n "${DISPLAY:-}" ]; then
  exec "$@"
fi
if ! command -v xvfb-run >/dev/null 2>&1; then
  echo "FAILED: DISPLAY is unset and xvfb-run is missing (apt-get install xvfb xauth)" >&2
  exit 1
fi
exec xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" "$@"
