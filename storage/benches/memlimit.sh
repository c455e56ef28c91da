#!/usr/bin/env bash
# Gathering from maps larger than the memory the process may use (issue 4, figure 4).
#
# A child of this process's own cgroup-v1 memory group gets a hard limit on memory and
# memory+swap (which also caps page cache and mmap residency, unlike `ulimit -v`); the
# kNN run is started inside it, and the group is removed afterwards. Skips (exit 0) where
# the group cannot be created.
#
# Usage: [QUERIES=20000] storage/benches/memlimit.sh [N photons (default 1e7)] [limit MiB (default 64)]
set -euo pipefail
N="${1:-10000000}"
LIMIT_MIB="${2:-64}"
QUERIES="${QUERIES:-20000}"
cd "$(dirname "$0")/../.."
DIR="${PMAP_BENCH_DIR:-target/pmapbench}"
mkdir -p "$DIR"
cargo build --release -q -p radphoton-storage --example pmapbench
BIN=target/release/examples/pmapbench

mem_cg="$(awk -F: '$2 == "memory" { print $3 }' /proc/self/cgroup)"
parent="/sys/fs/cgroup/memory${mem_cg}"
cg="$parent/radphoton-memlimit-$$"
if ! mkdir "$cg" 2>/dev/null; then
    echo "memlimit: cannot create a memory cgroup under $parent; skipped"
    exit 0
fi
trap 'rmdir "$cg" 2>/dev/null || true' EXIT
limit=$((LIMIT_MIB << 20))
echo "$limit" > "$cg/memory.limit_in_bytes"
echo "$limit" > "$cg/memory.memsw.limit_in_bytes" 2>/dev/null || true

echo "# $(date -u), $(nproc) cores, load: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "# cgroup limit ${LIMIT_MIB} MiB (memory and memory+swap)"
echo "| map | file MB | cache budget | queries/s | peak cgroup MiB | limit hits |"
echo "|---|---|---|---|---|---|"
for enc in raw zstd:3+shuffle; do
    map="$DIR/memlimit-$N-${enc//[:+]/_}.gpm"
    [ -f "$map" ] || "$BIN" build "$N" "$map" "$enc" 64 > /dev/null
    size=$(( $(stat -c %s "$map") / 1000000 ))
    for cache_mib in 4 16; do
        echo 0 > "$cg/memory.max_usage_in_bytes" 2>/dev/null || true
        # Drop this map's pages from the page cache first where allowed (root), so the run
        # starts cold and must fault the map in under the limit.
        sync; echo 1 > /proc/sys/vm/drop_caches 2>/dev/null || true
        out=$(sh -c 'echo $$ > "$1/cgroup.procs"; shift; exec "$@"' sh "$cg" \
            "$BIN" knn "$map" 50 "$QUERIES" 1 $((cache_mib << 20)))
        qps=$(echo "$out" | grep -o '[0-9.]* queries/s' | head -1 | cut -d' ' -f1)
        peak=$(( $(cat "$cg/memory.max_usage_in_bytes") >> 20 ))
        hits=$(cat "$cg/memory.failcnt")
        echo "| $enc 1e$(( ${#N} - 1 )) | $size | $cache_mib MiB | ${qps:-?} | $peak | $hits |"
    done
done
