#!/bin/sh
# Regenerates the pictures of the docs: docs/img/demo-pressures.png (the README's picture,
# the pressures plot of `hemospice demo`) and docs/img/impedance.png (the plot of
# `hemospice impedance`, docs/impedance.md). Run from anywhere: sh docs/img/regen.sh
set -eu
cd "$(dirname "$0")/../.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cargo run --release -- demo --out "$out"
cp "$out/pressures.png" docs/img/demo-pressures.png
cargo run --release -- impedance -o "$out"
cp "$out/impedance.png" docs/img/impedance.png
