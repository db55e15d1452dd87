#!/bin/sh
# The Bevy plugin's tests (crates/bevy-vsao): a crate with its own workspace and lockfile, so
# that the root's `cargo test --workspace` does not build Bevy. It builds with
# `--ignore-rust-version`: wesl 0.6.0, which bevy_shader 0.20.1 needs, declares rust-version
# 1.97.1, and it builds and passes its tests with rustc 1.95 (crates/bevy-vsao/README.md).
set -eu
cd "$(dirname "$0")/.."
sh scripts/ensure-driver.sh
cargo test --manifest-path crates/bevy-vsao/Cargo.toml --locked --ignore-rust-version
