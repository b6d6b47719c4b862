#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The SLURM engine end to end on a real one-host cluster (tools/slurm-local.sh):
#  1. a synthetic street's superpixels and depth samples, submitted in chunks,
#     equal a local run file for file;
#  2. a chunk job killed mid-way leaves no entry of its chunk; the graph
#     submitted again computes that chunk only;
#  3. a cluster that is not there is named (sbatch, its controller).
# Usage: slurm_e2e.sh IBRFLOW_BIN TEST_PLUGIN_DIR SOURCE_DIR. Exits 77 (skip)
# without root or without SLURM's daemons (tools/setup.sh installs them).
set -euo pipefail
bin=$1 test_plugins=$2 src=$3
if [ "$(id -u)" != 0 ] || ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "skip: needs root and slurmctld, slurmd, munge (tools/setup.sh)"
  exit 77
fi
work=$(mktemp -d /tmp/ibrslurm.XXXXXX)
chmod 755 "$work" # munged wants every folder above its socket searchable by all
cluster=$work/c
cleanup() {
  "$src/tools/slurm-local.sh" stop "$cluster" >/dev/null 2>&1 || true
  [ -n "${KEEP:-}" ] || rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
ibrflow() { "$bin" --plugin-dir "$test_plugins" "$@"; }

# Polls `ibrflow status` until the submission is complete (or failed / idle).
wait_for() {
  local dir=$1 want=$2 limit=${3:-300} t0=$SECONDS state
  while :; do
    state=$(ibrflow status "$dir" --json | sed -n 's/^  "state": "\(.*\)",$/\1/p')
    [ "$state" = "$want" ] && return 0
    [ "$state" = failed ] && [ "$want" != failed ] && { ibrflow status "$dir" >&2; fail "submission $dir failed"; }
    ((SECONDS - t0 < limit)) || { ibrflow status "$dir" >&2; fail "submission $dir not $want after ${limit}s"; }
    sleep 0.5
  done
}

# 3 (first half): no sbatch on PATH, before the cluster is up.
cat >"$work/items.json" <<'G'
{"ibrflow_graph": 1, "id": "items",
 "nodes": {"n": {"type": "test.const", "params": {"value": 6}},
           "sq": {"type": "test.items", "params": {"seconds": 1.5}}},
 "links": ["n.out -> sq.n"]}
G
set +e
out=$(env PATH=/nonexistent "$bin" --plugin-dir "$test_plugins" submit "$work/items.json" --cache "$work/none" 2>&1)
rc=$?
set -e
[ $rc = 7 ] || fail "submit without sbatch: exit $rc: $out"
grep -F "sbatch is not on PATH" <<<"$out" >/dev/null || fail "submit without sbatch: $out"

t0=$SECONDS
env_lines=$("$src/tools/slurm-local.sh" start "$cluster") || fail "the one-host cluster did not start"
eval "$env_lines"
echo "cluster up in $((SECONDS - t0)) s"

# 1. Byte-identical: the street's superpixels and samples, 10 views in chunks of 3.
cat >"$work/street.json" <<'G'
{"ibrflow_graph": 1, "id": "street",
 "nodes": {"street": {"type": "ibr.scene.synthetic",
                      "params": {"views": 10, "heldout_every": 5, "width": 96, "height": 72}},
           "slic": {"type": "ibr.segment.slic", "params": {"count": 60}},
           "samples": {"type": "ibr.depth.samples", "params": {"use_mesh": false}}},
 "links": ["street.scene -> slic.scene", "street.scene -> samples.scene", "slic.superpixels -> samples.superpixels"]}
G
t0=$SECONDS
ibrflow submit "$work/street.json" --cache "$work/cluster-cache" --dir "$work/s1" --chunk-size 3
# Until the street exists, its chunked readers wait for the continuation job, and status says so
# (the street takes seconds to render: it is not there yet when status is asked first).
st=$(ibrflow status "$work/s1")
grep -P '^node street\tmissing' <<<"$st" >/dev/null || fail "the street was computed before status could look: $st"
grep -P '^node slic\tmissing, planned by continue-1 \(job [0-9]+\)' <<<"$st" >/dev/null ||
  fail "status does not say who plans slic: $st"
wait_for "$work/s1" complete
echo "street submitted and done in $((SECONDS - t0)) s"
# samples has slic's views (same_items_as): one continuation plans both.
conts=$(grep -c '"name": "continue-' "$work/s1/submission.json")
[ "$conts" = 1 ] || fail "$conts continuation jobs (want 1: samples is planned with slic)"
ibrflow run "$work/street.json" --to street --to slic --to samples --cache "$work/cluster-cache" --out "$work/from-cluster" --json >"$work/r1.json" 2>/dev/null
grep -F '"cache_hit": false' "$work/r1.json" >/dev/null && fail "the cluster left nodes uncomputed"
ibrflow run "$work/street.json" --to street --to slic --to samples --cache "$work/local-cache" --out "$work/local" >/dev/null 2>&1
for n in slic/superpixels samples/depth_samples street/scene; do
  diff -r --exclude=manifest.json "$work/local/$n" "$work/from-cluster/$n" >/dev/null ||
    fail "$n differs between the local run and the cluster's"
done
echo "street: cluster outputs equal the local run's"
# The makespan estimate reads this submission's own logs: every chunk has its node's time.
ms=$("$src/tools/makespan.sh" "$work/s1" 1 4)
grep -P '^hosts 4: makespan [0-9.]+ s$' <<<"$ms" >/dev/null || fail "makespan of the street: $ms"
grep -F 'slic.chunks' <<<"$ms" >/dev/null || fail "makespan does not list slic's chunks: $ms"

# 2. Kill a chunk mid-way: 3 chunks of 2 items, 1.5 s each.
ibrflow submit "$work/items.json" --cache "$work/items-cache" --dir "$work/s2" --chunk-size 2
# The chunks' array is submitted by the continuation job once n is computed.
t0=$SECONDS
array=
until [ -n "$array" ]; do
  ((SECONDS - t0 < 120)) || fail "the chunks of sq were never submitted"
  sleep 0.3
  array=$(ibrflow status "$work/s2" --json | grep -A1 '"name": "sq.chunks"' | sed -n 's/.*"id": "\([0-9]*\)".*/\1/p' || true)
done
until squeue -h -t RUNNING -j "$array" -o '%i' | grep -x "${array}_1" >/dev/null; do
  ((SECONDS - t0 < 120)) || fail "chunk task ${array}_1 never ran"
  sleep 0.2
done
sleep 1
scancel "${array}_1"
# Wait until the cluster is idle: the merge can never run (its input was killed).
t0=$SECONDS
while [ -n "$(squeue -h -o '%i')" ]; do
  ((SECONDS - t0 < 120)) || fail "jobs still queued: $(squeue -h)"
  sleep 0.5
done
chunks=$(find "$work/items-cache/test.items@chunks" -name entry.json | wc -l)
[ "$chunks" = 2 ] || fail "after the kill, $chunks chunk entries (want 2: chunks 0 and 2)"
[ -e "$work/items-cache/test.items" ] && [ -n "$(find "$work/items-cache/test.items" -name entry.json)" ] &&
  fail "a merged entry exists without chunk 1"
stamp=$(find "$work/items-cache/test.items@chunks" -name entry.json -printf '%T@ %p\n' | sort)
ibrflow submit "$work/items.json" --cache "$work/items-cache" --dir "$work/s3" --chunk-size 2
grep -F '"array": [
            1
          ]' "$work/s3/submission.json" >/dev/null || fail "resubmitted more than chunk 1: $(cat "$work/s3/submission.json")"
wait_for "$work/s3" complete
[ "$(find "$work/items-cache/test.items@chunks" -name entry.json | wc -l)" = 3 ] || fail "chunk 1 not computed"
while read -r t p; do
  [ "$(find "$p" -printf '%T@')" = "$t" ] || fail "$p was computed again"
done <<<"$stamp"
ibrflow run "$work/items.json" --cache "$work/items-cache" --out "$work/items-out" >/dev/null 2>&1
grep -F '"value": 55' "$work/items-out/sq/out/value.json" >/dev/null || fail "sum of squares is not 55"
echo "kill: only the killed chunk was computed again"

# A render job on a cluster without GPUs: the request is dropped, said, and the job runs.
cat >"$work/gpu.json" <<'G'
{"ibrflow_graph": 1, "id": "gpu", "nodes": {"n": {"type": "test.const", "params": {"value": 3}}, "r": {"type": "test.gpu"}},
 "links": ["n.out -> r.a"]}
G
out=$(ibrflow submit "$work/gpu.json" --cache "$work/gpu-cache" --dir "$work/s5" 2>&1)
grep -F "the cluster has no GPU (sinfo lists no gpu GRES)" <<<"$out" >/dev/null || fail "no GPU note: $out"
grep -F -- "--gres" "$work/s5/jobs/r.sh" >/dev/null && fail "a GPU was asked of a cluster without one"
wait_for "$work/s5" complete
echo "gpu: the render job ran without a GPU on a cluster that has none"

# 3 (second half): the controller is down.
"$src/tools/slurm-local.sh" stop "$cluster" >/dev/null 2>&1
set +e
out=$(ibrflow submit "$work/items.json" --cache "$work/down-cache" --dir "$work/s4" 2>&1)
rc=$?
set -e
[ $rc = 7 ] || fail "submit with the controller down: exit $rc: $out"
grep -iF "controller" <<<"$out" >/dev/null || fail "submit with the controller down does not say so: $out"
echo "PASS"
