#!/usr/bin/env bash
# The project's tests, in two tiers (the README's "Tests" says what each holds):
#   bash tests/run.sh        `npm test`, what CI runs: unit tests, the malformed corpus, bad input,
#                            formats, totality, the accuracy tanks, outlines, the conformance
#                            corpus, the wasm and fuzz builds, clippy, and the app and sharing in
#                            headless Chromium.
#   bash tests/run.sh full   `npm run test:full`, before calling an issue resolved: all of the
#                            above and the layouts, robustness, findings and sampled tests, the
#                            random-tank sweep, a minute of fuzzing per target, and `tankseg bench`
#                            and `npm run bench:browser` held to gates on time and peak memory.
# Every part runs even when one before it failed; the last line counts what passed and failed.
set -uo pipefail
cd "$(dirname "$0")/.."
tier=${1:-quick}
case "$tier" in quick | full) ;; *) echo "usage: bash tests/run.sh [full]" >&2; exit 2 ;; esac
start=$(date +%s)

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

passed=0
failed=0
problems=()
# Counts a part that is not a test runner's list of tests: one pass, or one failure named.
part() {
  if [ "$1" -eq 0 ]; then passed=$((passed + 1)); else failed=$((failed + 1)); problems+=("$2"); fi
}
log=$(mktemp)
trap 'rm -f "$log"' EXIT

# Rust: the `ci` profile (Cargo.toml) builds faster than release and runs as fast. The quick tier
# names its test binaries; the full tier runs them all, doc tests included.
if [ "$tier" = quick ]; then
  targets=(--lib --bins --test bad_input --test formats --test malformed --test totality
    --test accuracy --test outlines --test fleet --test batch
    --test compare)
else
  targets=()
fi
cargo test --profile ci --workspace --no-fail-fast "${targets[@]}" 2>&1 | tee "$log"
rust=${PIPESTATUS[0]}
n=$(grep -oE 'test result: [A-Za-z]+\. [0-9]+ passed' "$log" | awk '{s += $4} END {print s + 0}')
f=$(grep -oE 'test result: [A-Za-z]+\. [0-9]+ passed; [0-9]+ failed' "$log" | awk '{s += $6} END {print s + 0}')
passed=$((passed + n))
failed=$((failed + f))
# A binary that did not build, or exited past its bound (tests/bound.rs), reports no result line.
if [ "$rust" -ne 0 ] && [ "$f" -eq 0 ]; then part 1 "cargo test failed outside any test (see above)"; fi

cargo check --profile ci --target wasm32-unknown-unknown -p tankseg-core -p tankseg-synth
part $? "the wasm32 build of tankseg-core / tankseg-synth"

# Other projects' test files (PDAL, laspy, laz-perf, PCL, libE57Format, loaders.gl, …), read by
# `tankseg convert` as an independent reader read them (tests/conformance/README.md).
conformance=1
if cargo build --profile ci -p tankseg-cli --quiet; then
  python3 tests/conformance/check.py --cli target/ci/tankseg >"$log" 2>&1
  conformance=$?
  tail -25 "$log"
fi
part "$conformance" "conformance with other projects' files (tests/conformance)"
# The fuzz targets (not in the workspace: cargo fuzz builds them with nightly) must still build.
cargo check --release --manifest-path fuzz/Cargo.toml
part $? "the fuzz targets' build"
# House rules: clippy clean, native and the browser's modules (warnings are errors).
cargo clippy --profile ci --workspace --all-targets -- -D warnings
part $? "clippy (native)"
RUSTFLAGS="-C target-feature=+simd128" cargo clippy --profile ci --target wasm32-unknown-unknown \
  -p tankseg-viewer -p tankseg-page -p tankseg-wasm -p tankseg-panic -- -D warnings
part $? "clippy (wasm32)"

# The browser app in headless Chromium: build it, then drive it with playwright-core, against the
# CLI the tests above built.
export TANKSEG_CLI="$PWD/target/ci/tankseg"
if bash scripts/build.sh; then
  [ -d node_modules/playwright-core ] || npm install --no-audit --no-fund
  # One file at a time: two Chromiums on two cores only make each other time out. A test past
  # its bound (ten times what it takes here) fails rather than holding the run.
  node --test --test-concurrency=1 --test-timeout=300000 --test-reporter=tap \
    tests/browser/app.test.mjs tests/browser/share.test.mjs tests/browser/report.test.mjs tests/browser/view.test.mjs \
    tests/browser/survey.test.mjs 2>&1 | tee "$log"
  browser=${PIPESTATUS[0]}
  n=$(grep -oE '^# pass [0-9]+' "$log" | awk '{print $3}' | tail -1)
  f=$(grep -oE '^# fail [0-9]+' "$log" | awk '{print $3}' | tail -1)
  passed=$((passed + ${n:-0}))
  failed=$((failed + ${f:-0}))
  if [ "$browser" -ne 0 ] && [ "${f:-0}" -eq 0 ]; then part 1 "the browser tests failed outside any test"; fi
else
  part 1 "the browser app's build"
fi

if [ "$tier" = full ]; then
  # Speed and memory: the release build, as users get it. The gates are the README's figures
  # (10 M points: 6.9 s, 0.95 GB; the page 1.07x native, 920 MiB) with a noisy machine's margin.
  cargo build --release -p tankseg-cli
  part $? "the release CLI's build"
  TANKSEG_CLI="$PWD/target/release/tankseg" python3 tests/sweep.py 1 12
  part $? "the random-tank sweep (tests/sweep.py 1 12)"
  target/release/tankseg bench --runs 3 --max-seconds 9 --max-rss-gb 1.15
  part $? "tankseg bench within 9 s and 1.15 GB"
  TANKSEG_CLI="$PWD/target/release/tankseg" node tests/browser/bench.mjs --runs 3 \
    --max-ratio 1.25 --max-memory-mib 1100
  part $? "npm run bench:browser within 1.25x native and 1100 MiB"
  # A minute of fuzzing per target (cargo fuzz needs nightly; it is installed once).
  if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
    cargo install --locked cargo-fuzz
  fi
  for t in $(cargo +nightly fuzz list); do
    cargo +nightly fuzz run "$t" -- -max_total_time=60 -rss_limit_mb=4096 2>&1 | tail -3
    part "${PIPESTATUS[0]}" "fuzzing $t for a minute"
  done
fi

for p in "${problems[@]}"; do echo "failed: $p"; done
echo "tests ($tier): $passed passed, $failed failed in $(( ($(date +%s) - start) / 60 )) min"
[ "$failed" -eq 0 ]
