#!/usr/bin/env bash
# The texture cache benchmark (issue 21, docs/textures-tiled.md): a scene of
# six 4096² textures (baked with `parvo texture`, made tiled with `parvo
# maketx`) rendered from the PNGs (in memory) and from the tiled files
# through caches of 32 MiB, 256 MiB and 4 GiB: peak RSS (GNU time's maximum
# resident set), render time (--stats, median of --repeat), PSNR against the
# PNG render, and the tiled renders' bytes compared with each other.
#
#   bench/texture_cache.sh [WORK_DIR]        (default: a temporary folder)
#
# Needs target/release/parvo (cargo build --release) and /usr/bin/time.
set -euo pipefail
cd "$(dirname "$0")/.."
P="$PWD/target/release/parvo"
test -x "$P" || { echo "build first: cargo build --release" >&2; exit 2; }
test -x /usr/bin/time || { echo "needs GNU time (/usr/bin/time)" >&2; exit 2; }
W="${1:-$(mktemp -d)}"
mkdir -p "$W"
SIZE="${SIZE:-4096}"
REPEAT="${REPEAT:-3}"
THREADS="${THREADS:-2}"
WIDTH="${WIDTH:-1920}"
HEIGHT="${HEIGHT:-1080}"
kinds=(checker noise cellular wood marble dots)
for k in "${kinds[@]}"; do
  case $k in noise|cellular|wood|marble) seed=(--seed 7) ;; *) seed=() ;; esac
  [ -f "$W/$k.png" ] || "$P" texture "$k" --size "$SIZE" "${seed[@]}" -o "$W/$k.png" >/dev/null
  [ -f "$W/$k.exr" ] || "$P" maketx "$W/$k.png" -o "$W/$k.exr" >/dev/null
done

# Six quads in two rows, each with its texture once across (twice along),
# seen at a slant from close by: the near ones sample level 1 or 2 of their
# 4096² pyramids, so the working set (tens of MiB of tiles) is larger than
# the smallest cache at 3840x2160 (trilinear; WIDTH, HEIGHT: 1920x1080).
scene() { # $1 = extension
  cat <<TOML
shading = "phong"
cull_backfaces = false
[camera]
eye = [0.0, 1.6, 4.0]
target = [0.0, 0.0, -3.0]
up = [0.0, 1.0, 0.0]
fov_y = 60.0
[image]
width = $WIDTH
height = $HEIGHT
background = [0.0, 0.0, 0.0]
spp = 1
TOML
  local i=0
  for k in "${kinds[@]}"; do
    local x=$(( (i % 3) * 7 - 7 )) z=$(( (i / 3) * -14 ))
    cat <<TOML
[textures.$k]
file = "$W/$k.$1"
filter = "trilinear"
[materials.$k]
unlit = true
layers = [{ texture = "$k", mode = "replace" }]
[[objects]]
name = "$k"
material = "$k"
plane = { size = [6.5, 13.0], uv_repeat = [1.0, 2.0] }
translate = [$x.0, 0.0, $z.0]
TOML
    i=$((i + 1))
  done
}
scene png > "$W/six_png.toml"
scene exr > "$W/six_exr.toml"

run() { # name scene extra-args...
  local name=$1 sc=$2; shift 2
  /usr/bin/time -f "%M" -o "$W/$name.rss" "$P" render "$sc" -o "$W/$name.png" --threads "$THREADS" \
    --repeat "$REPEAT" --stats "$@" > "$W/$name.json"
  local rss_kib ms
  rss_kib=$(cat "$W/$name.rss")
  ms=$(python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["render_ms"], d["load_ms"], d.get("texture_cache",{}).get("tiles_read","-"), d.get("texture_cache",{}).get("peak_resident_bytes","-"))' "$W/$name.json")
  set -- $ms
  printf "| %-16s | %9.0f | %9.1f | %7.1f | %10s | %12s |\n" "$name" "$((rss_kib / 1024))" "$1" "$2" "$3" "$4"
}
echo "| run              | peak RSS MiB | render ms | load ms | tiles read | peak cache B |"
echo "|---|---:|---:|---:|---:|---:|"
run png "$W/six_png.toml"
run cache_32m "$W/six_exr.toml" --texture-cache-mib 32
run cache_256m "$W/six_exr.toml" --texture-cache-mib 256
run cache_4g "$W/six_exr.toml" --texture-cache-mib 4096
for c in cache_32m cache_256m; do
  cmp -s "$W/$c.png" "$W/cache_4g.png" && echo "$c.png == cache_4g.png (byte-identical)" || { echo "$c.png differs from cache_4g.png"; exit 1; }
done
echo "cache_4g.png against png.png:"
"$P" compare "$W/cache_4g.png" "$W/png.png" | grep -E "psnr|ssim"
