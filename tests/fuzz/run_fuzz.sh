#!/usr/bin/env bash
# Builds a fuzz target with clang and runs it for a bounded time on its seed
# corpus. Usage: run_fuzz.sh SOURCE_DIR WORK_DIR SECONDS [TARGET]
#   TARGET  graph_loader (default; seeds: corpus/ and the shipped graphs),
#           colmap_text, colmap_binary, bundler, nerf, ply, image_check
#           (seeds: seeds/TARGET/)
#   build   only builds every target (the ctest fixture does this first)
# Findings (crash, leak, UB, > 10 s or > 2 GB on one input) land in
# WORK_DIR/TARGET-crash-* etc. and make the exit status non-zero.
set -euo pipefail
src=$1 work=$2 seconds=${3:-25} target=${4:-graph_loader}
mkdir -p "$work"
# Fuzz tests may run in parallel (ctest -j); they share one build folder.
build() {
  exec 9>"$work/build.lock"
  flock 9
  cmake -S "$src/tests/fuzz/standalone" -B "$work/build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_BUILD_TYPE= > "$work/configure.log"
  cmake --build "$work/build" "$@" > "$work/build.log" || { tail -n 30 "$work/build.log"; exit 1; }
  exec 9>&-
}
if [[ $target == build ]]; then
  build
  exit 0
fi
build --target "fuzz_$target"
# The reader targets write their inputs to files in a temp folder (as do
# OpenCV's decoders): kept inside WORK_DIR even when a run is killed.
export TMPDIR=$work/tmp/$target
rm -rf "$TMPDIR"
mkdir -p "$TMPDIR"
if [[ $target == graph_loader ]]; then
  corpus=$work/corpus dict=$src/tests/fuzz/graph.dict
  mkdir -p "$corpus"
  cp "$src"/tests/fuzz/corpus/* "$corpus/"
  cp "$src"/graphs/*.json "$corpus/" 2>/dev/null || true
else
  corpus=$work/corpus_$target dict=$src/tests/fuzz/scene.dict
  mkdir -p "$corpus"
  cp "$src/tests/fuzz/seeds/$target"/* "$corpus/"
fi
"$work/build/fuzz_$target" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 \
  -artifact_prefix="$work/$target-" -dict="$dict" -print_final_stats=1 "$corpus" 2>&1 | tail -n 12
