#!/usr/bin/env bash
# Installs the main build into a temp prefix, builds plugins/example against
# it as a user would, then loads the plugin: through load_example (Registry +
# Executor) and, when the CLI is built, through `ibrflow nodes`.
#
# build_example.sh CMAKE BUILD_DIR EXAMPLE_SRC LOAD_EXAMPLE GENERATOR CXX [CLI]
set -euo pipefail
cmake_bin=$1 build_dir=$2 example_src=$3 load_example=$4 generator=$5 cxx=$6 cli=${7:-}

tmp=$(mktemp -d "${TMPDIR:-/tmp}/ibrflow-plugin-example.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix

step() { echo "== $*"; }

step "install $build_dir into $prefix"
"$cmake_bin" --install "$build_dir" --prefix "$prefix" > "$tmp/install.log" ||
  { cat "$tmp/install.log"; exit 1; }
test -f "$prefix/lib/cmake/ibrflow/ibrflowConfig.cmake" ||
  { echo "no ibrflowConfig.cmake under $prefix"; exit 1; }

step "configure and build $example_src against it"
# -Werror: the template must stay warning-free for users who copy it.
"$cmake_bin" -S "$example_src" -B "$tmp/build" -G "$generator" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS=-Werror \
  > "$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log"; exit 1; }
"$cmake_bin" --build "$tmp/build" -j2 > "$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; exit 1; }
plugin=$tmp/build/example.so
test -f "$plugin" || { echo "no $plugin after the build"; ls -l "$tmp/build"; exit 1; }

step "load it with the runtime"
"$load_example" "$plugin"

# The installed tool (it finds the installed plugins itself) and the build
# tree's, each with the example added through IBRFLOW_PLUGIN_PATH.
for tool in "$prefix/bin/ibrflow" "$cli"; do
  [ -n "$tool" ] && [ -x "$tool" ] || continue
  step "IBRFLOW_PLUGIN_PATH=$tmp/build $tool nodes"
  IBRFLOW_PLUGIN_PATH="$tmp/build" "$tool" nodes > "$tmp/nodes.txt" 2>&1 ||
    { cat "$tmp/nodes.txt"; exit 1; }
  grep -q "example.scale" "$tmp/nodes.txt" ||
    { cat "$tmp/nodes.txt"; echo "example.scale not listed by $tool nodes"; exit 1; }
done
echo "ok"
