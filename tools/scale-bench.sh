#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The scale benchmark of graphs/scale.json: the per-view preprocessing of a
# synthetic district at several sizes, each stage in its own process (so its
# peak memory is its own), then a table of seconds and peak RSS per stage
# and the least-squares line of time against views per stage.
#
# Usage: tools/scale-bench.sh OUT_DIR BLOCKS... [-- EXTRA ibrflow run ARGS]
#   BLOCKS  district sizes in blocks of 20 views (5 = 100 views, 50 = 1,000)
# Env: IBRFLOW (default build/bin/ibrflow), CHUNK (--chunk-size, default 0:
# nodes run whole, their own loops on every core).
# Writes OUT_DIR/scale.json (every figure) and prints the table.
set -euo pipefail
cd "$(dirname "$0")/.."
out=$1
shift
sizes=()
while [ $# -gt 0 ] && [ "$1" != -- ]; do
  sizes+=("$1")
  shift
done
[ "${1:-}" = -- ] && shift
extra=("$@")
bin=${IBRFLOW:-build/bin/ibrflow}
chunk=${CHUNK:-0}
stages=(district slic samples synthesis planes labels)
mkdir -p "$out"
rows=()
for b in "${sizes[@]}"; do
  cache=$out/cache-$b
  for s in "${stages[@]}"; do
    # --to S with every upstream stage cached: this process computes S only.
    "$bin" run graphs/scale.json --set "blocks=$b" --to "$s" --cache "$cache" --out "$out/out-$b" \
      --chunk-size "$chunk" --json "${extra[@]}" >"$out/run-$b-$s.json" 2>"$out/run-$b-$s.log" ||
      { tail -n 20 "$out/run-$b-$s.log" >&2; exit 1; }
    row=$(jq -c --arg s "$s" --argjson b "$b" \
      '.nodes[] | select(.node == $s) | {blocks: $b, views: ($b * 20), stage: .node, cache_hit, wall_s, cpu_s, peak_rss_mb}' \
      "$out/run-$b-$s.json")
    echo "$row"
    rows+=("$row")
  done
  du -sm "$cache" | awk -v b="$b" '{print "cache of " b " blocks: " $1 " MB"}'
done
printf '%s\n' "${rows[@]}" | jq -s '
  def fit($xs; $ys): ($xs | length) as $n | ($xs | add / $n) as $mx | ($ys | add / $n) as $my
    | ([range($n)] | map(($xs[.] - $mx) * ($ys[.] - $my)) | add) as $sxy
    | ([range($n)] | map(($xs[.] - $mx) * ($xs[.] - $mx)) | add) as $sxx
    | (if $sxx > 0 then $sxy / $sxx else 0 end) as $slope
    | {per_view_s: $slope, fixed_s: ($my - $slope * $mx)};
  {rows: ., fits: (group_by(.stage) | map({stage: .[0].stage} + fit(map(.views); map(.wall_s))))}' >"$out/scale.json"
jq -r '.rows | group_by(.views) | .[] |
  "\(.[0].views) views: " + (map("\(.stage) \(.wall_s * 10 | round / 10) s \(.peak_rss_mb | round) MB") | join(", ")) +
  "; total \(map(.wall_s) | add | . * 10 | round / 10) s"' "$out/scale.json"
jq -r '.fits[] | "\(.stage): \(.per_view_s * 1000 | round) ms per view + \(.fixed_s * 10 | round / 10) s"' "$out/scale.json"
