#!/usr/bin/env bash
# Runs every fuzz target for a bounded time (docs/robustness.md).
#
#   bash fuzz/run.sh                 # 300 s per target, all targets
#   bash fuzz/run.sh 60 obj gltf     # 60 s each, two targets
#   FUZZ_JOBS=2 bash fuzz/run.sh     # two fuzzing processes per target
#   FUZZ_RUNS=10000000 bash fuzz/run.sh 0 obj_parse   # stop after N executions
#   bash fuzz/run.sh 300 parse       # every parse-only target; `render` = the others
#
# Render targets (load, then render at 24 x 24): scene_toml obj gltf image.
# Parse-only targets (load, no render; thousands of executions a second):
# scene_parse obj_parse mtl_parse gltf_parse image_decode texture_set. A
# parse-only target also reads its render target's seeds and crashers.
#
# Installs cargo-fuzz (from crates.io) if it is missing; needs the nightly
# toolchain (`rustup toolchain install nightly`). New interesting inputs go to
# fuzz/work/<target>/ (not kept), crashers to fuzz/artifacts/<target>/; move
# a fixed crasher to fuzz/regressions/<target>/, where
# crates/parvo/tests/fuzz_regressions.rs replays it on stable.
set -euo pipefail
cd "$(dirname "$0")"

SECONDS_PER_TARGET="${1:-300}"
shift || true
TARGETS=("$@")
RENDER_TARGETS=(scene_toml obj gltf image)
PARSE_TARGETS=(scene_parse obj_parse mtl_parse gltf_parse image_decode texture_set)
if [ ${#TARGETS[@]} -eq 0 ]; then
  TARGETS=("${RENDER_TARGETS[@]}" "${PARSE_TARGETS[@]}")
elif [ "${TARGETS[*]}" = parse ]; then
  TARGETS=("${PARSE_TARGETS[@]}")
elif [ "${TARGETS[*]}" = render ]; then
  TARGETS=("${RENDER_TARGETS[@]}")
fi
# The render target whose seeds and crashers a parse-only target also reads.
base_of() {
  case "$1" in
    scene_parse) echo scene_toml ;;
    obj_parse) echo obj ;;
    gltf_parse) echo gltf ;;
    *) echo "" ;;
  esac
}
# -max_total_time=0 means no time limit; FUZZ_RUNS bounds the executions.
LIMIT=(-max_total_time="$SECONDS_PER_TARGET")
if [ -n "${FUZZ_RUNS:-}" ]; then
  LIMIT+=(-runs="$FUZZ_RUNS")
fi
JOBS="${FUZZ_JOBS:-1}"
PARALLEL=()
# Fork mode (FUZZ_FORK=1, the default) keeps fuzzing past a crash, so one
# known bug does not end a target's time; FUZZ_FORK=0 stops at the first.
FORK=()
if [ "${FUZZ_FORK:-1}" = 1 ]; then
  FORK=(-fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1)
fi
if [ "$JOBS" -gt 1 ]; then
  PARALLEL=(-jobs="$JOBS" -workers="$JOBS")
fi

if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
  echo "== installing cargo-fuzz"
  cargo install cargo-fuzz --locked
fi

# Release with debug assertions (overflow checks, debug_assert!, and the
# precondition checks of get_unchecked), no sanitizer: parvo is safe Rust
# apart from a few checked-in-debug unchecked reads, and the time goes to
# executions. One render thread per process.
FLAGS=(--release --debug-assertions --sanitizer none)
export RAYON_NUM_THREADS=1

echo "== building the targets"
cargo +nightly fuzz build "${FLAGS[@]}"
BIN="target/$(rustc +nightly -vV | sed -n 's/^host: //p')/release"

status=0
for t in "${TARGETS[@]}"; do
  mkdir -p "work/$t" "artifacts/$t"
  SEEDS=()
  for d in "corpus/$t" "regressions/$t"; do
    if [ -d "$d" ]; then SEEDS+=("$d"); fi
  done
  b="$(base_of "$t")"
  if [ -n "$b" ]; then
    for d in "corpus/$b" "regressions/$b"; do
      if [ -d "$d" ]; then SEEDS+=("$d"); fi
    done
  fi
  echo "== $t: ${SECONDS_PER_TARGET} s${FUZZ_RUNS:+, at most $FUZZ_RUNS runs}, seeds ${SEEDS[*]}"
  # libFuzzer writes new inputs to the first folder only: the kept seeds stay as they are.
  # The binaries built above, run directly: edits to the tree during a run
  # do not trigger rebuilds between targets.
  "$BIN/$t" "work/$t" "${SEEDS[@]}" \
      "${LIMIT[@]}" -timeout=10 -rss_limit_mb=2048 \
      -max_len=65536 -print_final_stats=1 "${PARALLEL[@]}" "${FORK[@]}" \
      -artifact_prefix="artifacts/$t/" >"artifacts/$t/log.txt" 2>&1 || true
  grep -E "^#[0-9]+ *(DONE|INITED)|stat::|SUMMARY|panicked at|^#[0-9]+: cov" "artifacts/$t/log.txt" | tail -12 || true
  if ls "artifacts/$t"/crash-* "artifacts/$t"/timeout-* "artifacts/$t"/oom-* >/dev/null 2>&1; then
    echo "!! $t: crashers in fuzz/artifacts/$t/"
    status=1
  fi
done
exit $status
