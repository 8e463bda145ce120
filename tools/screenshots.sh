#!/usr/bin/env bash
# Screenshots of the app on every preset and every lesson step, under Xvfb:
#   tools/screenshots.sh [OUT_DIR] [WIDTHxHEIGHT]
# The window fits the screen (a first start), 1920x1080 by default; the classroom's sizes too:
#   tools/screenshots.sh assets/screenshots/1280x720 1280x720
# Needs: xvfb imagemagick (Debian packages) and a release build (cargo build --release).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-assets/screenshots}"
size="${2:-1920x1080}"
mkdir -p "$out"
display=":97"
# A lock left by an earlier run's server (killed before it removed it) keeps a new one from
# starting; the display is this script's own.
pgrep -f "Xvfb $display" >/dev/null || rm -f "/tmp/.X${display#:}-lock"
Xvfb "$display" -screen 0 "${size}x24" -nolisten tcp -noreset >/dev/null 2>&1 &
xvfb=$!
trap 'kill "$xvfb" 2>/dev/null || true; wait "$xvfb" 2>/dev/null || true' EXIT
sleep 1
runtime="$(mktemp -d)"
chmod 700 "$runtime"
# The pointer to the screen's top right corner, over no widget: Xvfb starts it in the middle of
# the screen, where egui would show the hover text of whatever lies under it (`-noreset` keeps the
# server, and the pointer where it is, from one app to the next).
DISPLAY="$display" python3 - "${size%x*}" <<'PY' || true
import ctypes, sys
x11 = ctypes.cdll.LoadLibrary("libX11.so.6")
x11.XOpenDisplay.restype = ctypes.c_void_p
x11.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
x11.XDefaultRootWindow.restype = ctypes.c_ulong
x11.XWarpPointer.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_ulong] + [ctypes.c_int] * 2 + [ctypes.c_uint] * 2 + [ctypes.c_int] * 2
x11.XFlush.argtypes = [ctypes.c_void_p]
display = x11.XOpenDisplay(None)
if display:
    x11.XWarpPointer(display, 0, x11.XDefaultRootWindow(display), 0, 0, 0, 0, int(sys.argv[1]) - 2, 1)
    x11.XFlush(display)
PY
shot() {
  local name="$1" seconds="$2"
  shift 2
  # A fresh data folder each time: nothing restored from an earlier run.
  local data
  data="$(mktemp -d)"
  DISPLAY="$display" XDG_RUNTIME_DIR="$runtime" XDG_DATA_HOME="$data" \
    target/release/nullscope "${command:-open}" "$@" >/dev/null 2>&1 &
  local app=$!
  sleep "$seconds"
  DISPLAY="$display" /usr/bin/import -window root "$out/$name.png"
  # 256 colours: a third of the size, and the flat UI loses nothing visible.
  /usr/bin/convert "$out/$name.png" -colors 256 "PNG8:$out/$name.png"
  kill "$app" 2>/dev/null || true
  wait "$app" 2>/dev/null || true
  rm -rf "$data"
}
for preset in smooth-cloud homogeneous step thin-spike overlapping loose-majorant non-bounding point-light; do
  shot "$preset" 9 "$preset"
done
shot "step-ratio-run-many" 8 step --method ratio --run-many
shot "non-bounding-weighted-delta" 8 non-bounding --method weighted-delta --run-many
shot "overlapping-animation" 12 overlapping --method overlapping
shot "decomposition-animation" 12 step --method decomposition
shot "rgb-cloud" 9 rgb-cloud
shot "rgb-cloud-spectral" 15.8 rgb-cloud --method spectral
shot "rgb-cloud-spectral-run-many" 10 rgb-cloud --method spectral --run-many
shot "point-light-pdfs" 10 point-light --method equiangular --run-many
shot "residual-non-bounding" 12 non-bounding --method delta --run-many
shot "replay" 11.6 assets/scenes/step.json --method delta --trace docs/examples/homework-trace.csv
shot "weight-strip-ratio" 10 step --method ratio --run-many
shot "thin-spike-zoom" 9 thin-spike --method ray-marching
for step in 1 2 3 4 5 6 7 8 9 10 11 12; do
  command=lesson shot "lesson-step-$step" 10 course --step "$step"
done
shot "compare" 45 step --compare
shot "sweep" 40 step --method ratio --sweep
shot "side-by-side" 15 step --side-by-side
shot "side-by-side-delta-ratio" 15 step --side-by-side delta-ratio
shot "renderer-ray" 8 assets/rays/density.csv --majorant assets/rays/segments.csv --method ratio
shot "volume" 8 assets/volumes/cloud.vol --ray -1,-1,-1:1,1,1 --method ratio
shot "volume-cost-map" 9 assets/volumes/cloud.vol --ray -1,-1,-1:1,1,1 --method ratio --cost-map
shot "unbiased-ray-marching" 9.5 smooth-cloud --method unbiased-ray-marching
shot "pseries-cumulative" 9 step --method pseries-cumulative
shot "presenter" 7 step --method ratio --presenter --zoom 1.5
shot "projector" 7 step --method ratio --presenter --high-contrast --zoom 1.5 --run-many
# The web build: tools/web-test.sh writes target/web-test/web-link.png (copied to web.png).
