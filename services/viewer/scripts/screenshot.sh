#!/usr/bin/env bash
# Screenshot of the Rerun web viewer showing a sine run under the simulator with the default
# blueprint -> OUT.png (default ./viewer-sine.png; pass services/viewer/docs/viewer-sine.png to
# refresh the tracked one on purpose).
#
# Needs: the viewer `pip install rerun-sdk==0.36.3`, `apt-get update && apt-get install -y chromium`,
# python3 (stdlib only). The native viewer renders black under Xvfb on these machines; the web
# viewer in headless Chromium with SwiftShader works.
#
#   cargo build --release -p pneuservo      # first: the script builds nothing
#   services/viewer/scripts/screenshot.sh [OUT.png]
# Environment: WAIT (s, default 40), WEB_PORT (9090), GRPC_PORT (9876), CDP_PORT (9222),
#   TRAJECTORY (sine:0.15,0.1,0.5), CONTROLLER (lugre), KEEP_RRD (path to keep the .rrd),
#   WINDOW (s: open on the last WINDOW seconds of the run, e.g. 4 for the steady state; default:
#   the whole run), LIVE (1: a live run instead, `pneuservo up --viewer connect=...` streaming
#   into the web viewer while the page is open, so the views scroll with `viewer.window_s`;
#   DURATION s of run, default 120, under `chrt -f 5` when allowed).
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../../.." && pwd)
out=${1:-$PWD/viewer-sine.png}
wait_s=${WAIT:-40}
web_port=${WEB_PORT:-9090}
grpc_port=${GRPC_PORT:-9876}
cdp_port=${CDP_PORT:-9222}
trajectory=${TRAJECTORY:-sine:0.15,0.1,0.5}
controller=${CONTROLLER:-lugre}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$repo/target}

command -v rerun >/dev/null || { echo "no rerun on PATH: pip install rerun-sdk==0.36.3" >&2; exit 1; }
command -v chromium >/dev/null || { echo "no chromium on PATH: apt-get install -y chromium" >&2; exit 1; }

work=$(mktemp -d)
rerun_pid=""
chromium_pid=""
up_pid=""
cleanup() {
    # Both run in their own process group (setsid): the pip `rerun` is a wrapper around the real
    # binary, and chromium has helper processes.
    [ -n "$up_pid" ] && kill "$up_pid" 2>/dev/null || true
    [ -n "$chromium_pid" ] && kill -- "-$chromium_pid" 2>/dev/null || true
    [ -n "$rerun_pid" ] && kill -- "-$rerun_pid" 2>/dev/null || true
    wait 2>/dev/null || true
    rm -rf "$work"
}
trap cleanup EXIT

[ -x "$CARGO_TARGET_DIR/release/pneuservo" ] || {
    echo "no $CARGO_TARGET_DIR/release/pneuservo: build it first (cargo build --release -p pneuservo)" >&2
    exit 1
}
if [ "${LIVE:-0}" = 1 ]; then
    # 1-2. The web viewer serves gRPC; the process set streams a live run into it.
    setsid rerun --web-viewer --bind 127.0.0.1 --web-viewer-port "$web_port" --port "$grpc_port" --renderer webgl \
        >"$work/rerun.log" 2>&1 &
    rerun_pid=$!
    rt=()
    chrt -f 5 true 2>/dev/null && rt=(chrt -f 5)
    (cd "$repo" && "${rt[@]}" "$CARGO_TARGET_DIR/release/pneuservo" up --trajectory "$trajectory" --controller "$controller" \
        --duration "${DURATION:-120}" --viewer "connect=rerun+http://127.0.0.1:$grpc_port/proxy" >"$work/up.log" 2>&1) &
    up_pid=$!
else
    # 1. The recording: an offline run of the loop (`pneuservo sim --viewer save=...`), saved by the
    #    viewer bridge's Recorder with its entities, styling and default blueprint.
    window_args=()
    [ -n "${WINDOW:-}" ] && window_args=(--viewer-window "$WINDOW")
    "$CARGO_TARGET_DIR/release/pneuservo" sim --trajectory "$trajectory" --controller "$controller" \
        --viewer "save=$work/run.rrd" "${window_args[@]}"
    [ -n "${KEEP_RRD:-}" ] && cp "$work/run.rrd" "$KEEP_RRD"

    # 2. Serve it with the web viewer.
    setsid rerun --web-viewer --bind 127.0.0.1 --web-viewer-port "$web_port" --port "$grpc_port" --renderer webgl \
        "$work/run.rrd" >"$work/rerun.log" 2>&1 &
    rerun_pid=$!
fi
url=""
for _ in $(seq 1 60); do
    url=$(sed -n 's/.*connect at \(http[^ ]*\).*/\1/p' "$work/rerun.log" | head -n 1)
    [ -n "$url" ] && break
    sleep 0.5
done
[ -n "$url" ] || { cat "$work/rerun.log" >&2; echo "rerun did not start the web viewer" >&2; exit 1; }
url=${url//localhost/127.0.0.1}
echo "web viewer: $url" >&2

# 3. Headless Chromium on it, screenshot over the DevTools protocol after the wasm has loaded.
setsid chromium --headless --no-sandbox --disable-gpu --enable-unsafe-swiftshader --use-angle=swiftshader \
    --disable-background-networking --disable-component-update --disable-sync --no-first-run \
    --user-data-dir="$work/chromium" --window-size=1920,1080 --hide-scrollbars \
    --remote-debugging-address=127.0.0.1 --remote-debugging-port="$cdp_port" "$url" >"$work/chromium.log" 2>&1 &
chromium_pid=$!
mkdir -p "$(dirname "$out")"
python3 "$here/cdp_screenshot.py" --port "$cdp_port" --wait "$wait_s" --out "$out" --width 1920 --height 1080
echo "screenshot: $out" >&2
