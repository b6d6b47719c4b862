#!/usr/bin/env bash
# End-to-end test of tools/gpu-kit.sh on a machine without ibrflow's
# dependencies: a clean Debian 12 root (debootstrap --variant=minbase) with only
# Mesa's EGL driver in it, standing in for a bare GPU machine whose driver
# brings its own libEGL vendor library. Packs the kit from a build, runs
# `gpu-kit.sh run` in the root (chroot) and checks the table, the renderer
# (llvmpipe) and that the kit's own libstdc++ was used; then checks that a kit
# missing a library and a machine without xz or python3 fail clearly.
#
#   sudo tools/test-gpu-kit.sh [--build DIR] [--kit KIT.tar.xz] [--cache DIR] [--keep] [-- IBRFLOW_RUN_ARGS...]
#
#   --build DIR   build to pack (default: the repo's build/)
#   --kit FILE    test this kit instead of packing one
#   --cache DIR   where the root tarball is kept (default ~/.cache/ibrflow-kit-root)
#   --keep        keep the work folder (root, kit, outputs)
#   MIRROR=URL    Debian mirror (default: the first of /etc/apt/sources.list*)
#
# Not part of ctest: it needs root, debootstrap and (the first time) the
# network, and takes minutes. Needs debootstrap (tools/setup.sh installs it).
set -euo pipefail

PROG=test-gpu-kit
SUITE=bookworm
# Mesa's EGL vendor library (+ its JSON) and the DRI drivers (llvmpipe): what a
# GPU driver installation brings in their place. xz-utils: a minimal Debian has
# no xz, the GPU image does (and python3); the "no xz" case is checked below.
ROOT_PACKAGES=(libegl-mesa0 libgl1-mesa-dri xz-utils)
# ibrflow's own dependencies: the root must not have them, or the test proves nothing.
FORBIDDEN='libopencv_core|libtbb\.so|libspdlog|libassimp|libEGL\.so\.1|libOpenGL\.so\.0|libGLdispatch'

die() {
  echo "$PROG: FAIL: $*" >&2
  exit 1
}
note() { echo "$PROG: $*" >&2; }

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$repo/build
kit=""
cache=${XDG_CACHE_HOME:-${HOME:-/root}/.cache}/ibrflow-kit-root
keep=0
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build=${2:?--build needs a folder}; shift 2 ;;
    --kit) kit=${2:?--kit needs a file}; shift 2 ;;
    --cache) cache=${2:?--cache needs a folder}; shift 2 ;;
    --keep) keep=1; shift ;;
    -h | --help) sed -n '2,20p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --) shift; break ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done

[ "$(id -u)" -eq 0 ] || die "needs root (debootstrap, chroot, mount): run with sudo"
for t in debootstrap chroot tar xz gzip mount umount mountpoint sha256sum; do
  command -v "$t" >/dev/null 2>&1 || die "'$t' is not installed (tools/setup.sh installs debootstrap)"
done

mirror() {
  if [ -n "${MIRROR:-}" ]; then echo "$MIRROR"; return; fi
  local m=""
  [ -f /etc/apt/sources.list ] &&
    m=$(sed -n 's/^deb[[:space:]]\+\(\[[^]]*\][[:space:]]\+\)\{0,1\}\(http[^[:space:]]*\/debian\)\/\{0,1\}[[:space:]].*/\2/p' \
      /etc/apt/sources.list | sed -n 1p)
  [ -n "$m" ] || m=$(cat /etc/apt/sources.list.d/*.sources 2>/dev/null |
    sed -n 's/^URIs:[[:space:]]*\(http[^[:space:]]*\/debian\)\/\{0,1\}$/\1/p' | sed -n 1p)
  echo "${m:-http://deb.debian.org/debian}"
}

# ---------------------------------------------------------------- the root
key=$(echo "$SUITE minbase ${ROOT_PACKAGES[*]}" | sha256sum | cut -c1-12)
root_tar=$cache/$SUITE-minbase-$key.tar.gz
mkdir -p "$cache"
work=$(mktemp -d "${TMPDIR:-/tmp}/test-gpu-kit.XXXXXX")
root=$work/root

cleanup() {
  local m
  for m in "$root/proc" "$root/dev/pts"; do
    if mountpoint -q "$m" 2>/dev/null; then umount "$m" || umount -l "$m" || true; fi
  done
  if [ "$keep" = 1 ]; then
    note "kept $work"
  elif ! mountpoint -q "$root/proc" 2>/dev/null; then
    rm -rf --one-file-system "$work"
  else
    note "$root/proc is still mounted: not removing $work"
  fi
}
trap cleanup EXIT

if [ ! -f "$root_tar" ]; then
  m=$(mirror)
  note "making the Debian root ($SUITE, minbase + ${ROOT_PACKAGES[*]}) from $m (a few minutes, once)"
  pkgs=$(IFS=,; echo "${ROOT_PACKAGES[*]}")
  if ! debootstrap --variant=minbase --include="$pkgs" "$SUITE" "$work/mkroot" "$m" >"$work/debootstrap.log" 2>&1; then
    tail -n 15 "$work/debootstrap.log" >&2
    die "debootstrap could not make the root from mirror $m (log tail above; offline? set MIRROR=URL)"
  fi
  chroot "$work/mkroot" apt-get clean >/dev/null 2>&1 || true
  rm -rf "$work/mkroot/var/lib/apt/lists/"* "$work/mkroot/var/cache/apt/"*.bin
  tar -C "$work/mkroot" --numeric-owner -czf "$root_tar.part" . || die "cannot write $root_tar"
  mv "$root_tar.part" "$root_tar"
  rm -rf --one-file-system "$work/mkroot"
  note "cached the root: $root_tar ($(du -h "$root_tar" | cut -f1))"
else
  note "root from the cache: $root_tar"
fi
mkdir -p "$root"
tar -C "$root" --numeric-owner -xzf "$root_tar" || die "cannot unpack $root_tar (delete it to rebuild)"

# The root must be bare of ibrflow's dependencies and hold Mesa's EGL vendor.
have=$(chroot "$root" ldconfig -p | grep -E "$FORBIDDEN" || true)
[ -z "$have" ] || die "the test root already has ibrflow dependencies: $have"
chroot "$root" ldconfig -p | grep -q 'libEGL_mesa\.so\.0' || die "the test root has no libEGL_mesa.so.0"
[ -f "$root/usr/share/glvnd/egl_vendor.d/50_mesa.json" ] || die "the test root has no Mesa EGL vendor JSON"

# ---------------------------------------------------------------- the kit
if [ -z "$kit" ]; then
  [ -x "$build/bin/ibrflow" ] || die "no $build/bin/ibrflow: build first or pass --build/--kit"
  note "packing the kit from $build"
  t0=$(date +%s)
  "$repo/tools/gpu-kit.sh" pack "$build" "$work/ibrflow-gpu-kit.tar.xz" | tee "$work/pack.txt" ||
    die "gpu-kit.sh pack failed"
  note "pack took $(($(date +%s) - t0)) s"
  kit=$work/ibrflow-gpu-kit.tar.xz
fi
[ -f "$kit" ] || die "no kit $kit"
mkdir -p "$root/kit" "$root/results"
cp "$kit" "$root/kit/ibrflow-gpu-kit.tar.xz"
cp "$repo/tools/gpu-kit.sh" "$root/kit/gpu-kit.sh"

mount -t proc proc "$root/proc" || die "cannot mount /proc in the root"

in_root() { # a clean environment, as on a freshly started machine
  chroot "$root" /usr/bin/env -i PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    HOME=/root TMPDIR=/tmp LANG=C.UTF-8 "$@"
}

# ---------------------------------------------------------------- the run
note "running gpu-kit.sh run in the root${*:+ (-- $*)}"
t0=$(date +%s)
rc=0
in_root GPU_KIT_RESULTS=/results timeout 360 bash /kit/gpu-kit.sh run /kit/ibrflow-gpu-kit.tar.xz ${1+-- "$@"} \
  >"$work/run.out" 2>"$work/run.err" || rc=$?
run_s=$(($(date +%s) - t0))
cat "$work/run.err" >&2
cat "$work/run.out"
((rc == 0)) || die "gpu-kit.sh run exited with $rc in the root (output above)"

out=$(cat "$work/run.out")
grep -q '^method ' <<<"$out" || die "no benchmark table in the output"
rows=0
for m in FPLAN PLAN SWARP SWARP_prefactored ULR Selective; do
  line=$(grep -E "^${m} " <<<"$out" | sed -n 1p) || die "no row for method $m in the table"
  read -r _ psnr med p95 fps _ <<<"$line"
  for v in "$psnr" "$med" "$p95" "$fps"; do
    [[ $v =~ ^[0-9]+(\.[0-9]+)?$ ]] || die "row '$line': '$v' is not a number"
  done
  rows=$((rows + 1))
done
renderer=$(sed -n 's/^GL renderer: //p' <<<"$out")
[[ $renderer == *llvmpipe* ]] || die "GL renderer is '$renderer', not llvmpipe"
for l in libstdc++.so.6 libgcc_s.so.1 libEGL.so.1 libOpenGL.so.0; do
  grep -q "uses $l => /tmp/ibrflow-gpu-kit\.[^/]*/ibrflow-gpu-kit/lib/$l\$" "$work/run.err" ||
    die "the run did not report the kit's own $l"
done
[ -s "$root/results/report.json" ] || die "no report.json copied to GPU_KIT_RESULTS"
[ -z "$(ls -A "$root/tmp")" ] || die "gpu-kit.sh run left files in the root's /tmp: $(ls "$root/tmp")"

# ---------------------------------------------------------------- failures
# A kit missing a library must name it before running anything.
mkdir -p "$root/kit/broken"
tar -xJf "$kit" -C "$root/kit/broken"
rm "$root/kit/broken/ibrflow-gpu-kit/lib/libtbb.so.12"
rc=0
err=$(in_root bash /kit/gpu-kit.sh run /kit/broken/ibrflow-gpu-kit 2>&1) || rc=$?
((rc != 0)) || die "a kit without libtbb.so.12 ran"
grep -q 'error: the kit is incomplete.*libtbb\.so\.12' <<<"$err" || die "a kit without libtbb.so.12 failed without naming it: $err"
# A machine with neither xz nor python3 must say so.
mv "$root/usr/bin/xz" "$root/usr/bin/xz.hidden"
rc=0
err=$(in_root bash /kit/gpu-kit.sh run /kit/ibrflow-gpu-kit.tar.xz 2>&1) || rc=$?
mv "$root/usr/bin/xz.hidden" "$root/usr/bin/xz"
((rc != 0)) || die "the kit unpacked without xz or python3?"
grep -q 'neither xz nor python3' <<<"$err" || die "no xz: unclear failure: $err"

echo
echo "$PROG: PASS: $rows methods, renderer '$renderer', kit $(du -b "$kit" | cut -f1) bytes," \
  "gpu-kit.sh run took ${run_s} s in the $SUITE root"
