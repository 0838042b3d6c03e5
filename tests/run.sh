#!/usr/bin/env bash
# Every test of the project (the README's test command runs this through `npm test`).
set -uo pipefail
cd "$(dirname "$0")/.."
# tankseg-core and tankseg-synth must also build for the browser.
if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  echo "installing the wasm32-unknown-unknown target (once)…"
  rustup target add wasm32-unknown-unknown || exit 1
fi
if ! cargo clippy --version >/dev/null 2>&1; then
  echo "installing clippy (once)…"
  rustup component add clippy || exit 1
fi
# The labels LAS/LAZ are also read back by an independent reader, Python's laspy.
if ! python3 -c "import laspy, lazrs" 2>/dev/null; then
  echo "installing laspy (once)…"
  python3 -m pip install --quiet "laspy[lazrs]" || exit 1
fi
log=$(mktemp)
cargo test --release --workspace 2>&1 | tee "$log"
tests=${PIPESTATUS[0]}
cargo check --release --target wasm32-unknown-unknown -p tankseg-core -p tankseg-synth
wasm=$?
# The fuzz targets (not in the workspace: cargo fuzz builds them with nightly) must still build.
cargo check --release --manifest-path fuzz/Cargo.toml || wasm=1
# House rules: clippy clean, native and the browser's modules (warnings are errors).
cargo clippy --release --workspace --all-targets -- -D warnings
clippy=$?
RUSTFLAGS="-C target-feature=+simd128" cargo clippy --release --target wasm32-unknown-unknown \
  -p tankseg-viewer -p tankseg-page -p tankseg-wasm -p tankseg-panic -- -D warnings || clippy=1
passed=$(grep -oE 'test result: [A-Za-z]+\. [0-9]+ passed' "$log" | awk '{s += $4} END {print s + 0}')
failed=$(grep -oE 'test result: [A-Za-z]+\. [0-9]+ passed; [0-9]+ failed' "$log" | awk '{s += $6} END {print s + 0}')

# The browser app in headless Chromium: build it, then drive it with playwright-core.
browser=0
if bash scripts/build.sh; then
  [ -d node_modules/playwright-core ] || npm install --no-audit --no-fund
  # One file at a time: two Chromiums on two cores only make each other time out.
  node --test --test-concurrency=1 --test-reporter=tap tests/browser/ 2>&1 | tee "$log"
  browser=${PIPESTATUS[0]}
  passed=$((passed + $(grep -oE '^# pass [0-9]+' "$log" | awk '{print $3}' | tail -1)))
  failed=$((failed + $(grep -oE '^# fail [0-9]+' "$log" | awk '{print $3}' | tail -1)))
else
  echo "the browser app did not build"
  browser=1
  failed=$((failed + 1))
fi
rm -f "$log"
[ "$wasm" -eq 0 ] || { echo "the wasm32 build of tankseg-core / tankseg-synth, or the fuzz targets' build, failed"; failed=$((failed + 1)); }
[ "$clippy" -eq 0 ] || { echo "clippy found warnings (see above)"; failed=$((failed + 1)); }
echo "tests: $passed passed, $failed failed"
[ "$tests" -eq 0 ] && [ "$wasm" -eq 0 ] && [ "$clippy" -eq 0 ] && [ "$browser" -eq 0 ]
