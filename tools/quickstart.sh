#!/usr/bin/env bash
# The README's two quick-start commands.
#   tools/quickstart.sh demo   install packages, build, run the default graph on the embedded synthetic scene
#   tools/quickstart.sh test   install packages, build (warnings are errors), run every test
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-}
build=${IBRFLOW_BUILD_DIR:-build}
tools/setup.sh
case "$mode" in
  demo)
    cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
    # Only what the demo runs (the CLI and its plugins), not the tests,
    # benchmarks and editor: the test mode builds those.
    cmake --build "$build" --target ibrflow ibrflow_plugins
    # The default graph: selective IBR on the embedded synthetic street (preprocessing,
    # Bayesian labels, held-out renders, metrics).
    "$build/bin/ibrflow" run graphs/selective_ibr.json --out out/demo
    echo "quickstart: outputs are in $(pwd)/out/demo/<node>/<port>/ (run report: out/demo/run_report.json)"
    ;;
  test)
    cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DIBRFLOW_WERROR=ON
    cmake --build "$build"
    ctest --test-dir "$build" --output-on-failure -j "$(nproc)"
    ;;
  *)
    echo "usage: tools/quickstart.sh demo|test" >&2
    exit 1
    ;;
esac
