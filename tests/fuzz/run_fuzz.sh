#!/usr/bin/env bash
# Builds the graph-loader fuzzer with clang and runs it for a bounded time on a
# seed corpus of the shipped graphs. Usage: run_fuzz.sh SOURCE_DIR WORK_DIR SECONDS
set -euo pipefail
src=$1 work=$2 seconds=${3:-60}
mkdir -p "$work/corpus"
cmake -S "$src/tests/fuzz/standalone" -B "$work/build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo > "$work/configure.log"
cmake --build "$work/build" > "$work/build.log"
cp "$src"/tests/fuzz/corpus/* "$work/corpus/"
cp "$src"/graphs/*.json "$work/corpus/" 2>/dev/null || true
"$work/build/fuzz_graph_loader" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -artifact_prefix="$work/" \
  -dict="$src/tests/fuzz/graph.dict" "$work/corpus" 2>&1 | tail -n 5
