#!/usr/bin/env bash
# Photon gathering figures (docs/gather.md): render time and error of the bundled Cornell
# box against photon count and bandwidth, bias compensation, precomputed photons,
# irradiance thresholds, and three cache budgets on zstd and raw maps; then the speed
# anchor (512 x 512, 1M global + 1M caustic photons, -ab 1 -ad 512 -as 0, bandwidth 50).
#
# Usage: benches/gather.sh [work-dir]   (default: out/gather-bench)
#   RES=128      picture size of the table runs
#   AD=64        -ad of the table runs
#   ANCHOR=1     also run the 512 x 512 speed anchor (ANCHOR_AD=512: RADIANCE's -ad; without
#                an irradiance cache that is about an hour on 2 loaded cores, so a smaller
#                ANCHOR_AD measures the rate and the time scales with it)
#   BUILD=0      skip the release build (binaries already in target/release)
#   CACHE_RES=32 picture size of the cache-budget table (a 1 MiB budget holds less than
#                two 600 KB blocks of each zstd map, so nearly every gather decompresses a
#                block: at 128 x 128 that row alone took over 11 minutes)
# Error = relative RMS pixel difference and mean relative difference of the brightness
# against a reference render from independent maps (1M + 1M photons, seed 99, bandwidth
# 100, -ad 512), all at RES x RES with -ps 1 (every pixel traced).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
out="${1:-out/gather-bench}"
RES="${RES:-128}"
AD="${AD:-64}"
ANCHOR_AD="${ANCHOR_AD:-512}"
mkdir -p "$out"
if [ "${BUILD:-1}" != 0 ]; then
    cargo build --release -p radphoton-tools --manifest-path "$root/Cargo.toml"
fi
bin="$root/target/release"
cd "$out"
view="-vf $root/examples/cornell/view.vf"
common="$view -x $RES -y $RES -ps 1 -aa 0 -as 0 -n 2"

echo "# $(date -u)  $(uptime)"
"$bin/oconv" "$root/examples/cornell/cornell.rad" > cornell.oct

maps() { # name global caustic [extra mkpmap options]
    local name=$1 g=$2 c=$3; shift 3
    if [ ! -f "$name.gpm" ]; then
        /usr/bin/time -f "mkpmap $name: %e s" "$bin/mkpmap" -fo+ -n 2 "$@" \
            -apg "$name.gpm" "$g" -apc "$name.cpm" "$c" cornell.oct
    fi
}
maps ref 1m 1m -apr 99
maps p50k 50k 50k
maps p200k 200k 200k
maps p1m 1m 1m
if [ ! -f pre.gpm ]; then
    /usr/bin/time -f "mkpmap precomputed: %e s" "$bin/mkpmap" -fo+ -n 2 \
        -app pre.gpm 1m 50 -apc pre.cpm 1m cornell.oct
fi
[ -f p1m-zstd.gpm ] || "$bin/pmaptool" reencode --zstd 3 p1m.gpm p1m-zstd.gpm
[ -f p1m-zstd.cpm ] || "$bin/pmaptool" reencode --zstd 3 p1m.cpm p1m-zstd.cpm
ls -l ./*.gpm ./*.cpm

if [ ! -f ref.hdr ]; then
    /usr/bin/time -f "reference: %e s" "$bin/rpict" $common -ab 1 -ad 512 \
        -ap ref.gpm 100 -ap ref.cpm 100 -o ref.hdr cornell.oct
fi
"$bin/pvalue" -h -H -d -b ref.hdr > ref.txt

# One table row: label, then rpict options.
row() {
    local label=$1; shift
    local start end
    start=$(date +%s.%N)
    "$bin/rpict" $common -ab 1 -ad "$AD" -t 100000 "$@" -o run.hdr cornell.oct 2> run.err
    end=$(date +%s.%N)
    "$bin/pvalue" -h -H -d -b run.hdr > run.txt
    local err
    err=$(paste run.txt ref.txt | awk '{d=$1-$2; ss+=d*d; a+=$1; b+=$2; n++}
        END {printf "%.2f %% | %+.2f %%", 100*sqrt(ss/n)/(b/n), 100*(a-b)/b}')
    local stats
    stats=$(grep -E "photons/estimate|cache" run.err | sed 's/^rpict: //' | tr '\n' ';' || true)
    printf "| %s | %.1f s | %s | %s |\n" "$label" "$(echo "$end - $start" | bc)" "$err" "$stats"
}

echo
echo "| run ($RES x $RES, -ab 1 -ad $AD) | time | RMS error | mean error | statistics |"
echo "|---|---|---|---|---|"
row "50k + 50k, bandwidth 50" -ap p50k.gpm 50 -ap p50k.cpm 50
row "200k + 200k, bandwidth 50" -ap p200k.gpm 50 -ap p200k.cpm 50
row "1M + 1M, bandwidth 50" -ap p1m.gpm 50 -ap p1m.cpm 50
row "1M + 1M, bandwidth 20" -ap p1m.gpm 20 -ap p1m.cpm 20
row "1M + 1M, bandwidth 200" -ap p1m.gpm 200 -ap p1m.cpm 200
row "1M + 1M, bias compensation 20..200" -ap p1m.gpm 20 200 -ap p1m.cpm 20 200
row "precomputed 1M (bw 50) + caustic 1M" -app pre.gpm -ap pre.cpm 50
row "1M + 1M, bw 50, -apgt 1 -apct 1" -ap p1m.gpm 50 -ap p1m.cpm 50 -apgt 1 -apct 1
row "1M + 1M, bw 50, -apgt 10 -apct 10" -ap p1m.gpm 50 -ap p1m.cpm 50 -apgt 10 -apct 10
row "Classic, no photon maps (no caustics)"

# Cache budgets: the same maps raw and zstd-compressed give the same pictures (lossless), so
# the table shows time, whether the picture equals the raw map's, and the cache counters.
CACHE_RES="${CACHE_RES:-32}"
cache_common="$view -x $CACHE_RES -y $CACHE_RES -ps 1 -aa 0 -as 0 -n 2"
cache_row() {
    local label=$1; shift
    local start end
    start=$(date +%s.%N)
    "$bin/rpict" $cache_common -ab 1 -ad "$AD" -t 100000 "$@" -o cache.hdr cornell.oct 2> run.err
    end=$(date +%s.%N)
    "$bin/pvalue" -h -H -d -b cache.hdr > cache.txt
    local same=no
    if [ ! -f cache-raw.txt ]; then cp cache.txt cache-raw.txt; same="(reference)"; fi
    cmp -s cache.txt cache-raw.txt && [ "$same" = no ] && same=yes
    local stats
    stats=$(grep -E "cache" run.err | sed 's/^rpict: //' | tr '\n' ';' || true)
    printf "| %s | %.1f s | %s | %s |\n" "$label" "$(echo "$end - $start" | bc)" "$same" "$stats"
}
echo
echo "# cache budgets $(date -u)  $(uptime)"
echo "| run ($CACHE_RES x $CACHE_RES, -ab 1 -ad $AD, bandwidth 50) | time | same picture as raw | cache |"
echo "|---|---|---|---|"
rm -f cache-raw.txt
cache_row "1M + 1M raw (read in place; -aC 1mb has no effect)" -ap p1m.gpm 50 -ap p1m.cpm 50 -aC 1mb
cache_row "1M + 1M zstd, cache 64 MiB" -ap p1m-zstd.gpm 50 -ap p1m-zstd.cpm 50 -aC 64mb
cache_row "1M + 1M zstd, cache 8 MiB" -ap p1m-zstd.gpm 50 -ap p1m-zstd.cpm 50 -aC 8mb
cache_row "1M + 1M zstd, cache 1 MiB" -ap p1m-zstd.gpm 50 -ap p1m-zstd.cpm 50 -aC 1mb

if [ "${ANCHOR:-0}" = 1 ]; then
    echo
    echo "# speed anchor $(date -u)  $(uptime)"
    /usr/bin/time -f "anchor 512x512 -ab 1 -ad $ANCHOR_AD -as 0 -aa 0, bandwidth 50: %e s (user %U s)" \
        "$bin/rpict" $view -x 512 -y 512 -ab 1 -ad "$ANCHOR_AD" -as 0 -aa 0 -n 2 -t 60 \
        -ap p1m.gpm 50 -ap p1m.cpm 50 -o anchor.hdr cornell.oct
fi
