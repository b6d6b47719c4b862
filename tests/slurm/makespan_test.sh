#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# tools/makespan.sh on a submission whose schedule is worked out by hand:
# a 3-task array (1, 2, 3 s), its merge (0.5 s), an independent job (4 s)
# and a resubmitted array of one task (index 5, 1 s) after the merge.
set -euo pipefail
tool=$1/tools/makespan.sh
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
mkdir -p "$d/logs"
cat >"$d/submission.json" <<'JSON'
{"ibrflow_submission": 1, "rounds": [
  {"jobs": [{"name": "a.chunks", "id": "1", "after": [], "array": [0, 1, 2]},
            {"name": "a.merge", "id": "2", "after": ["1"]},
            {"name": "b", "id": "3", "after": []}]},
  {"jobs": [{"name": "c.chunks", "id": "4", "after": ["2"], "array": [5]}]}]}
JSON
done_in() { echo "ibrflow: node 'x', chunk 0: done in $2 s" >"$d/logs/$1.log"; }
done_in a.chunks-1_0 1
done_in a.chunks-1_1 2
done_in a.chunks-1_2 3
done_in a.merge-2 0.5
done_in b-3 4
echo "ibrflow: node 'c', chunk 5: done (a note) in 1 s" >"$d/logs/c.chunks-4_5.log"
fail() { echo "FAIL: $*" >&2; exit 1; }
expect() {  # GAP OVERHEAD HOSTS MAKESPAN
  local got
  got=$(GAP=$1 OVERHEAD=$2 "$tool" "$d" "$3" | head -n 1)
  [ "$got" = "hosts $3: makespan $4 s" ] || fail "GAP=$1 OVERHEAD=$2 on $3 hosts: '$got', expected $4 s"
}
# One host runs everything back to back: 1+2+3, 0.5, 4, 1.
expect 0 0 1 11.5
# Two: the tasks end at 1, 2, 4; the merge 4-4.5 on the second host; b
# takes the first host at 4 (submission order), c the second at 4.5.
expect 0 0 2 8.0
# Three: every task at once; b on the second host from 2 to 6.
expect 0 0 3 6.0
# Each task waits GAP and runs OVERHEAD longer: 6 tasks x 1 s more.
expect 0.5 0.5 1 17.5
out=$(GAP=0 OVERHEAD=0 "$tool" "$d" 2)
grep -qx '  c.chunks 4.5-5.5 s' <<<"$out" || fail "the span of c.chunks on 2 hosts: $out"

# A task with no node time is counted as 0 s and said so.
rm "$d/logs/b-3.log"
out=$(GAP=0 OVERHEAD=0 "$tool" "$d" 1 | head -n 1)
[ "$out" = "hosts 1: makespan 7.5 s (1 tasks without a node time counted as 0 s)" ] || fail "missing log: '$out'"
# Bad arguments are named.
if "$tool" "$d" 0 2>"$d/err"; then fail "0 hosts accepted"; fi
grep -q "hosts '0' is not a positive integer" "$d/err" || fail "$(cat "$d/err")"
if "$tool" "$d/nowhere" 1 2>"$d/err"; then fail "a missing submission accepted"; fi
grep -q "no submission.json" "$d/err" || fail "$(cat "$d/err")"
echo "makespan: all checks passed"
