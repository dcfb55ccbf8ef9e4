#!/bin/sh
# Regenerates docs/img/demo-pressures.png, the README's picture: the pressures plot that
# `hemospice demo` writes. Run from anywhere: sh docs/img/regen.sh
set -eu
cd "$(dirname "$0")/../.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cargo run --release -- demo --out "$out"
cp "$out/pressures.png" docs/img/demo-pressures.png
