#!/usr/bin/env bash
# Builds the browser app into dist/ (a static site any host can serve):
#   dist/pkg/threads  compute module, threaded (nightly, atomics, shared memory, wasm-bindgen-rayon)
#   dist/pkg/single   the same compute module on one thread (stable), for pages without isolation
#   dist/pkg/page     the page module: the 3D view (three-d), tables and files (stable, main thread)
# On a fresh machine it first installs what it needs: the wasm targets, rust-src for nightly, and
# the wasm-bindgen CLI matching Cargo.lock (cached in tools/, ignored by git).
set -euo pipefail
cd "$(dirname "$0")/.."
say() { echo "[build] $*" >&2; }

for tc in stable nightly; do
  if ! rustup +$tc target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
    say "installing the wasm32-unknown-unknown target for $tc (once)…"
    rustup target add wasm32-unknown-unknown --toolchain $tc
  fi
done
if ! rustup +nightly component list --installed 2>/dev/null | grep -q '^rust-src'; then
  say "installing rust-src for nightly (once; the threaded build rebuilds std with atomics)…"
  rustup component add rust-src --toolchain nightly
fi
say "nightly is $(rustc +nightly -V)"

version=$(awk '/^name = "wasm-bindgen"$/ {getline; gsub(/version = |"/, ""); print; exit}' Cargo.lock)
bindgen="tools/wasm-bindgen-$version/bin/wasm-bindgen"
if [ ! -x "$bindgen" ]; then
  say "installing wasm-bindgen-cli $version into tools/ (once, about 3 minutes)…"
  cargo install wasm-bindgen-cli --version "$version" --root "tools/wasm-bindgen-$version"
fi

# Debug info is of no use in the page and triples link time.
export CARGO_PROFILE_RELEASE_DEBUG=0
# 128-bit SIMD (every current browser has it): glam's Vec4, which the neighbour search's inner
# loops use, becomes one wasm SIMD register instead of four scalars.
simd_flags="-C target-feature=+simd128"
say "building the page module and the one-thread compute module (stable)…"
RUSTFLAGS="$simd_flags" cargo build --release --target wasm32-unknown-unknown -p tankseg-page -p tankseg-wasm

say "building the threaded compute module (nightly)…"
# The link arguments make the memory shared and importable, and export the TLS symbols
# wasm-bindgen needs for threads; 4 GiB (the wasm32 maximum) so 10 M points fit with their index.
threads_flags="$simd_flags -C target-feature=+atomics,+bulk-memory,+mutable-globals \
 -C link-arg=--shared-memory -C link-arg=--import-memory -C link-arg=--max-memory=4294967296 \
 -C link-arg=--export=__wasm_init_tls -C link-arg=--export=__tls_size \
 -C link-arg=--export=__tls_align -C link-arg=--export=__tls_base"
RUSTFLAGS="$threads_flags" cargo +nightly build --release --target wasm32-unknown-unknown \
  -p tankseg-wasm --features threads -Z build-std=panic_abort,std --target-dir target/wasm-threads

say "generating the JS bindings…"
rm -rf dist && mkdir -p dist/pkg
"$bindgen" --target web --remove-name-section --out-dir dist/pkg/single target/wasm32-unknown-unknown/release/tankseg_wasm.wasm
"$bindgen" --target web --remove-name-section --out-dir dist/pkg/page target/wasm32-unknown-unknown/release/tankseg_page.wasm
"$bindgen" --target web --remove-name-section --out-dir dist/pkg/threads target/wasm-threads/wasm32-unknown-unknown/release/tankseg_wasm.wasm
grep -q 'shared: *true' dist/pkg/threads/tankseg_wasm.js \
  || { say "the threaded module has no shared memory: check the link arguments"; exit 1; }
cp index.html manifest.webmanifest dist/
cp -r web dist/web
rm dist/web/sw.js
# The page's own modules in the order the standalone report loads them (web/share.js): app.js and
# what it imports, leaves first, read from their import lines.
python3 - <<'PY'
import json, re
order, seen = [], set()
def visit(name):
    if name in seen:
        return
    seen.add(name)
    for dep in re.findall(r"^import .* from '\./([\w-]+)\.js';$", open(f'web/{name}.js').read(), re.M):
        visit(dep)
    order.append(f'web/{name}.js')
visit('app')
json.dump(order, open('dist/web/modules.json', 'w'))
PY
# The service worker at the root (its scope is the whole app), with this build's file list and a
# version that changes whenever any file does.
files=$(cd dist && find . -type f ! -name '*.d.ts' | sed 's|^\./||' | sort)
version=$(cd dist && echo "$files" | xargs sha256sum | sha256sum | cut -c1-16)
list=$( (echo "./"; echo "$files") | python3 -c 'import json,sys; print(json.dumps([l.strip() for l in sys.stdin if l.strip()]))')
python3 - "$version" "$list" <<'PY'
import sys
src = open('web/sw.js').read().replace("'%VERSION%'", repr(sys.argv[1])).replace('%FILES%', sys.argv[2])
open('dist/sw.js', 'w').write(src)
PY
say "dist/ is ready ($(du -sh dist | cut -f1))"
