#!/usr/bin/env bash
# Throughput of the local batch executor (`parvo batch`), docs/scale.md:
#   small: 320x240 thumbnails of the shared models (../shared/assets),
#          8 views each (a turntable), 1 spp;
#   large: 1920x1080, 16 spp frames of the showcase scene, whole and in
#          4 bands (the tiling's overhead).
# Each batch runs REPEAT times into a fresh folder; prints renders/s and
# the per-task wall time. Usage: bash bench/batch_local.sh [THREADS] [REPEAT]
set -euo pipefail
cd "$(dirname "$0")/.."
THREADS="${1:-2}"
REPEAT="${2:-3}"
ASSETS="$(cd .. && pwd)/shared/assets"
if [ ! -d "$ASSETS" ]; then
  echo "batch_local.sh: needs ../shared/assets (the shared models); not found" >&2
  exit 1
fi
cargo build --release -p parvo-cli >/dev/null 2>&1 || cargo build --release -p parvo-cli
P="$PWD/target/release/parvo"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT

{
  echo "[defaults]"
  echo "width = 320"
  echo "height = 240"
  for m in "$ASSETS"/gltf/*.glb "$ASSETS"/obj/capsule.obj "$ASSETS"/obj/fuze.obj; do
    echo
    echo "[[render]]"
    echo "model = \"$m\""
    echo "turntable = 8"
  done
} >"$TMP/small.toml"

cat >"$TMP/large.toml" <<EOF
[defaults]
width = 1920
height = 1080
spp = 16

[[render]]
scene = "$PWD/scenes/showcase.toml"
name = "whole"

[[render]]
scene = "$PWD/scenes/showcase.toml"
name = "bands"
tiles = 4
EOF

run() {
  local jobs="$1" what="$2"
  for i in $(seq 1 "$REPEAT"); do
    rm -rf "$TMP/out"
    local t0 t1
    t0=$(date +%s.%N)
    "$P" batch "$jobs" --out "$TMP/out" --threads "$THREADS" 2>"$TMP/err" || { cat "$TMP/err"; exit 1; }
    t1=$(date +%s.%N)
    local n
    n=$(grep -o '"tasks":\[[^]]*\]' "$TMP/out/manifest.jsonl" | tr ',' '\n' | wc -l)
    python3 -c "import sys; n=$n; s=$t1-$t0; print(f'$what run $i: {n} tasks in {s:.3f} s: {n/s:.2f} renders/s, {1000*s/n:.1f} ms a task')"
  done
  grep -o '"render_ms":[0-9.]*' "$TMP/out/manifest.jsonl" | cut -d: -f2 | \
    python3 -c "import sys; v=[float(x) for x in sys.stdin]; print(f'$what: sum of render_ms {sum(v):.0f} ms over {len(v)} outputs')"
}

echo "threads: $THREADS, repeat: $REPEAT, $(nproc) cores"
run "$TMP/small.toml" small
run "$TMP/large.toml" large
cmp "$TMP/out/whole.png" "$TMP/out/bands.png" && echo "large: whole and 4-band outputs are byte-identical"
