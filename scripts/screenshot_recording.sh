#!/usr/bin/env bash
# Screenshot of a truckbench recording in the real Rerun viewer, on a machine without a display.
#
#   scripts/screenshot_recording.sh FILE.rrd OUT.png [TIME_S]
#
# Opens FILE.rrd in a headless viewer (software Vulkan), lets it load for a few seconds and saves
# the whole window to OUT.png at whatever time the viewer stands on then. Seen here: the end of
# the 2 MB lane change and 7 MB figure-eight runs (the viewer follows the data), about 15 s into
# the 30 MB Cabbage Hill run (it plays that one from the start); the time bar in the picture
# says which.
# TIME_S (a time inside the run) is refused: the headless viewer of 0.36.3 cannot be told a time,
# and cutting the file at TIME_S with `rerun rrd split` re-chunks static data component by
# component, which breaks the camera and body transforms (the views then show only the road).
# Window size: TRUCKBENCH_SCREENSHOT_SIZE (default 1600x1000); viewer port:
# TRUCKBENCH_SCREENSHOT_PORT (default 9877).
#
# Prerequisites (not in CI: they are system packages):
#   pip install rerun-sdk==0.36.3                      # the viewer (`rerun`) and its Python client
#   apt-get install mesa-vulkan-drivers libvulkan1     # lavapipe, a CPU Vulkan driver
# Vulkan (lavapipe) works; software OpenGL was reported not to.
set -euo pipefail

usage() {
    echo "usage: $0 FILE.rrd OUT.png [TIME_S]" >&2
    exit 2
}
[[ $# -ge 2 && $# -le 3 ]] || usage
rrd=$1
out=$2
if [[ $# -eq 3 ]]; then
    echo "error: TIME_S ($3) is not supported: the headless Rerun 0.36.3 viewer cannot be told a" \
        "time (see the comment at the top of $0)" >&2
    exit 2
fi
size=${TRUCKBENCH_SCREENSHOT_SIZE:-1600x1000}
port=${TRUCKBENCH_SCREENSHOT_PORT:-9877}

[[ -f $rrd ]] || { echo "error: no recording at $rrd" >&2; exit 2; }
command -v rerun >/dev/null || {
    echo "error: no 'rerun' viewer on PATH; install it with: pip install rerun-sdk==0.36.3" >&2
    exit 3
}
python3 -c 'import rerun.experimental' 2>/dev/null || {
    echo "error: python3 cannot import rerun; install it with: pip install rerun-sdk==0.36.3" >&2
    exit 3
}
version=$(rerun --version 2>/dev/null | head -n 1 | awk '{print $2}')
[[ $version == 0.36.3 ]] || echo "warning: rerun $version; the recordings are written for 0.36.3" >&2
if ! ls /usr/share/vulkan/icd.d/lvp_icd.*.json >/dev/null 2>&1; then
    echo "error: no lavapipe Vulkan driver (/usr/share/vulkan/icd.d/lvp_icd.*.json);" \
        "install it with: apt-get install mesa-vulkan-drivers libvulkan1" >&2
    exit 3
fi

if python3 -c "import socket,sys; socket.create_connection(('127.0.0.1', int(sys.argv[1])), timeout=1)" "$port" 2>/dev/null; then
    echo "error: port $port is taken (another viewer?); set TRUCKBENCH_SCREENSHOT_PORT" >&2
    exit 3
fi

out_abs=$(cd "$(dirname "$out")" && pwd)/$(basename "$out")
rm -f "$out_abs"
log=$(mktemp)
# `rerun` is often a wrapper that starts the viewer as a child: run it in a session of its own and
# end that whole process group, so no viewer outlives the script (and keeps the port).
setsid rerun "$rrd" --headless --renderer vulkan --window-size "$size" --port "$port" \
    --hide-welcome-screen >"$log" 2>&1 &
viewer=$!
trap 'kill -- -"$viewer" 2>/dev/null || true; wait "$viewer" 2>/dev/null || true; rm -f "$log"' EXIT

python3 - "$port" "$out_abs" "$viewer" "$log" <<'EOF'
import os, socket, sys, time

port, out, viewer, log = int(sys.argv[1]), sys.argv[2], int(sys.argv[3]), sys.argv[4]
# Loading a 30 MB recording takes a few seconds on two cores; notifications fade by then too.
SETTLE_S = 8.0
deadline = time.monotonic() + 60
while True:
    try:
        socket.create_connection(("127.0.0.1", port), timeout=1).close()
        break
    except OSError:
        alive = os.path.exists(f"/proc/{viewer}")
        if not alive or time.monotonic() > deadline:
            sys.exit("error: the viewer did not start; its log:\n" + open(log).read()[-3000:])
        time.sleep(0.2)
time.sleep(SETTLE_S)
from rerun.experimental import ViewerClient

ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy").save_screenshot(out)
for _ in range(100):  # the viewer writes the file on its next frame
    if os.path.exists(out) and os.path.getsize(out) > 0:
        time.sleep(0.5)
        break
    time.sleep(0.1)
else:
    sys.exit(f"error: the viewer wrote no screenshot to {out}")
EOF
echo "$out"
