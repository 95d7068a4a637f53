#!/usr/bin/env bash
# Groups the crashers of fuzz/artifacts/<target>/ by where they fail:
# one line per distinct panic location (or OOM / timeout), with a count and
# the smallest example. Run after fuzz/run.sh:
#
#   bash fuzz/triage.sh            # all targets
#   bash fuzz/triage.sh obj        # one
set -euo pipefail
cd "$(dirname "$0")"
BIN="target/$(rustc +nightly -vV | sed -n 's/^host: //p')/release"
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then
  TARGETS=(scene_toml obj gltf image)
fi
export RAYON_NUM_THREADS=1
for t in "${TARGETS[@]}"; do
  shopt -s nullglob
  files=(artifacts/"$t"/crash-* artifacts/"$t"/oom-* artifacts/"$t"/timeout-*)
  shopt -u nullglob
  echo "== $t: ${#files[@]} artifacts"
  [ ${#files[@]} -eq 0 ] && continue
  for f in "${files[@]}"; do
    where=$({ "$BIN/$t" -timeout=10 -rss_limit_mb=2048 "$f" 2>&1 || true; } |
      grep -m1 -oE "panicked at [^ ]+|out-of-memory[^)]*\)|ERROR: libFuzzer: timeout" || echo "no failure now")
    echo "$where	$(wc -c <"$f")	$f"
  done | sort -t$'\t' -k1,1 -k2,2n | awk -F'\t' '
    $1 != last { if (n) printf "  %4d x %s (smallest: %s, %s bytes)\n", n, last, ex, sz; last = $1; n = 0; ex = $3; sz = $2 }
    { n++ }
    END { if (n) printf "  %4d x %s (smallest: %s, %s bytes)\n", n, last, ex, sz }'
done
