#!/usr/bin/env bash
# The browser test of the web build. It builds dist/ (with trunk when it is installed, else with
# cargo and wasm-bindgen, which make the same site), serves it on 127.0.0.1, loads it in headless
# Chromium, and checks:
#   1. the app started: the page's title, which the app sets, names the default scene, and a
#      screenshot of the page is not blank;
#   2. a `#scene=` link made by `nullscope link` restores its scene and method: the title names
#      them;
#   3. the state is kept in the page's local storage: the plain address, opened again in the same
#      browser profile, comes back on the link's scene and method.
# It prints the size of the .wasm, raw and gzipped, and how long each part took.
#
# Needs: the wasm32-unknown-unknown target, trunk or wasm-bindgen-cli (the version of the
# wasm-bindgen crate in Cargo.lock), chromium, python3. ImageMagick's `convert`, when present,
# counts the screenshot's colours.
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
    echo "== cargo build --release --target wasm32-unknown-unknown, then wasm-bindgen (no trunk)"
    cargo build --release --target wasm32-unknown-unknown -p nullscope
    rm -rf dist && mkdir -p dist
    wasm-bindgen --target web --no-typescript --out-dir dist \
      target/wasm32-unknown-unknown/release/nullscope.wasm
    # trunk's link becomes the module script that trunk would write.
    sed 's|<link data-trunk rel="rust"[^>]*>|<script type="module">import init from "./nullscope.js"; init();</script>|' \
      index.html > dist/index.html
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
echo "PASS: the web build starts, restores a link and keeps its state ($(elapsed) in all)"
