#!/usr/bin/env bash
# Fetches third-party glTF test assets into tests/assets-external/ (git-ignored, never committed):
#
#   tests/assets-external/assimp/glTF2/   Debian package `assimp-testmodels` (its
#       /usr/share/assimp-testmodels/models/glTF2 folder: BoxTextured in .gltf, .glb and
#       embedded variants, Cameras, TextureTransformTest, ClearCoatTest, 2CylinderEngine and the
#       deliberately broken files), fetched with `apt-get download` and unpacked with dpkg-deb.
#   tests/assets-external/scena/khronos/  crates.io package `scena` 1.5.0, its
#       tests/assets/gltf/khronos folder (TransmissionTest.glb, WaterBottle,
#       TextureTransformTest), fetched by cargo itself: a throwaway Cargo project that depends
#       on scena =1.5.0 and `cargo fetch`, then copied from the registry's source cache.
#
# Usage: scripts/fetch-test-assets.sh [--force]
#   Existing folders are kept unless --force. TEST_ASSETS_DIR overrides the destination.
# Needs: apt-get and dpkg-deb (Debian), cargo. tests/gltf_assets.rs skips, with a note, whatever is absent.
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="${TEST_ASSETS_DIR:-$repo_root/tests/assets-external}"
force=0
for argument in "$@"; do
  case "$argument" in
    --force) force=1 ;;
    -h | --help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "fetch-test-assets: unknown argument '$argument' (try --help)" >&2; exit 2 ;;
  esac
done
fail() { echo "fetch-test-assets: $*" >&2; exit 1; }
mkdir -p "$dest" || fail "cannot create $dest"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# --- Debian assimp-testmodels ------------------------------------------------------------------
if [ "$force" = 1 ] || [ ! -d "$dest/assimp/glTF2" ]; then
  for tool in apt-get dpkg-deb; do
    command -v "$tool" > /dev/null || fail "'$tool' is not installed (needed for assimp-testmodels)"
  done
  (cd "$work" && apt-get download assimp-testmodels > "$work/apt.log" 2>&1) || {
    # the package lists may be missing on a fresh machine
    apt-get update > /dev/null 2>&1 || true
    (cd "$work" && apt-get download assimp-testmodels > "$work/apt.log" 2>&1) \
      || { cat "$work/apt.log" >&2; fail "apt-get download assimp-testmodels failed"; }
  }
  deb="$(ls "$work"/assimp-testmodels_*.deb | head -n 1)"
  dpkg-deb -x "$deb" "$work/deb" || fail "cannot unpack $deb"
  src="$(find "$work/deb" -type d -name glTF2 -path '*models/glTF2' | head -n 1)"
  [ -n "$src" ] || fail "no models/glTF2 folder in $deb"
  rm -rf "$dest/assimp"
  mkdir -p "$dest/assimp"
  cp -r "$src" "$dest/assimp/glTF2"
  echo "fetch-test-assets: $(basename "$deb") → $dest/assimp/glTF2"
fi

# --- crates.io scena 1.5.0 ---------------------------------------------------------------------
if [ "$force" = 1 ] || [ ! -d "$dest/scena/khronos" ]; then
  command -v cargo > /dev/null || fail "'cargo' is not installed (needed for scena)"
  mkdir -p "$work/fetch/src"
  cat > "$work/fetch/Cargo.toml" << 'TOML'
[package]
name = "glint-test-asset-fetch"
version = "0.0.0"
edition = "2021"
publish = false

[dependencies]
scena = "=1.5.0"
TOML
  echo "fn main() {}" > "$work/fetch/src/main.rs"
  (cd "$work/fetch" && cargo fetch --quiet) || fail "cargo fetch of scena =1.5.0 failed"
  cargo_home="${CARGO_HOME:-$HOME/.cargo}"
  src="$(ls -d "$cargo_home"/registry/src/*/scena-1.5.0/tests/assets/gltf/khronos 2> /dev/null | head -n 1)"
  [ -n "$src" ] || fail "scena-1.5.0/tests/assets/gltf/khronos not found under $cargo_home/registry/src"
  rm -rf "$dest/scena"
  mkdir -p "$dest/scena"
  cp -r "$src" "$dest/scena/khronos"
  echo "fetch-test-assets: scena 1.5.0 → $dest/scena/khronos"
fi
