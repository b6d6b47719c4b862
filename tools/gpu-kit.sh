#!/usr/bin/env bash
# GPU timings as one prepared step (issue 13), see docs/GPU-KIT.md.
#
#   tools/gpu-kit.sh pack [BUILD_DIR] [OUT.tar.xz] [--graph FILE]...
#       On the build machine: bundles bin/ibrflow, the plugins whose node types
#       the graph(s) use, every non-glibc shared library they need (DT_NEEDED,
#       transitively; libstdc++ and libgcc_s included), the glvnd loaders and
#       the graph file(s) into one .tar.xz of at most 60 MiB. Defaults: BUILD_DIR=build,
#       OUT=BUILD_DIR/gpu-kit.tar.xz, --graph graphs/benchmark.json.
#
#   tools/gpu-kit.sh run KIT [-- IBRFLOW_RUN_ARGS...]
#       On the (bare) GPU machine: unpacks KIT (a .tar.xz, or a folder that is
#       an unpacked kit) into a temp folder, points LD_LIBRARY_PATH at the
#       kit, uses the machine's own EGL vendor driver, runs
#       `ibrflow run graphs/benchmark.json` headless and prints the benchmark
#       table and the GL renderer. Needs only bash, coreutils, tar, sed,
#       grep, find and xz (or python3's lzma).
#
# Environment:
#   GPU_KIT_MAX_MIB   pack: size limit of the archive (default 60)
#   GPU_KIT_XZ        pack: xz options (default "--x86 --lzma2=preset=9e,dict=192MiB -T0":
#                     the x86 filter and a dictionary as large as the kit, 6% under -9)
#   GPU_KIT_TIMEOUT   run: seconds the benchmark may take (default 290)
#   GPU_KIT_GRAPH     run: graph inside the kit (default graphs/benchmark.json)
#   GPU_KIT_RESULTS   run: folder to copy report.*, run log and renderer into
#   GPU_KIT_KEEP=1    run: keep the temp folder (its path is printed)
#   TMPDIR            run: where the temp folder goes (default /tmp)
set -euo pipefail

PROG="gpu-kit"
KIT_TOP=ibrflow-gpu-kit

die() {
  echo "$PROG: error: $*" >&2
  exit 1
}
note() { echo "$PROG: $*" >&2; }

usage() {
  sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'
}

need() {
  local t
  for t in "$@"; do
    command -v "$t" >/dev/null 2>&1 || die "'$t' is not installed (needed by step: ${STEP:-start})"
  done
}

human() { # bytes -> "12.3 MiB"
  local b=$1
  if ((b >= 1048576)); then
    printf '%d.%d MiB' $((b / 1048576)) $(((b % 1048576) * 10 / 1048576))
  else
    printf '%d KiB' $(((b + 1023) / 1024))
  fi
}

# glibc's own libraries: every glibc system has them, matching its ld.so.
is_glibc_lib() {
  case "$1" in
    linux-vdso.so.* | linux-gate.so.* | ld-linux*.so.* | libc.so.6 | libm.so.6 | libmvec.so.1 | \
      libpthread.so.0 | libdl.so.2 | librt.so.1 | libresolv.so.2 | libutil.so.1 | libanl.so.1)
      return 0
      ;;
  esac
  return 1
}

# ---------------------------------------------------------------- pack

# "soname path" for every shared library FILE needs (ldd is transitive),
# glibc's excluded; fails naming FILE and the library when one is not found.
closure_of() {
  local file=$1 out line name path
  STEP="ldd $file"
  out=$(ldd "$file" 2>&1) || die "ldd $file failed: $out"
  while IFS= read -r line; do
    line=${line#"${line%%[![:space:]]*}"}
    case "$line" in
      *"=> not found"*) die "$file needs ${line%% *}, which is not found (ldd); fix the build machine first" ;;
      *" => "*)
        name=${line%% => *}
        path=${line#* => }
        path=${path% (0x*}
        is_glibc_lib "$name" && continue
        [ -n "$path" ] || continue
        echo "$name $path"
        ;;
      *"version"*"not found"*) die "$file: $line" ;;
    esac
  done <<<"$out"
}

# DT_NEEDED entries of an ELF file.
needed_of() {
  readelf -d "$1" 2>/dev/null | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'
}

# Libraries dlopen'ed at run time: "LOADER:LIBRARY" (LIBRARY from LOADER's folder).
DLOPENED=(libtbb.so.12:libtbbmalloc.so.2)

# The node types a graph file uses (graph.nodes.*.type).
graph_types() {
  jq -r '.nodes | to_entries[] | .value.type' "$1" || die "cannot read the node types of graph $1 (jq)"
}

cmd_pack() {
  local build="" out="" graphs=()
  while [ $# -gt 0 ]; do
    case "$1" in
      --graph) [ $# -ge 2 ] || die "--graph needs a file"; graphs+=("$2"); shift 2 ;;
      --graph=*) graphs+=("${1#--graph=}"); shift ;;
      -h | --help) usage; exit 0 ;;
      -*) die "pack: unknown option '$1'" ;;
      *)
        if [ -z "$build" ]; then build=$1
        elif [ -z "$out" ]; then out=$1
        else die "pack: too many arguments ('$1')"
        fi
        shift
        ;;
    esac
  done
  local repo
  repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
  build=${build:-build}
  [ -d "$build" ] || die "build folder '$build' does not exist (pass BUILD_DIR)"
  build=$(cd "$build" && pwd)
  out=${out:-$build/gpu-kit.tar.xz}
  [ ${#graphs[@]} -gt 0 ] || graphs=("$repo/graphs/benchmark.json")
  local max_mib=${GPU_KIT_MAX_MIB:-60}
  # shellcheck disable=SC2206 # word splitting of the xz options is wanted
  local xzopts=(${GPU_KIT_XZ:---x86 --lzma2=preset=9e,dict=192MiB -T0})

  STEP=pack
  need ldd jq tar xz readelf nm
  local exe=$build/bin/ibrflow plugdir=$build/lib/ibrflow/plugins
  [ -x "$exe" ] || die "no $exe: build the project first (cmake --build $build)"
  [ -d "$plugdir" ] || die "no plugin folder $plugdir"
  local g
  for g in "${graphs[@]}"; do [ -f "$g" ] || die "graph file '$g' does not exist"; done

  # Which plugin brings which node type: ask the binary itself.
  STEP="ibrflow nodes --json"
  local nodes_json
  nodes_json=$(env -u IBRFLOW_PLUGIN_PATH "$exe" nodes --json 2>/dev/null) ||
    die "'$exe nodes --json' failed; run it by hand to see why"
  local bad
  bad=$(jq -r '.plugins[] | select(.state != "loaded") | "\(.file): \(.error)"' <<<"$nodes_json")
  [ -z "$bad" ] || note "warning: plugins that do not load here (not packed): $bad"

  local types=() t
  for g in "${graphs[@]}"; do
    while IFS= read -r t; do types+=("$t"); done < <(graph_types "$g")
  done
  local -A plugin_of=() plugin_types=()
  local type_plugin
  for t in $(printf '%s\n' "${types[@]}" | sort -u); do
    type_plugin=$(jq -r --arg t "$t" \
      '.plugins[] | select(.state == "loaded") | select(.node_types | index($t)) | .file' <<<"$nodes_json")
    [ -n "$type_plugin" ] || die "node type '$t' (used by ${graphs[*]}) is registered by no plugin in $plugdir"
    plugin_of[$type_plugin]=1
    plugin_types[$type_plugin]+="$t "
  done

  local stage
  stage=$(mktemp -d "${TMPDIR:-/tmp}/gpu-kit-pack.XXXXXX")
  # shellcheck disable=SC2064 # expand now: the trap runs after locals are gone
  trap "rm -rf '$stage'" EXIT
  local kit=$stage/$KIT_TOP
  mkdir -p "$kit/bin" "$kit/lib/ibrflow/plugins" "$kit/graphs"

  STEP="copy binaries"
  local elves=("$exe") p
  cp "$exe" "$kit/bin/ibrflow"
  for p in "${!plugin_of[@]}"; do
    cp "$p" "$kit/lib/ibrflow/plugins/"
    elves+=("$p")
  done
  for g in "${graphs[@]}"; do cp "$g" "$kit/graphs/"; done
  cp "${BASH_SOURCE[0]}" "$kit/gpu-kit.sh"

  # The shared libraries, by soname, followed through links to the file.
  STEP="closure"
  # Where each soname resolves (ldd of every root; transitive), then the
  # DT_NEEDED graph walked from the roots.
  local -A lib_path=() packed=()
  local name path
  for p in "${elves[@]}"; do
    while read -r name path; do
      if [ -n "${lib_path[$name]:-}" ] && [ "$(readlink -f "${lib_path[$name]}")" != "$(readlink -f "$path")" ]; then
        die "two different files for $name: ${lib_path[$name]} and $path"
      fi
      lib_path[$name]=$path
    done < <(closure_of "$p")
  done
  local queue=("${elves[@]}") f
  while [ ${#queue[@]} -gt 0 ]; do
    f=${queue[0]}
    queue=("${queue[@]:1}")
    while IFS= read -r name; do
      is_glibc_lib "$name" && continue
      [ -n "${packed[$name]:-}" ] && continue
      path=${lib_path[$name]:-}
      [ -n "$path" ] || die "$f needs $name, which ldd did not resolve"
      packed[$name]=$path
      queue+=("$path")
    done < <(needed_of "$f")
  done
  # Libraries loaded with dlopen rather than DT_NEEDED, packed when their
  # loader is: TBB's scalable allocator (found by LD_DEBUG=files on a run).
  local extra dir
  for extra in "${DLOPENED[@]}"; do
    path=${packed[${extra%%:*}]:-}
    [ -n "$path" ] || continue
    dir=$(dirname "$(readlink -f "$path")")
    name=${extra#*:}
    [ -e "$dir/$name" ] || { note "warning: ${extra%%:*} may dlopen $name, not found in $dir"; continue; }
    packed[$name]=$dir/$name
  done
  for name in "${!packed[@]}"; do
    cp -L "${packed[$name]}" "$kit/lib/$name" || die "cannot copy ${packed[$name]}"
  done
  # Our own ELF files may carry symbols; the Debian libraries are stripped already.
  if command -v strip >/dev/null 2>&1; then
    strip --strip-unneeded "$kit/bin/ibrflow" "$kit"/lib/ibrflow/plugins/*.so "$kit"/lib/libibrflow.so* 2>/dev/null ||
      note "warning: strip failed; packing unstripped binaries"
  fi
  # Every library of the kit must resolve inside the kit (or to glibc) too.
  STEP="check the kit's closure"
  local f missing
  for f in "$kit"/lib/*.so* "$kit"/lib/ibrflow/plugins/*.so "$kit/bin/ibrflow"; do
    missing=$(LD_LIBRARY_PATH=$kit/lib ldd "$f" 2>&1 | grep -E 'not found' || true)
    [ -z "$missing" ] || die "$f inside the kit: $missing"
  done

  # glibc the kit needs at least (highest GLIBC_x.y symbol version referenced).
  local glibc_need interp
  glibc_need=$(for f in "$kit"/lib/*.so* "$kit"/lib/ibrflow/plugins/*.so "$kit/bin/ibrflow"; do
    readelf -V --wide "$f" 2>/dev/null | grep -o 'GLIBC_[0-9][0-9.]*' || true
  done | sed 's/GLIBC_//' | sort -t. -k1,1n -k2,2n -k3,3n -u | tail -1)
  interp=$(readelf -l "$exe" | sed -n 's/.*Requesting program interpreter: \(.*\)\]/\1/p')
  [ -n "$interp" ] || die "cannot read the program interpreter (ld.so) of $exe"

  # The plugins load from the kit alone (RTLD_NOW: every symbol).
  STEP="load the kit's plugins"
  local kit_nodes
  kit_nodes=$(env -u IBRFLOW_PLUGIN_PATH LD_LIBRARY_PATH="$kit/lib" "$kit/bin/ibrflow" nodes --json 2>&1) ||
    die "the kit's ibrflow does not start: $kit_nodes"
  bad=$(jq -r '.plugins[] | select(.state != "loaded") | "\(.file): \(.error)"' <<<"$kit_nodes")
  [ -z "$bad" ] || die "plugins of the kit do not load from it: $bad"

  STEP="manifest"
  {
    echo "ibrflow_gpu_kit 1"
    echo "built_on $(uname -n) $(date -u +%Y-%m-%dT%H:%M:%SZ)"
    echo "commit $(git -C "$repo" rev-parse HEAD 2>/dev/null || echo unknown)"
    echo "interp $interp"
    echo "glibc_min $glibc_need"
    for g in "${graphs[@]}"; do echo "graph graphs/$(basename "$g")"; done
    for p in "${!plugin_of[@]}"; do echo "plugin lib/ibrflow/plugins/$(basename "$p") ${plugin_types[$p]% }"; done | sort
    (cd "$kit" && find bin lib -type f -printf 'file %p %s\n' | sort)
  } >"$kit/MANIFEST"

  STEP="compress (xz ${xzopts[*]})"
  local tmp_out=$out.part
  mkdir -p "$(dirname "$out")"
  tar -C "$stage" --owner=0 --group=0 --numeric-owner --sort=name -cf - "$KIT_TOP" | xz "${xzopts[@]}" >"$tmp_out" ||
    die "tar | xz into $tmp_out failed"
  local size raw nlib
  size=$(stat -c %s "$tmp_out")
  raw=$(du -sb "$kit" | cut -f1)
  nlib=${#packed[@]}

  echo "gpu-kit pack summary"
  echo "  build:    $build"
  echo "  graphs:   ${graphs[*]}"
  for p in "${!plugin_of[@]}"; do echo "  plugin:   $(basename "$p") ($(human "$(stat -c %s "$kit/lib/ibrflow/plugins/$(basename "$p")")")): ${plugin_types[$p]% }"; done | sort
  echo "  not packed: $(cd "$plugdir" && for p in *.so; do [ -n "${plugin_of[$plugdir/$p]:-}" ] || printf '%s ' "$p"; done)"
  echo "  libraries: $nlib, $(human "$(du -cb "$kit"/lib/*.so* | tail -1 | cut -f1)") (glibc's own not packed; needs glibc >= $glibc_need, ld.so $interp)"
  echo "  largest:"
  (cd "$kit/lib" && du -b -- *.so* | sort -rn | sed -n 1,12p) | while read -r s n; do printf '    %10s  %s\n' "$(human "$s")" "$n"; done
  echo "  unpacked: $(human "$raw"), archive: $(human "$size") ($size bytes), limit $max_mib MiB"
  if ((size > max_mib * 1048576)); then
    rm -f "$tmp_out"
    die "the kit is $(human "$size"), over the $max_mib MiB limit; nothing written to $out"
  fi
  mv "$tmp_out" "$out"
  echo "  wrote:    $out"
}

# ---------------------------------------------------------------- run

# Path of a shared library NAME the target's loader would find, or nothing.
find_system_lib() {
  local name=$1 d n rest ldc=""
  local -a path_dirs=()
  IFS=: read -r -a path_dirs <<<"${LD_LIBRARY_PATH_ORIG:-}"
  for d in "${path_dirs[@]}"; do
    [ -n "$d" ] && [ -e "$d/$name" ] && { echo "$d/$name"; return 0; }
  done
  if command -v ldconfig >/dev/null 2>&1; then ldc=ldconfig
  elif [ -x /sbin/ldconfig ]; then ldc=/sbin/ldconfig
  fi
  if [ -n "$ldc" ]; then
    while read -r n rest; do
      [ "$n" = "$name" ] && [[ $rest == *x86-64* && $rest == *" => "* ]] && { echo "${rest##* => }"; return 0; }
    done < <("$ldc" -p 2>/dev/null || true)
  fi
  for d in /usr/lib/x86_64-linux-gnu /usr/lib64 /usr/lib /lib/x86_64-linux-gnu /lib64 /usr/local/nvidia/lib64 \
    /usr/local/nvidia/lib /usr/local/lib; do
    [ -e "$d/$name" ] && { echo "$d/$name"; return 0; }
  done
  return 1
}

# Vendor JSONs: glvnd's default folders, then where the NVIDIA container
# toolkit mounts the driver (read-only /usr/local/nvidia).
EGL_DEFAULT_DIRS=(/etc/glvnd/egl_vendor.d /usr/share/glvnd/egl_vendor.d)
EGL_EXTRA_DIRS=(/usr/local/nvidia/share/glvnd/egl_vendor.d)

# Library of a vendor JSON, as the loader would find it, or MISSING.
vendor_lib() {
  local j=$1 lib
  lib=$(sed -n 's/.*"library_path"[[:space:]]*:[[:space:]]*"\([^"]*\)".*/\1/p' "$j" | sed -n 1p)
  if [ -z "$lib" ]; then echo MISSING
  elif [[ $lib == /* ]]; then if [ -e "$lib" ]; then echo "$lib"; else echo MISSING; fi
  else find_system_lib "$lib" || echo MISSING
  fi
}

# Picks the EGL vendor driver(s) of this machine for glvnd: the vendor JSONs
# whose library exists; sets __EGL_VENDOR_LIBRARY_DIRS when they are not all
# in glvnd's default folders (or writes JSONs when there are none at all) and
# puts each vendor library's folder on LD_LIBRARY_PATH, after the kit.
setup_egl_vendor() {
  local tmp=$1 d j lib use_dirs=() extra=0 libdirs=""
  if [ -n "${__EGL_VENDOR_LIBRARY_FILENAMES:-}" ]; then
    note "EGL vendors: __EGL_VENDOR_LIBRARY_FILENAMES=$__EGL_VENDOR_LIBRARY_FILENAMES (given)"
    return 0
  fi
  local dirs=()
  if [ -n "${__EGL_VENDOR_LIBRARY_DIRS:-}" ]; then
    IFS=: read -r -a dirs <<<"$__EGL_VENDOR_LIBRARY_DIRS"
  else
    dirs=("${EGL_DEFAULT_DIRS[@]}" "${EGL_EXTRA_DIRS[@]}")
  fi
  for d in "${dirs[@]}"; do
    local used=0
    for j in "$d"/*.json; do
      [ -f "$j" ] || continue
      lib=$(vendor_lib "$j")
      note "EGL vendor: $j -> $lib"
      [ "$lib" = MISSING ] && continue
      used=1
      libdirs+=":${lib%/*}"
    done
    if ((used)); then
      use_dirs+=("$d")
      [[ " ${EGL_DEFAULT_DIRS[*]} " == *" $d "* ]] || extra=1
    fi
  done
  if ((${#use_dirs[@]} == 0)); then
    # No usable vendor JSON: write one for the driver library we can find.
    local vd=$tmp/egl_vendor.d name
    mkdir -p "$vd"
    for name in 10_nvidia:libEGL_nvidia.so.0 50_mesa:libEGL_mesa.so.0; do
      lib=$(find_system_lib "${name#*:}") || continue
      printf '{\n  "file_format_version" : "1.0.0",\n  "ICD" : { "library_path" : "%s" }\n}\n' "$lib" >"$vd/${name%%:*}.json"
      note "EGL vendor: wrote $vd/${name%%:*}.json -> $lib"
      libdirs+=":${lib%/*}"
    done
    compgen -G "$vd/*.json" >/dev/null || die "no EGL driver: no glvnd vendor JSON with an existing library in" \
      "${dirs[*]}, and neither libEGL_nvidia.so.0 nor libEGL_mesa.so.0 on this machine (in an NVIDIA container" \
      "set NVIDIA_DRIVER_CAPABILITIES=graphics,compute,utility or all, so the driver's EGL library is mounted)"
    use_dirs=("$vd")
    extra=1
  fi
  if ((extra)); then
    __EGL_VENDOR_LIBRARY_DIRS=$(IFS=:; echo "${use_dirs[*]}")
    export __EGL_VENDOR_LIBRARY_DIRS
    note "EGL vendors: __EGL_VENDOR_LIBRARY_DIRS=$__EGL_VENDOR_LIBRARY_DIRS"
  fi
  # The vendor libraries' own dependencies (libnvidia-eglcore...) sit beside them.
  LD_LIBRARY_PATH+=$libdirs
}

# Unpacks the .tar.xz SRC into DIR with xz, or else Python's lzma module (the
# GPU image has python3; a minimal Debian has neither).
unpack() {
  local src=$1 dir=$2
  if command -v xz >/dev/null 2>&1; then
    xz -dc -- "$src" | tar -xf - -C "$dir" || die "cannot unpack $src into $dir (xz -dc | tar -x)"
  elif command -v python3 >/dev/null 2>&1 && python3 -c 'import lzma' 2>/dev/null; then
    note "no xz here: unpacking with python3's lzma"
    python3 -c 'import lzma, shutil, sys
with lzma.open(sys.argv[1]) as f: shutil.copyfileobj(f, sys.stdout.buffer, 1 << 20)' "$src" | tar -xf - -C "$dir" ||
      die "cannot unpack $src into $dir (python3 lzma | tar -x)"
  else
    die "cannot unpack $src: this machine has neither xz nor python3 with lzma (copy xz here, or unpack the kit" \
      "elsewhere and pass the folder $KIT_TOP as KIT)"
  fi
}

version_ge() { # version_ge 2.36 2.31
  [ "$(printf '%s\n%s\n' "$1" "$2" | sort -t. -k1,1n -k2,2n -k3,3n | sed -n 1p)" = "$2" ]
}

secs() { # secs T0_NS T1_NS -> "12.3"
  local d=$((($2 - $1) / 100000000))
  echo "$((d / 10)).$((d % 10))"
}

manifest_value() { sed -n "s/^$1 //p" "$2" | sed -n 1p; }

# Checks that every ELF of the kit resolves with the kit's library path, and
# that libstdc++ / libgcc_s come from the kit.
preflight() {
  local kit=$1 interp=$2 f out bad=0 line
  for f in "$kit/bin/ibrflow" "$kit"/lib/ibrflow/plugins/*.so; do
    out=$("$interp" --list "$f" 2>&1) ||
      die "the kit is incomplete for this machine: $interp --list $f: $(grep -m1 -E 'error|not found' <<<"$out" || echo "$out")"
    while IFS= read -r line; do
      case "$line" in
        *"not found"*) note "$f: $line"; bad=1 ;;
        *"libstdc++.so.6 => "* | *"libgcc_s.so.1 => "*)
          [[ $line == *" => $kit/lib/"* ]] || { note "$f: $line (expected inside $kit/lib)"; bad=1; } ;;
      esac
    done <<<"$out"
  done
  ((bad == 0)) || die "the kit is incomplete for this machine (libraries listed above)"
  out=$(for f in "$kit/bin/ibrflow" "$kit"/lib/ibrflow/plugins/*.so; do "$interp" --list "$f"; done 2>&1 |
    grep -E 'libstdc\+\+|libgcc_s|libEGL|libOpenGL|libGLdispatch' | sed 's/^[[:space:]]*//; s/ (0x[0-9a-f]*)//' | sort -u)
  while IFS= read -r line; do note "uses $line"; done <<<"$out"
}

print_table() {
  local csv=$1 header idx_name=-1 idx_psnr=-1 idx_med=-1 idx_p95=-1 idx_fps=-1 idx_gpu=-1 i
  local -a cols
  IFS= read -r header <"$csv" || die "empty report $csv"
  IFS=, read -r -a cols <<<"$header"
  for i in "${!cols[@]}"; do
    case "${cols[$i]}" in
      name) idx_name=$i ;; psnr) idx_psnr=$i ;; frame_ms_median) idx_med=$i ;;
      frame_ms_p95) idx_p95=$i ;; fps) idx_fps=$i ;; gpu_ms_median) idx_gpu=$i ;;
    esac
  done
  for i in $idx_name $idx_psnr $idx_med $idx_p95 $idx_fps; do
    ((i >= 0)) || die "$csv lacks a column (needs name, psnr, frame_ms_median, frame_ms_p95, fps): $header"
  done
  fmt() { if [ -n "$1" ]; then printf "%.${2}f" "$1"; else printf -- '-'; fi; }
  # GPU time per frame (GL timer queries), where the report has it.
  local gpu_head="" gpu=""
  ((idx_gpu < 0)) || gpu_head="gpu ms med"
  printf '%-20s %8s %13s %13s %9s %11s\n' method "PSNR dB" "frame ms med" "frame ms p95" fps "$gpu_head"
  local line rows=0
  while IFS= read -r line; do
    [ -n "$line" ] || continue
    IFS=, read -r -a cols <<<"$line,"
    ((idx_gpu < 0)) || gpu=$(fmt "${cols[$idx_gpu]}" 3)
    printf '%-20s %8s %13s %13s %9s %11s\n' "${cols[$idx_name]}" "$(fmt "${cols[$idx_psnr]}" 2)" \
      "$(fmt "${cols[$idx_med]}" 3)" "$(fmt "${cols[$idx_p95]}" 3)" "$(fmt "${cols[$idx_fps]}" 1)" "$gpu"
    rows=$((rows + 1))
  done < <(tail -n +2 "$csv")
  ((rows > 0)) || die "$csv has no method rows"
}

cmd_run() {
  [ $# -ge 1 ] || die "run: which kit? usage: gpu-kit.sh run KIT.tar.xz [-- ibrflow run args]"
  case "$1" in -h | --help) usage; exit 0 ;; esac
  local src=$1
  shift
  if [ $# -gt 0 ]; then
    [ "$1" = "--" ] || die "run: extra ibrflow args go after '--' (got '$1')"
    shift
  fi
  STEP=run
  export LC_ALL=C
  need tar mktemp timeout date
  [ -e "$src" ] || die "kit '$src' does not exist"

  local tmp
  tmp=$(mktemp -d "${TMPDIR:-/tmp}/ibrflow-gpu-kit.XXXXXX") || die "cannot make a temp folder in ${TMPDIR:-/tmp}"
  if [ "${GPU_KIT_KEEP:-0}" = 1 ]; then
    note "keeping $tmp"
  else
    # shellcheck disable=SC2064 # expand now
    trap "rm -rf '$tmp'" EXIT
  fi
  local kit t0
  t0=$(date +%s%N)
  if [ -d "$src" ]; then
    kit=$(cd "$src" && pwd)
    [ -f "$kit/MANIFEST" ] || die "folder '$src' is not an unpacked kit (no MANIFEST)"
  else
    STEP="unpack $src"
    unpack "$src" "$tmp"
    kit=$tmp/$KIT_TOP
    [ -f "$kit/MANIFEST" ] || die "$src holds no $KIT_TOP/MANIFEST: not a gpu-kit archive"
  fi
  local interp glibc_min have_glibc graph
  interp=$(manifest_value interp "$kit/MANIFEST")
  glibc_min=$(manifest_value glibc_min "$kit/MANIFEST")
  graph=$kit/${GPU_KIT_GRAPH:-graphs/benchmark.json}
  [ -f "$graph" ] || die "no graph $graph in the kit"
  [ -x "$interp" ] || die "this machine has no $interp (the kit is for x86-64 glibc Linux)"
  have_glibc=$(getconf GNU_LIBC_VERSION 2>/dev/null | sed 's/^glibc //' || true)
  if [ -n "$have_glibc" ] && [ -n "$glibc_min" ] && ! version_ge "$have_glibc" "$glibc_min"; then
    die "this machine's glibc is $have_glibc, the kit needs >= $glibc_min (build it on an older system)"
  fi

  STEP="environment"
  export LD_LIBRARY_PATH_ORIG=${LD_LIBRARY_PATH:-}
  # The kit first; the machine's own path after it (NVIDIA containers put the
  # driver in /usr/local/nvidia/lib64 through LD_LIBRARY_PATH).
  export LD_LIBRARY_PATH=$kit/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
  unset IBRFLOW_PLUGIN_PATH
  export IBRFLOW_CACHE=$tmp/cache
  export HOME=${HOME:-$tmp}
  setup_egl_vendor "$tmp"
  STEP=preflight
  preflight "$kit" "$interp"

  STEP="ibrflow run"
  local limit=${GPU_KIT_TIMEOUT:-290} rc=0 t1 t2
  local out=$tmp/out log=$tmp/run.log
  note "running: ibrflow run ${graph#"$kit"/} $* (limit ${limit}s)"
  t1=$(date +%s%N)
  timeout --kill-after=10 "$limit" "$kit/bin/ibrflow" run "$graph" --plugin-dir "$kit/lib/ibrflow/plugins" \
    --out "$out" --cache "$tmp/cache" "$@" >"$log" 2>&1 || rc=$?
  t2=$(date +%s%N)
  if ((rc != 0)); then
    tail -n 40 "$log" >&2
    ((rc == 124 || rc == 137)) && die "ibrflow run took more than ${limit}s (log tail above)"
    die "ibrflow run failed with exit code $rc (log tail above)"
  fi

  STEP="read the report"
  local csv=$out/report/report/report.csv
  [ -f "$csv" ] || { tail -n 20 "$log" >&2; die "the run wrote no $csv"; }
  local renderers=() r f
  while IFS= read -r f; do
    r=$(sed -n 's/.*"renderer"[[:space:]]*:[[:space:]]*"\([^"]*\)".*/\1/p' "$f" | sed -n 1p)
    [ -n "$r" ] && renderers+=("$r")
  done < <(find "$out" "$tmp/cache" -name renders.json 2>/dev/null)
  [ ${#renderers[@]} -gt 0 ] || die "no renders.json with a \"renderer\" under $out or $tmp/cache"
  local renderer
  renderer=$(printf '%s\n' "${renderers[@]}" | sort -u | paste -sd'|')

  echo
  echo "ibrflow benchmark ($(basename "$graph")${*:+, $*})"
  print_table "$csv"
  echo "GL renderer: $renderer"
  echo "ibrflow run: $(secs "$t1" "$t2") s; with unpack and checks: $(secs "$t0" "$t2") s"

  if [ -n "${GPU_KIT_RESULTS:-}" ]; then
    mkdir -p "$GPU_KIT_RESULTS" || die "cannot make $GPU_KIT_RESULTS"
    cp "$out"/report/report/report.* "$log" "$GPU_KIT_RESULTS/"
    [ -f "$out/run_report.json" ] && cp "$out/run_report.json" "$GPU_KIT_RESULTS/"
    echo "$renderer" >"$GPU_KIT_RESULTS/renderer.txt"
    note "results copied to $GPU_KIT_RESULTS"
  fi
}

case "${1:-}" in
  pack) shift; cmd_pack "$@" ;;
  run) shift; cmd_run "$@" ;;
  -h | --help | help) usage ;;
  "") usage >&2; exit 2 ;;
  *) die "unknown command '$1' (pack or run)" ;;
esac
