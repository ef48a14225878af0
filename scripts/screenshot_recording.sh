#!/usr/bin/env bash
# Screenshot of a truckbench recording in the real Rerun viewer, on a machine without a display.
#
#   scripts/screenshot_recording.sh FILE.rrd OUT.png [TIME_S]
#
# Opens FILE.rrd in a headless viewer (software Vulkan), waits until the whole file has loaded,
# pauses at TIME_S on the sim_time timeline (default: the end of the run) and saves the window to
# OUT.png. The viewer is driven through `rerun viewer-mcp` (the viewer's own control protocol:
# viewer_state, set_time, screenshot), spoken over its stdin/stdout.
# Window size: TRUCKBENCH_SCREENSHOT_SIZE (default 1600x1000); viewer port:
# TRUCKBENCH_SCREENSHOT_PORT (default 9877).
#
# Prerequisites (not in CI: they are system packages):
#   pip install rerun-sdk==0.36.3                      # the viewer (`rerun`)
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
time_s=${3:-end}
if [[ $time_s != end ]] && ! [[ $time_s =~ ^[0-9]+([.][0-9]+)?$ ]]; then
    echo "error: TIME_S must be a time in seconds like 12 or 12.5, got '$time_s'" >&2
    exit 2
fi
size=${TRUCKBENCH_SCREENSHOT_SIZE:-1600x1000}
port=${TRUCKBENCH_SCREENSHOT_PORT:-9877}

[[ -f $rrd ]] || { echo "error: no recording at $rrd" >&2; exit 2; }
command -v rerun >/dev/null || {
    echo "error: no 'rerun' viewer on PATH; install it with: pip install rerun-sdk==0.36.3" >&2
    exit 3
}
# awk reads all of it: `head` would close the pipe early and, under pipefail, end the script.
version=$(rerun --version 2>/dev/null | awk 'NR == 1 {print $2}')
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

python3 - "$port" "$out_abs" "$viewer" "$log" "$time_s" <<'EOF'
import json, os, socket, subprocess, sys, time

port, out, viewer, log, time_s = sys.argv[1:6]
port, viewer = int(port), int(viewer)
TIMELINE = "sim_time"


def fail(message):
    sys.exit(f"error: {message}; the viewer's log:\n" + open(log).read()[-3000:])


deadline = time.monotonic() + 60
while True:
    try:
        socket.create_connection(("127.0.0.1", port), timeout=1).close()
        break
    except OSError:
        if not os.path.exists(f"/proc/{viewer}") or time.monotonic() > deadline:
            fail("the viewer did not start")
        time.sleep(0.2)

mcp = subprocess.Popen(["rerun", "viewer-mcp"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                       stderr=subprocess.DEVNULL, text=True)
next_id = 0


def rpc(method, params, notify=False):
    global next_id
    message = {"jsonrpc": "2.0", "method": method, "params": params}
    if not notify:
        next_id += 1
        message["id"] = next_id
    mcp.stdin.write(json.dumps(message) + "\n")
    mcp.stdin.flush()
    while not notify:
        line = mcp.stdout.readline()
        if not line:
            fail(f"rerun viewer-mcp quit during {method}")
        reply = json.loads(line)
        if reply.get("id") == next_id:
            if "error" in reply:
                fail(f"{method}: {reply['error']}")
            return reply["result"]


def tool(name, **arguments):
    result = rpc("tools/call", {"name": name, "arguments": arguments})
    text = "".join(c.get("text", "") for c in result.get("content", []) if c["type"] == "text")
    if result.get("isError"):
        fail(f"viewer-mcp {name}: {text}")
    return text


rpc("initialize", {"protocolVersion": "2025-03-26", "capabilities": {},
                   "clientInfo": {"name": "screenshot_recording", "version": "1"}})
rpc("notifications/initialized", {}, notify=True)
tool("connect", endpoint=f"http://127.0.0.1:{port}")


def sim_time_range():
    state = json.loads(tool("viewer_state"))
    for recording in state.get("recordings", []):
        for timeline in recording.get("timelines", []):
            if timeline["timeline"] == TIMELINE:
                return timeline["min"], timeline["max"]
    return None


# Loaded once the timeline's end has stopped moving (a 30 MB file takes a few seconds).
last, steady, deadline = None, 0, time.monotonic() + 120
while steady < 3:
    if time.monotonic() > deadline:
        fail(f"the recording did not finish loading ({TIMELINE} range {last})")
    time.sleep(1.0)
    current = sim_time_range()
    steady = steady + 1 if current is not None and current == last else 0
    last = current
lo_ns, hi_ns = last
if time_s == "end":
    at_ns = hi_ns
else:
    at_ns = round(float(time_s) * 1e9)
    if not lo_ns <= at_ns <= hi_ns:
        sys.exit(f"error: TIME_S {time_s} is outside the run ({lo_ns / 1e9:g}–{hi_ns / 1e9:g} s)")
tool("set_time", timeline=TIMELINE, time=at_ns, play=False)
# Frames for the views to settle on the new time and for load notifications to fade.
tool("wait_for", min_steps=60, timeout_secs=60)
tool("screenshot", save_path=out)
mcp.stdin.close()
mcp.wait(timeout=10)
if not (os.path.exists(out) and os.path.getsize(out) > 0):
    fail(f"the viewer wrote no screenshot to {out}")
EOF
echo "$out"
