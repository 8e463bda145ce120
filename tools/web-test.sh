#!/usr/bin/env bash
# The browser test of the web build. It builds dist/ (with trunk when it is installed, else with
# cargo and wasm-bindgen, which make the same site), serves it on 127.0.0.1, loads it in headless
# Chromium, and checks:
#   1. the app started: the page's title, which the app sets, names the default scene, and a
#      screenshot of the page is not blank;
#   2. a `#scene=` link made by `nullscope link` restores its scene and method: the title names
#      them;
#   3. the state is kept in the page's local storage: the plain address, opened again in the same
#      browser profile, comes back on the link's scene and method;
#   4. the walks run in the page's Web Workers and give `nullscope run`'s estimate: a link with
#      `&walks=N` runs N walks, and the title gives their estimate, the same bits as native for
#      ratio tracking, within a few ulps for next-flight ratio tracking (the platform's exp);
#   5. a lesson's step opened by the page's address (`#lesson=course&step=5&walks=100000`) runs
#      as in the native app: the step's task is done, and its walks give native's estimate;
#   6. the page's bench (`#bench`) runs `nullscope bench`'s web scenarios in its workers; their
#      figures go to target/web-test/bench.txt, beside native ones when a release build is there.
# It prints the size of the .wasm, raw and gzipped, and how long each part took.
#
# Needs: the wasm32-unknown-unknown target, trunk or wasm-bindgen-cli (the version of the
# wasm-bindgen crate in Cargo.lock; binaryen's wasm-opt only where index.html asks for it),
# chromium, python3, and for the workers' check Xvfb and
# xwininfo (Debian's xvfb and x11-utils). ImageMagick's `convert`, when present, counts the
# screenshot's colours.
#
#   tools/web-test.sh                    build, serve and test
#   NULLSCOPE_WEB_SKIP_BUILD=1 tools/web-test.sh   test the dist/ that is there
#   NULLSCOPE_WEB_BUILDER=cargo tools/web-test.sh   build with cargo and wasm-bindgen (as CI does)
set -euo pipefail
cd "$(dirname "$0")/.."

port="${NULLSCOPE_WEB_PORT:-8765}"
out="${NULLSCOPE_WEB_OUT:-target/web-test}"
mkdir -p "$out"
: >"$out/chromium.log"
started=$(date +%s)
elapsed() { echo "$(( $(date +%s) - started )) s"; }

if [ "${NULLSCOPE_WEB_SKIP_BUILD:-0}" != 1 ]; then
  rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown \
    || rustup target add wasm32-unknown-unknown
  if command -v trunk >/dev/null 2>&1 && [ "${NULLSCOPE_WEB_BUILDER:-trunk}" = trunk ]; then
    echo "== trunk build --release"
    trunk build --release --offline
  else
    echo "== cargo build --profile web --target wasm32-unknown-unknown, then wasm-bindgen (no trunk)"
    cargo build --profile web --target wasm32-unknown-unknown -p nullscope
    rm -rf dist && mkdir -p dist
    # The name section goes: a tenth of the download, and only the console's stack traces use it.
    wasm-bindgen --target web --no-typescript --remove-name-section --remove-producers-section \
      --out-dir dist target/wasm32-unknown-unknown/web/nullscope.wasm
    # What trunk's data-wasm-opt does (index.html), at the same level; "0" runs none.
    level=$(sed -n 's|.*data-wasm-opt="\([^"]*\)".*|\1|p' index.html | head -n 1)
    if [ "${level:-0}" != 0 ]; then
      # binaryen's wasm-opt, 116 or newer: Debian 12's 108 leaves a module whose table of
      # JavaScript values (wasm-bindgen's externref table) the browser refuses at start.
      wasm_opt_version=$(wasm-opt --version 2>/dev/null | sed -n 's/^wasm-opt version \([0-9]*\).*/\1/p')
      if [ "${wasm_opt_version:-0}" -lt 116 ]; then
        echo "FAIL: wasm-opt ${wasm_opt_version:-missing} is too old or missing; binaryen 116 or newer is needed" >&2
        echo "      (npm install --prefix ~/.cache/nullscope-binaryen binaryen@132.0.0, then put its node_modules/.bin on PATH)" >&2
        exit 1
      fi
      wasm-opt "-O${level}" --strip-debug --strip-producers -o dist/nullscope_bg.opt.wasm \
        dist/nullscope_bg.wasm
      mv dist/nullscope_bg.opt.wasm dist/nullscope_bg.wasm
    fi
    # trunk's link becomes the module script that trunk would write.
    sed 's|<link data-trunk rel="rust"[^>]*>|<script type="module">import init from "./nullscope.js"; init();</script>|' \
      index.html > dist/index.html
    cp worker.js dist/
  fi
  echo "built dist/ after $(elapsed)"
fi

wasm=$(find dist -maxdepth 1 -name '*.wasm' | head -n 1)
[ -n "$wasm" ] || { echo "no .wasm in dist/" >&2; exit 1; }
raw=$(stat -c %s "$wasm")
gzipped=$(gzip -9 -c "$wasm" | wc -c)
echo "wasm: $wasm: $raw bytes raw ($((raw / 1048576)) MiB), $gzipped bytes gzipped ($((gzipped / 1048576)) MiB)"

python3 -m http.server --bind 127.0.0.1 "$port" --directory dist >"$out/server.log" 2>&1 &
server=$!
trap 'kill "$server" 2>/dev/null || true' EXIT
for _ in $(seq 50); do
  python3 -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:$port/')" 2>/dev/null && break
  sleep 0.1
done

chromium_bin=$(command -v chromium || command -v chromium-browser || command -v google-chrome || true)
[ -n "$chromium_bin" ] || { echo "no chromium to test in" >&2; exit 1; }
# One headless page in the browser profile $1: $2 what to do (--dump-dom or --screenshot=FILE),
# $3 the address, $4 the page's virtual time in ms (default 5000; the save needs more). A page
# normally takes 4-15 s here, but one in a few dozen runs for a minute or more (seen in CI: a
# screenshot still running after 120 s), so each page gets three tries of at most 100 s (and a
# kill 10 s later, should chromium not stop). What the page printed (the DOM) is passed on only
# from the try that ended; after three failed tries the test fails with the end of chromium's log.
page_in() {
  local try rc printed
  printed=$(mktemp)
  for try in 1 2 3; do
    rc=0
    timeout -k 10 100 "$chromium_bin" --headless --no-sandbox --disable-gpu \
      --enable-unsafe-swiftshader --disable-quic --no-first-run --disable-background-networking \
      --disable-component-update --disable-sync --user-data-dir="$1" --window-size=1280,800 \
      --virtual-time-budget="${4:-${NULLSCOPE_WEB_BUDGET_MS:-5000}}" "$2" "$3" \
      >"$printed" 2>>"$out/chromium.log" || rc=$?
    if [ "$rc" = 0 ]; then
      cat "$printed"
      rm -f "$printed"
      return 0
    fi
    echo "chromium $2 $3: try $try of 3 ended with exit code $rc after $(elapsed) in all" >&2
  done
  rm -f "$printed"
  echo "FAIL: chromium did not finish the page in three tries; the end of its log:" >&2
  { grep -av 'dbus' "$out/chromium.log" || true; } | tail -n 20 >&2
  return 1
}
# The same in a fresh profile (nothing saved).
page() {
  local profile rc=0
  profile=$(mktemp -d)
  page_in "$profile" "$1" "$2" || rc=$?
  rm -rf "$profile"
  return "$rc"
}
title_of() { sed -n 's|.*<title>\(.*\)</title>.*|\1|p' | head -n 1; }

echo "== 1. the app starts"
title=$(page --dump-dom "http://127.0.0.1:$port/" | title_of)
echo "title: $title"
case "$title" in
  "nullscope: "*", "*) ;;
  *) echo "FAIL: the app did not start (the page's title is still \"$title\")" >&2; exit 1 ;;
esac
page --screenshot="$PWD/$out/web.png" "http://127.0.0.1:$port/" >/dev/null
[ -s "$out/web.png" ] || { echo "FAIL: no screenshot" >&2; exit 1; }
if command -v /usr/bin/convert >/dev/null 2>&1; then
  colours=$(/usr/bin/convert "$out/web.png" -format %k info:)
  echo "screenshot $out/web.png: $colours colours"
  [ "$colours" -ge 64 ] || { echo "FAIL: the screenshot is blank ($colours colours)" >&2; exit 1; }
fi
echo "started after $(elapsed)"

echo "== 2. a #scene= link restores its scene and method"
if [ -x target/debug/nullscope ]; then bin=target/debug/nullscope
elif [ -x target/release/nullscope ]; then bin=target/release/nullscope
else cargo build -q --bin nullscope; bin=target/debug/nullscope; fi
link=$("$bin" link step --method ratio --base "http://127.0.0.1:$port/")
title=$(page --dump-dom "$link" | title_of)
echo "title: $title"
if [ "$title" != "nullscope: Step over fog, ratio" ]; then
  echo "FAIL: the link did not restore its scene and method (title \"$title\")" >&2
  exit 1
fi
page --screenshot="$PWD/$out/web-link.png" "$link" >/dev/null

echo "== 3. the state is kept in the page's local storage"
# The link's page runs past the app's 10 s save; the plain address, opened again in the same
# browser profile, then restores that scene and method.
profile=$(mktemp -d)
page_in "$profile" --dump-dom "$link" 20000 >/dev/null
title=$(page_in "$profile" --dump-dom "http://127.0.0.1:$port/" | title_of)
rm -rf "$profile"
echo "title: $title"
if [ "$title" != "nullscope: Step over fog, ratio" ]; then
  echo "FAIL: the saved state was not restored (title \"$title\")" >&2
  exit 1
fi
echo "== 4. the walks run in Web Workers and give the command line's numbers"
# A link with `&walks=N` runs exactly N walks (seed 1) in the page's workers and puts their
# estimate in the title. Ratio tracking uses only the core's own arithmetic: the same bits as
# `nullscope run`. A method that calls the platform's exp (next-flight ratio tracking, through
# the majorant's transmittance) may differ in its last bits between wasm and native: a few ulps.
# Headless Chromium's virtual time does not wait for Web Workers, so these pages run in a
# headful Chromium on a virtual display (Xvfb) for real time, and the test reads the window's
# title (xwininfo, of x11-utils) until it gives the estimate, at most 90 s.
# The title of page $1 in a headful Chromium, once it matches the shell pattern $2, or when $3
# seconds (default 90) have passed.
windowed_title() {
  local display=":${NULLSCOPE_WEB_DISPLAY:-93}" profile xvfb browser title="" _
  profile=$(mktemp -d)
  rm -f "/tmp/.X${display#:}-lock"
  Xvfb "$display" -screen 0 1280x800x24 -nolisten tcp >/dev/null 2>&1 &
  xvfb=$!
  sleep 1
  DISPLAY="$display" "$chromium_bin" --no-sandbox --disable-gpu --enable-unsafe-swiftshader \
    --disable-quic --no-first-run --disable-background-networking --disable-component-update \
    --disable-sync --user-data-dir="$profile" --window-size=1280,800 "$1" \
    >/dev/null 2>>"$out/chromium.log" &
  browser=$!
  for _ in $(seq "${3:-90}"); do
    sleep 1
    title=$(DISPLAY="$display" xwininfo -root -tree 2>/dev/null \
      | sed -n 's|.*"\(nullscope[^"]*\) - Chromium".*|\1|p' | head -n 1)
    # shellcheck disable=SC2254
    case "$title" in $2) break ;; esac
  done
  kill "$browser" 2>/dev/null || true
  wait "$browser" 2>/dev/null || true
  kill "$xvfb" 2>/dev/null || true
  wait "$xvfb" 2>/dev/null || true
  rm -rf "$profile"
  printf '%s\n' "$title"
}
# The estimate of `nullscope run` on step.json with method $2 and $3 walks (seed 1), against the
# one in the title of page $1 (which runs as many walks), at most $4 ulps apart.
estimate_as_native() {
  local url="$1" method="$2" walks="$3" ulps="$4" title web native
  title=$(windowed_title "$url" "* walks: *")
  echo "title: $title"
  web=$(printf '%s\n' "$title" | sed -n "s|.* · $walks walks: \(.*\)$|\1|p")
  [ -n "$web" ] || { echo "FAIL: $method: the page did not finish $walks walks in its workers" >&2; return 1; }
  native=$("$bin" run assets/scenes/step.json --method "$method" --walks "$walks" --seed 1 --json \
    | python3 -c 'import json, sys; print(repr(json.load(sys.stdin)["transmittance"]["estimate"]))')
  python3 - "$method" "$web" "$native" "$ulps" <<'PY'
import struct, sys
method, web, native, ulps = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
bits = lambda x: struct.unpack("<q", struct.pack("<d", x))[0]
apart = abs(bits(web) - bits(native))
kind = "the same bits" if ulps == 0 else f"within {ulps} ulps"
print(f"{method}: browser {web!r}, native {native!r}: {apart} ulps apart (expected: {kind})")
sys.exit(0 if apart <= ulps else 1)
PY
}
same_as_native() {
  local link
  link=$("$bin" link step --method "$1" --base "http://127.0.0.1:$port/")
  estimate_as_native "$link&walks=$2" "$1" "$2" "$3"
}
same_as_native ratio 40000 0 || { echo "FAIL: ratio tracking in the browser is not native's, bit for bit" >&2; exit 1; }
same_as_native next-flight-ratio 40000 16 || { echo "FAIL: next-flight ratio tracking in the browser is more than a few ulps from native" >&2; exit 1; }

echo "== 5. a lesson runs in the browser as in the native app"
# Step 5 of the course (`nullscope lesson course --step 5`): delta tracking on the step preset,
# done once 100 000 walks have run. The page opened at the step with `&walks=100000` shows the
# step, the task done, and the walks' estimate, the same bits as `nullscope run`'s.
lesson_url="http://127.0.0.1:$port/#lesson=course&step=5&walks=100000"
lesson_title=$(estimate_as_native "$lesson_url" delta 100000 0) \
  || { printf '%s\n' "$lesson_title"; echo "FAIL: the lesson's walks in the browser are not native's" >&2; exit 1; }
printf '%s\n' "$lesson_title"
case "$lesson_title" in
  *"· lesson step 5 of "*", done · "*"100000 walks: "*) ;;
  *) echo "FAIL: the lesson's step 5 did not open, or its task is not done" >&2; exit 1 ;;
esac

echo "== 6. the browser's bench (#bench), beside native's"
# The page runs the scenarios of `nullscope bench` that it names in its workers and puts their
# figures in its title. Native figures of the same scenarios come from `nullscope bench`, when a
# release build of it is there (a debug build's figures mean nothing): same machine, same run.
title=$(windowed_title "http://127.0.0.1:$port/#bench" "nullscope bench: [df]*" 150)
echo "title: $title"
case "$title" in
  "nullscope bench: done"*) ;;
  *) echo "FAIL: the bench did not finish in the browser (title \"$title\")" >&2; exit 1 ;;
esac
# The app itself, accumulating: 20 million walks of delta tracking on the smooth cloud, the frames
# drawn meanwhile (the title gives their mean and largest time) and the walks per second in all.
cloud_link=$("$bin" link smooth-cloud --method delta --base "http://127.0.0.1:$port/")
app_title=$(windowed_title "$cloud_link&walks=20000000" "* walks: *" 120)
echo "title: $app_title"
case "$app_title" in
  *" · frames "*" M walks/s · 20000000 walks: "*) ;;
  *) echo "FAIL: the app did not finish 20 000 000 walks in its workers (title \"$app_title\")" >&2; exit 1 ;;
esac
native_bin=""
[ -x target/release/nullscope ] && native_bin=target/release/nullscope
chromium_version=$("$chromium_bin" --version 2>/dev/null | head -n 1)
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n 1)
python3 - "$title" "$native_bin" "$raw" "$gzipped" "$chromium_version" "$cpu" "$(nproc)" "$app_title" <<'PY' | tee "$out/bench.txt"
import json, re, subprocess, sys
title, native_bin, raw, gzipped, browser, cpu, cores, app_title = sys.argv[1:9]
parts = [part.strip() for part in title.split("|")]
workers, first_frame = parts[1], parts[2]
rows = []
for part in parts[3:]:
    name, per_worker, in_all = part.rsplit(" ", 2)
    rows.append((name, float(per_worker), float(in_all)))
print(f"machine: {cpu}, {cores} cores; browser: {browser}, {workers}")
print(f"wasm: {int(raw)} bytes raw, {int(gzipped)} bytes gzipped ({int(gzipped) / 1048576:.2f} MiB)")
print(f"the bench page's {first_frame} after the page's start")
header = f"{'scenario':<26} {'browser/worker':>15} {'browser in all':>15}"
if native_bin:
    header += f" {'native 1 core':>14} {'per core':>9}"
print(header + "   (M walks/s)")
for name, per_worker, in_all in rows:
    line = f"{name:<26} {per_worker:>15.3f} {in_all:>15.3f}"
    if native_bin:
        report = json.loads(subprocess.run([native_bin, "bench", "--filter", name, "--json"],
                                           check=True, capture_output=True, text=True).stdout)
        figure = next(figure for figure in report["figures"] if figure["name"] == name)
        native = figure["walks_per_second"] / 1e6
        line += f" {native:>14.3f} {per_worker / native:>9.2f}"
    print(line)
if not native_bin:
    print("(no target/release/nullscope: native figures left out; cargo build --release gives them)")
app = re.search(r"frames ([0-9.]+) ms, at most ([0-9.]+) \(([0-9]+)\) · ([0-9.]+) M walks/s", app_title)
print(f"the app, smooth cloud, delta, 20 000 000 walks: {app.group(4)} M walks/s in all; "
      f"{app.group(3)} frames meanwhile, {app.group(1)} ms each on average, at most {app.group(2)} ms")
PY

echo "PASS: the web build starts, restores a link, keeps its state, runs native's walks in its workers and its bench ($(elapsed) in all)"
