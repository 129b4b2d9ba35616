#!/usr/bin/env bash
# brick-convert against the tools a user would otherwise use to make a chunked
# (64^3), compressed, multiresolution copy of a volume -- h5py and h5repack with
# HDF5 LZ4/Blosc filter plugins, zarr + numcodecs, netCDF-4 + nccopy (deflate),
# OpenVDB's vdb_lod -- on the same raw input, in the same run. Wall time and peak
# RSS from /usr/bin/time -v (medians of RUNS runs, page cache warm: the input is
# read once before every run), output size as the sum of the output's file sizes.
# Writes bench/results/peers-<NAME>.md (and prints it).
#
#   bench/peers/run.sh [-b BUILD_DIR] [-n RUNS] [-o NAME] [-p PEER,PEER,...] [INPUT]
#
#   INPUT  synth:NAME:XxYxZ:TYPE            generated once by brick-convert, exported as raw
#                                           (default synth:ct:1024x1024x512:u16, 1 GiB)
#          raw:PATH:XxYxZ:TYPE[:SX,SY,SZ]   an existing raw file (little-endian, x fastest)
#          FILE                             anything brick-convert reads (e.g.
#                                           /usr/share/mricron/templates/ch2.nii.gz): converted
#                                           once without compression and exported as raw
#   -n RUNS  runs per tool, median reported (3)      -o NAME  results/peers-NAME.md
#   -p LIST  only these rows (ids as printed by -p help); brick-* rows are always useful
#   BENCH_DIR=DIR  work directory (default: a new one under $TMPDIR, removed at the end)
#
# Needs bench/peers/setup.sh (Debian packages) and a Release build of the tools.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="$root/build"
runs=3
name=""
only=""
while getopts "b:n:o:p:h" opt; do
  case "$opt" in
    b) build="$OPTARG" ;;
    n) runs="$OPTARG" ;;
    o) name="$OPTARG" ;;
    p) only="$OPTARG" ;;
    *) sed -n '2,24p' "$0"; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
input="${1:-synth:ct:1024x1024x512:u16}"
convert="$build/tools/converter/brick-convert"
inspect="$build/tools/inspect/brick-inspect"
PY=/usr/bin/python3  # Debian's python3 (python3-h5py, ...), not a pyenv/venv one earlier on PATH
export HDF5_PLUGIN_PATH=/usr/lib/x86_64-linux-gnu/hdf5/serial/plugins
for t in "$convert" "$inspect" /usr/bin/time h5repack nccopy vdb_lod "$PY"; do
  command -v "$t" >/dev/null || { echo "missing $t (build the tools; run bench/peers/setup.sh)" >&2; exit 1; }
done
work="${BENCH_DIR:-$(mktemp -d -p "${TMPDIR:-/tmp}" peers.XXXXXX)}"
mkdir -p "$work"
[ -n "${BENCH_DIR:-}" ] || trap 'rm -rf "$work"' EXIT
load_before="$(uptime)"
log() { echo "[peers] $*" >&2; }

# ---- input: one raw file that every tool reads --------------------------------
raw="$work/input.raw"
spacing=""
case "$input" in
  raw:*)
    IFS=: read -r _ rawpath dims type sp <<<"$input"
    raw="$rawpath"
    dims_csv="${dims//x/,}"
    spacing="${sp:-1,1,1}"
    src_desc="raw file $rawpath ($dims $type)"
    ;;
  *)
    log "preparing raw input from $input"
    "$convert" "$input" --codec none -q -o "$work/gen.brick"
    "$inspect" "$work/gen.brick" --extract-level 0 -o "$raw" -q
    read -r dims_csv type spacing < <("$inspect" "$work/gen.brick" --json | "$PY" -c '
import json, sys
d = json.load(sys.stdin)
print(",".join(map(str, d["dims"])), d["voxel_type"], ",".join(repr(float(s)) for s in d["spacing"]))')
    rm -f "$work/gen.brick"
    if [[ "$input" == synth:* ]]; then src_desc="$input"; else src_desc="$input (${dims_csv//,/x} $type)"; fi
    ;;
esac
[ "${type}" != "${type#[uif][0-9]}" ] && type="$("$PY" -c "print({'u':'uint','i':'int','f':'float'}['${type:0:1}'] + '${type:1}')")"
bytes=$(stat -L -c %s "$raw")
if [ -z "$name" ]; then
  case "$input" in
    synth:*) IFS=: read -r _ sname _ _ <<<"$input"; name="$sname-${dims_csv//,/x}-$type" ;;
    raw:*) name="$(basename "${rawpath%.*}")-${dims_csv//,/x}-$type" ;;
    *) b="$(basename "$input")"; name="${b%%.*}-${dims_csv//,/x}-$type" ;;
  esac
fi

# ---- the schedule: brick-convert's own levels, for the Python pyramids ----------
ref="$work/ref.brick"
"$convert" "$raw" --dims "$dims_csv" --type "$type" --spacing "$spacing" --codec lz4 --ghost 0 -q -o "$ref"
"$inspect" "$ref" --json >"$work/levels.json"
nlevels=$("$PY" -c "import json; print(len(json.load(open('$work/levels.json'))['levels']))")
schedule=$("$PY" -c "
import json; d = json.load(open('$work/levels.json'))
print(' -> '.join('x'.join(map(str, l['dims'])) for l in d['levels']))")
for k in $(seq 0 $((nlevels - 1))); do "$inspect" "$ref" --extract-level "$k" -o "$work/ref$k.raw" -q; done
rm -f "$ref"
chunks() {  # chunks SEP PREFIX-STYLE: per level, min(64, extent) per axis, for h5repack / nccopy
  "$PY" - "$work/levels.json" "$1" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
for k, l in enumerate(d["levels"]):
    x, y, z = (min(64, n) for n in l["dims"])
    if sys.argv[2] == "h5repack":
        print(f"-l level{k}:CHUNK={z}x{y}x{x}", end=" ")
    else:
        print(f"z{k}/{z},y{k}/{y},x{k}/{x}", end="," if k + 1 < len(d["levels"]) else "\n")
EOF
}
h5chunks="$(chunks h5repack)"
ncchunks="$(chunks nccopy)"
common="--raw $raw --levels @$work/levels.json --type $type"
cores=$(nproc)

# ---- the rows: id | what it does | threads | output | check | step;;step... ------
rows=()
row() { rows+=("$1|$2|$3|$4|$5|$6"); }
bc="$convert $raw --dims $dims_csv --type $type --spacing $spacing --brick 64 -q"
o="$work/out"
row brick-lz4 "brick-convert --codec lz4 (ghost 1, the default), 64^3 bricks, mean pyramid" "$cores" "$o.brick" brick "$bc --codec lz4 -o $o.brick"
row brick-lz4-g0 "brick-convert --codec lz4 --ghost 0 (no ghost shell, like the peers)" "$cores" "$o.brick" brick "$bc --codec lz4 --ghost 0 -o $o.brick"
row brick-lz4-g0-t1 "brick-convert --codec lz4 --ghost 0 --threads 1" 1 "$o.brick" brick "$bc --codec lz4 --ghost 0 --threads 1 -o $o.brick"
row brick-zstd1 "brick-convert --codec zstd:1 (ghost 1)" "$cores" "$o.brick" brick "$bc --codec zstd:1 -o $o.brick"
row brick-zstd1-g0 "brick-convert --codec zstd:1 --ghost 0" "$cores" "$o.brick" brick "$bc --codec zstd:1 --ghost 0 -o $o.brick"
row h5py-lz4 "h5py: pyramid.py streams level 0 + mean pyramid into 64^3 chunks, HDF5 LZ4 plugin (32004)" 1 "$o.h5" pyr \
  "$PY $here/h5py_peer.py $common --filter lz4 --out $o.h5"
row h5py-blosc-lz4 "h5py as above, Blosc plugin (32001): lz4 clevel 5 + shuffle" 1 "$o.h5" pyr \
  "$PY $here/h5py_peer.py $common --filter blosc-lz4 --out $o.h5"
row h5py-blosc-zstd1 "h5py as above, Blosc plugin (32001): zstd clevel 1 + shuffle" 1 "$o.h5" pyr \
  "$PY $here/h5py_peer.py $common --filter blosc-zstd --out $o.h5"
row h5repack-lz4 "h5py writes level 0 + mean pyramid contiguous, uncompressed; h5repack -l CHUNK=64^3 -f UD=32004 (LZ4)" 1 "$o.h5" pyr \
  "$PY $here/h5py_peer.py $common --filter none --contiguous --out $o.plain.h5;;h5repack $h5chunks -f UD=32004,0,1,0 $o.plain.h5 $o.h5;;rm -f $o.plain.h5"
row h5repack-blosc-lz4 "as above; h5repack -f UD=32001 (Blosc lz4 clevel 5 + shuffle)" 1 "$o.h5" pyr \
  "$PY $here/h5py_peer.py $common --filter none --contiguous --out $o.plain.h5;;h5repack $h5chunks -f UD=32001,0,7,0,0,0,0,5,1,1 $o.plain.h5 $o.h5;;rm -f $o.plain.h5"
row zarr-blosc-lz4 "zarr v2 DirectoryStore, pyramid.py, 64^3 chunks, numcodecs Blosc lz4 clevel 5 + shuffle" "$cores" "$o.zarr" pyr \
  "$PY $here/zarr_peer.py $common --codec blosc-lz4 --out $o.zarr"
row zarr-blosc-zstd1 "zarr as above, Blosc zstd clevel 1 + shuffle" "$cores" "$o.zarr" pyr \
  "$PY $here/zarr_peer.py $common --codec blosc-zstd --out $o.zarr"
row zarr-lz4 "zarr as above, numcodecs LZ4 (no shuffle)" 1 "$o.zarr" pyr \
  "$PY $here/zarr_peer.py $common --codec lz4 --out $o.zarr"
row nccopy-d1 "netCDF4-python writes level 0 + mean pyramid contiguous (netCDF-4); nccopy -k nc4 -d 1 -s -c 64^3" 1 "$o.nc" pyr \
  "$PY $here/netcdf_peer.py $common --out $o.plain.nc;;nccopy -k nc4 -d 1 -s -c $ncchunks $o.plain.nc $o.nc;;rm -f $o.plain.nc"
row vdb_lod "pyopenvdb copies the raw into a float32 FloatGrid .vdb; vdb_lod -range 0-$((nlevels - 1)) (full-weighting restriction, not a 2x2x2 mean; 8^3 leaves, not 64^3 chunks)" "$cores" "$o.lod.vdb" vdb \
  "$PY $here/vdb_peer.py $common --out $o.vdb;;vdb_lod $o.vdb $o.lod.vdb -range 0-$((nlevels - 1));;rm -f $o.vdb"
if [ "$only" = help ]; then for r in "${rows[@]}"; do echo "${r%%|*}"; done; exit 0; fi

tree_bytes() { [ -e "$1" ] && find "$1" -type f -printf '%s\n' | awk '{s+=$1} END {print s+0}' || echo 0; }
median() { sort -g | awk '{a[NR]=$1} END {if (NR==0) print "nan"; else print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
elapsed() {  # seconds from /usr/bin/time -v's "Elapsed (wall clock) time (h:mm:ss or m:ss): ..."
  awk -F': ' '/Elapsed \(wall clock\)/ {n=split($2,p,":"); s=0; for(i=1;i<=n;i++) s=s*60+p[i]; print s}' "$1"
}
maxrss() { awk -F': ' '/Maximum resident set size/ {print $2}' "$1"; }

results="$work/results.tsv"
: >"$results"
for r in "${rows[@]}"; do
  IFS='|' read -r id what threads out check steps <<<"$r"
  if [ -n "$only" ] && [[ ",$only," != *",$id,"* ]]; then continue; fi
  load1=$(cut -d' ' -f1 /proc/loadavg)
  IFS=$'\n' read -r -d '' -a step_list < <(awk 'BEGIN{RS=";;"} {sub(/\n$/,""); print}' <<<"$steps"; printf '\0')
  tot=() rss=() per_step=() status=ok note=""
  for run in $(seq "$runs"); do
    rm -rf "$out" "$work"/out.*
    cat "$raw" >/dev/null
    t_sum=0 r_max=0 i=0
    : >"$work/run.err"
    for s in "${step_list[@]}"; do
      if ! /usr/bin/time -v -o "$work/t" bash -c "$s" >"$work/step.out" 2>"$work/step.err"; then
        status=failed
        note="$(grep -v '^\s*$' "$work/step.err" | tail -n 2 | tr '\n|' ' /' | cut -c1-300)"
        break 2
      fi
      cat "$work/step.err" >>"$work/run.err"
      t=$(elapsed "$work/t"); m=$(maxrss "$work/t")
      t_sum=$(awk -v a="$t_sum" -v b="$t" 'BEGIN {print a+b}')
      [ "$m" -gt "$r_max" ] && r_max=$m
      per_step[i]="${per_step[i]:-} $t"
      i=$((i + 1))
    done
    tot+=("$t_sum"); rss+=("$r_max")
    log "$id run $run: ${t_sum} s, peak RSS $((r_max / 1024)) MiB"
  done
  size=0 steps_desc="" check_res="-"
  if [ "$status" = ok ]; then
    size=$(tree_bytes "$out")
    i=0
    for s in "${step_list[@]}"; do
      tool=$(awk '{print ($1 ~ /python3$/) ? $2 : $1}' <<<"$s"); tool=$(basename "$tool")
      med=$(tr ' ' '\n' <<<"${per_step[i]}" | grep . | median)
      [[ "$tool" == rm ]] || steps_desc+="${steps_desc:+ + }$tool $(printf '%.2f' "$med")"
      i=$((i + 1))
    done
    case "$check" in
      brick) "$inspect" "$out" --verify -q >/dev/null 2>&1 && check_res="brick-inspect --verify ok" || check_res="VERIFY FAILED" ;;
      pyr) check_res="levels == brickfmt: $("$PY" "$here/verify.py" "$out" "$work/ref" --levels "@$work/levels.json" --type "$type" 2>&1 | tail -n 1 | tr '|' '/')" ;;
      vdb) check_res="$(vdb_print "$out" 2>/dev/null | grep -c . || true) grids ($(vdb_print "$out" 2>/dev/null | awk '{print $1}' | tr '\n' ' '| sed 's/ $//'))" ;;
    esac
    note="$(grep '^peer-info' "$work/run.err" 2>/dev/null | tail -n 1 | cut -c11- || true)"
  fi
  t_med=$(printf '%s\n' "${tot[@]}" | median)
  r_med=$(printf '%s\n' "${rss[@]}" | median)
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$id" "$what" "$threads" "$status" "$t_med" "$r_med" "$size" "$steps_desc" "$check_res" "$load1" "$note" >>"$results"
  rm -rf "$out" "$work"/out.*
done
load_after="$(uptime)"

# ---- report ---------------------------------------------------------------------
pkgver() { dpkg-query -W -f='${Version}' "$1" 2>/dev/null || echo "not installed"; }
report="$work/report.md"
{
  echo "# Peers: $name"
  echo
  echo "Input: $src_desc, as one raw file of $bytes bytes ($(awk -v b="$bytes" 'BEGIN {printf "%.2f GiB", b/1073741824}')) that every tool reads;"
  echo "level schedule (brick-convert's, spacing $spacing): $schedule ($nlevels levels)."
  echo "Medians of $runs runs per row; page cache warm (the input is read once before every run; outputs are"
  echo "written to the page cache, no fsync). Wall time and peak RSS from \`/usr/bin/time -v\`; a row of several steps"
  echo "adds their times and takes the largest peak RSS. Output = sum of the output's file sizes (a zarr directory"
  echo "counts its files). Generated by \`bench/peers/run.sh -n $runs${only:+ -p $only} $input\` on $(date -u '+%Y-%m-%d %H:%M UTC'),"
  echo "with the tools in \`$build\` (brick-convert built $(date -u -r "$convert" '+%Y-%m-%d %H:%M UTC'); checkout HEAD $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo '?'))."
  echo
  bash "$here/machine.sh" "$work"
  echo "Load: before \`${load_before# }\`; after \`${load_after# }\`; the 1-minute load when each row started is in its row."
  [ "$(awk '{print ($1 > 0.5) ? 1 : 0}' <<<"${load_before##*average: }")" = 1 ] && \
    echo "The machine was shared with other work during this run (load > 0.5 before it started): times are noisy; rerun on a quiet machine."
  echo
  echo "Versions: python3 $($PY -c 'import sys; print(sys.version.split()[0])'), numpy $(pkgver python3-numpy), h5py $(pkgver python3-h5py) (HDF5 $(pkgver hdf5-tools)),"
  echo "hdf5-filter-plugin $(pkgver hdf5-filter-plugin), hdf5-filter-plugin-blosc-serial $(pkgver hdf5-filter-plugin-blosc-serial), zarr $(pkgver python3-zarr),"
  echo "numcodecs $(pkgver python3-numcodecs), netCDF4-python $(pkgver python3-netcdf4), netcdf-bin (nccopy) $(pkgver netcdf-bin), OpenVDB (vdb_lod, pyopenvdb) $(pkgver libopenvdb-tools)."
  echo
  echo "| id | what it does | threads | seconds | steps (median s each) | input MB/s | peak RSS MiB | output MiB | input/output | time / fastest peer | check | load |"
  echo "| --- | --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | --- | ---: |"
  fastest=$(awk -F'\t' '$1 !~ /^brick-/ && $4=="ok" {print $5, $1}' "$results" | sort -g | head -n 1)
  ft=${fastest%% *}; fid=${fastest#* }
  while IFS=$'\t' read -r id what threads status t r size steps check load1 note; do
    if [ "$status" != ok ]; then
      echo "| $id | $what | $threads | failed | - | - | - | - | - | - | $note | $load1 |"
      continue
    fi
    awk -v id="$id" -v w="$what" -v th="$threads" -v t="$t" -v r="$r" -v s="$size" -v b="$bytes" -v st="$steps" \
      -v c="$check" -v ft="${ft:-0}" -v l="$load1" 'BEGIN {
        rel = (ft > 0) ? sprintf("%.2f", t/ft) : "-"
        printf "| %s | %s | %s | %.2f | %s | %.0f | %.0f | %.1f | %.2f | %s | %s | %s |\n", id, w, th, t, st, b/1e6/t, r/1024, s/1048576, (s>0 ? b/s : 0), rel, c, l }'
  done <"$results"
  echo
  if [ -n "$fastest" ]; then
    echo "Fastest peer: **$fid** ($(printf '%.2f' "$ft") s). brickfmt against it (time / fastest peer; < 1 is faster):"
    echo
    awk -F'\t' -v ft="$ft" '$1 ~ /^brick-/ && $4=="ok" {printf "- %s: %.2f s, %.2fx\n", $1, $5, $5/ft}' "$results"
    echo
    awk -F'\t' '$4=="ok" && $7>0 {print $7, $1}' "$results" | sort -g | head -n 1 | \
      awk -v b="$bytes" '{printf "Smallest output: %s, %.1f MiB (%.2fx).\n", $2, $1/1048576, b/$1}'
    echo
  fi
  notes=$(awk -F'\t' '$11 != "" && $4=="ok" {printf "- %s: %s\n", $1, $11}' "$results" | sed 's/"file": "out\.plain\./"file" (intermediate): "out.plain./')
  if [ -n "$notes" ]; then echo "What the peers reported (last run):"; echo; echo "$notes"; echo; fi
  cat <<EOF
How each peer is run (bench/peers/):

- **brick-convert**: one process; reads the raw file once in z-slabs, builds level 0 bricks and every
  coarser level in one pass (cascade), compresses in parallel, writes one \`.brick\` (index, per-brick
  min/max and checksums, histograms); memory bounded by \`--memory\` (default min(2 GiB, RAM/4)). The rows
  with ghost 1 store 66^3 voxels per 64^3 brick (about 10 % more voxels than the peers store).
- **Pyramid for h5py, h5repack, zarr, nccopy** (\`pyramid.py\`): the same schedule as brick-convert (read
  from its output) and the same exact mean (integer footprint sums from level 0, rounded once, ties to
  even); the "check" column compares every level with \`brick-inspect --extract-level\`, voxel for voxel.
  Streaming: level 0 read in 64-plane z-slabs (plain reads), each coarser level fed by the finer level's
  64-bit sums and written in whole 64-plane chunk rows; memory is about one level-0 slab plus 1.5 slabs
  of sums per level, independent of the depth.
- **h5py**: one HDF5 file, datasets \`level0..levelN\`, chunks min(64, extent) per axis, filter plugins from
  \`HDF5_PLUGIN_PATH=$HDF5_PLUGIN_PATH\` (Debian's hdf5-filter-plugin: LZ4 = 32004 without shuffle;
  hdf5-filter-plugin-blosc-serial: Blosc = 32001 with byte shuffle); HDF5 filters run single-threaded.
- **h5repack**: h5repack only rechunks and filters, so h5py first writes the pyramid contiguous and
  uncompressed (an intermediate file of about 8/7 of the input, removed at the end of each run; its time
  is included), then \`h5repack $h5chunks-f UD=...\` chunks and compresses every dataset.
- **zarr**: zarr 2 DirectoryStore (one file per chunk), arrays \`0..N\` plus an OME-NGFF-style \`multiscales\`
  attribute; Blosc with one thread per core (numcodecs).
- **nccopy**: nccopy copies a netCDF file, so netCDF4-python first writes a contiguous, uncompressed
  netCDF-4 file with variables \`level0..levelN\` (intermediate, removed; time included), then
  \`nccopy -k nc4 -d 1 -s -c $ncchunks\` rechunks it to 64^3 with shuffle + deflate level 1.
- **vdb_lod**: OpenVDB has no dense chunked layout and its Python binding no integer grid: pyopenvdb
  copies the raw volume slab by slab into a float32 \`FloatGrid\` (background 0; zero voxels become inactive,
  i.e. sparse), the whole grid in memory, and writes a \`.vdb\` (OpenVDB's default blosc + active-mask
  compression; intermediate, removed; time included); then \`vdb_lod -range 0-$((nlevels - 1))\` builds the mip
  levels with OpenVDB's MultiResGrid, whose restriction is full-weighting (a 3^3 stencil), not the 2^3
  mean, and which halves every axis (no anisotropy-aware schedule). Its output holds level 0 again as
  float32 (twice the bytes of a 16-bit input), so its size is not comparable with the others; its levels
  are not compared with brickfmt's (different filter); the check lists the grids it wrote.
EOF
} >"$report"
mkdir -p "$root/bench/results"
cp "$report" "$root/bench/results/peers-$name.md"
cat "$report"
log "wrote bench/results/peers-$name.md"
