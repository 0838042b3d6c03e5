#!/usr/bin/env bash
# Every test of the project (the README's test command runs this through `npm test`).
set -euo pipefail
cd "$(dirname "$0")/.."
# tankseg-core and tankseg-synth must also build for the browser.
if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  echo "installing the wasm32-unknown-unknown target (once)…"
  rustup target add wasm32-unknown-unknown
fi
cargo test --release --workspace
cargo check --release --target wasm32-unknown-unknown -p tankseg-core -p tankseg-synth
