#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The expected makespan of a finished SLURM submission on more hosts, from
# its measured chunk times: a list schedule of its job DAG. Every job of
# submission.json (in submission order, which is a topological order) is
# ready once all the jobs it waits for (`after`) have ended; each of its
# tasks (array elements, or the job itself) takes the host that is free
# first, starts GAP seconds after both the host is free and the job is
# ready (the controller's scheduling delay), and runs for its node's time
# (the last line of its log) plus OVERHEAD seconds (the job's start,
# ibrflow's start, cache lookups, exit). One task per host at a time, as
# the chunk jobs ask for all the CPUs of a host. The shared file system is
# taken to be as fast with many hosts as with one; a continuation job,
# which has no node, counts as OVERHEAD alone.
#
# Usage: tools/makespan.sh SUBMISSION_DIR HOSTS...
# Env: GAP (default 0.4 s), OVERHEAD (default 0.2 s): the per-job figures
# measured on a one-host cluster (docs/ARCHITECTURE.md).
# Prints, per host count, the makespan and the span of each job.
set -euo pipefail
dir=$1
shift
[ $# -gt 0 ] || { echo "usage: $0 SUBMISSION_DIR HOSTS..." >&2; exit 2; }
[ -f "$dir/submission.json" ] || { echo "$0: no submission.json in '$dir'" >&2; exit 2; }
for h in "$@"; do
  [[ $h =~ ^[1-9][0-9]*$ ]] || { echo "$0: hosts '$h' is not a positive integer" >&2; exit 2; }
done
gap=${GAP:-0.4}
overhead=${OVERHEAD:-0.2}

# One line per job: id name after,after task,task ("-": none, a single job).
jobs=$(jq -r '.rounds[].jobs[] | "\(.id) \(.name) \((.after // []) | join(",") | if . == "" then "-" else . end) \((.array // []) | map(tostring) | join(",") | if . == "" then "-" else . end)"' \
  "$dir/submission.json")
# One line per log with a node time: name id task seconds. A log is
# NAME-ID.log or NAME-ID_TASK.log; names hold dots, never dashes.
times=$(for f in "$dir"/logs/*.log; do
  [ -e "$f" ] || continue
  b=$(basename "$f" .log)
  # run-chunk's last line: "ibrflow: node 'N', chunk K: done in S s" (or
  # cached, failed, cancelled; a note in brackets before "in").
  s=$(sed -n "s/^ibrflow: node .*: [a-z]*\( (.*)\)\{0,1\} in \([0-9.e+-]*\) s\$/\2/p" "$f" | tail -n 1)
  [ -n "$s" ] || continue
  name=${b%-*}
  rest=${b##*-}
  id=${rest%%_*}
  task=0
  [[ $rest == *_* ]] && task=${rest#*_}
  echo "$name $id $task $s"
done)

for hosts in "$@"; do
  awk -v hosts="$hosts" -v gap="$gap" -v over="$overhead" '
    FNR == NR { t[$2 " " $3] = $4; next }   # id task -> seconds
    {
      id = $1; name[id] = $2; order[++n] = id; after[id] = $3; tasks[id] = $4
    }
    END {
      for (h = 1; h <= hosts; ++h) free[h] = 0
      missing = 0
      for (k = 1; k <= n; ++k) {
        id = order[k]
        ready = 0
        if (after[id] != "-") {
          m = split(after[id], deps, ",")
          for (d = 1; d <= m; ++d) {
            if (!(deps[d] in end)) { printf "job %s waits for unknown job %s\n", id, deps[d] > "/dev/stderr"; exit 1 }
            if (end[deps[d]] > ready) ready = end[deps[d]]
          }
        }
        if (tasks[id] == "-") { count = 1; idx[1] = 0 } else count = split(tasks[id], idx, ",")
        first = -1; last = ready
        for (i = 1; i <= count; ++i) {
          key = id " " idx[i]
          if (key in t) s = t[key]
          else { s = 0; if (name[id] !~ /^continue-/) ++missing }
          best = 1
          for (h = 2; h <= hosts; ++h) if (free[h] < free[best]) best = h
          start = (free[best] > ready ? free[best] : ready) + gap
          free[best] = start + s + over
          if (first < 0 || start < first) first = start
          if (free[best] > last) last = free[best]
        }
        end[id] = last
        span[id] = sprintf("%s %.1f-%.1f s", name[id], first, last)
        if (last > total) total = last
      }
      printf "hosts %d: makespan %.1f s", hosts, total
      if (missing) printf " (%d tasks without a node time counted as 0 s)", missing
      printf "\n"
      for (k = 1; k <= n; ++k) printf "  %s\n", span[order[k]]
    }' <(echo "$times") <(echo "$jobs")
done
