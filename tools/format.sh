#!/usr/bin/env bash
# Formats every tracked C++ file with the repository's .clang-format.
#   tools/format.sh           rewrite the files in place
#   tools/format.sh --check   list the files that differ and exit 1 (CI)
set -euo pipefail
cd "$(dirname "$0")/.."
fmt=${CLANG_FORMAT:-clang-format}
command -v "$fmt" >/dev/null || { echo "format: $fmt not found (tools/setup.sh installs clang-format)" >&2; exit 1; }
mapfile -t files < <(git ls-files '*.cpp' '*.h' '*.hpp')
if [ "${1:-}" = "--check" ]; then
  bad=0
  for f in "${files[@]}"; do
    if ! "$fmt" --style=file "$f" | cmp -s - "$f"; then
      echo "format: $f differs from .clang-format (run tools/format.sh)"
      bad=1
    fi
  done
  [ "$bad" = 0 ] && echo "format: ${#files[@]} files follow .clang-format"
  exit "$bad"
fi
"$fmt" --style=file -i "${files[@]}"
