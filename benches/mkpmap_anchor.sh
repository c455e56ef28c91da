#!/usr/bin/env bash
# The mkpmap speed anchor (issue 6): `mkpmap -apg g.pm 1m -apc c.pm 1m` on examples/cornell,
# ours at -n 1 and -n 2, and RADIANCE's mkpmap on the same octree when it is available.
# Prints wall time, CPU (user + sys) and peak RSS of each run (GNU time), then the ratios.
#
# Usage: benches/mkpmap_anchor.sh [work-dir]          (default: a temporary directory)
#   RADIANCE_BIN=/path/to/radiance/bin   RADIANCE's mkpmap and oconv (default: the first of
#                                        target/radiance-ref/pyradiance/bin (benches/
#                                        radiance_ref.sh installs it), /work/main/target/
#                                        radiance-ref/pyradiance/bin, /tmp/pyrad/x/pyradiance/bin)
#   RUNS=3                               repetitions of each run (the fastest is kept)
#   PHOTONS=1m                           photons per map
#   CALLGRIND=1                          also count our instructions on a 100k + 100k run
#                                        (repeatable on a loaded machine, unlike times)
#   NO_BUILD=1                           use the existing target/release binaries
#   KEEP=1                               keep the -n 1 maps (g.pm, c.pm) in the work dir
#   CMP_WITH=dir                         cmp the -n 1 maps with dir/g.pm and dir/c.pm (kept
#                                        by an earlier KEEP=1 run): the maps must stay
#                                        byte-identical across speed changes. Runs happen in
#                                        the work dir with relative names, so the command
#                                        line in the headers is the same for any work dir.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="${1:-$(mktemp -d)}"
mkdir -p "$work"
runs="${RUNS:-3}"
photons="${PHOTONS:-1m}"
rad="${RADIANCE_BIN:-}"
if [ -z "$rad" ]; then
    for d in "$root/target/radiance-ref/pyradiance/bin" /work/main/target/radiance-ref/pyradiance/bin \
        /tmp/pyrad/x/pyradiance/bin; do
        if [ -x "$d/mkpmap" ]; then rad=$d; break; fi
    done
fi
if [ "${NO_BUILD:-0}" != 1 ]; then
    cargo build --release -p radphoton-tools --bin mkpmap --bin oconv \
        --manifest-path "$root/Cargo.toml" >&2
fi
bin="$root/target/release"
work="$(cd "$work" && pwd)"
cd "$work"
"$bin/oconv" "$root/examples/cornell/cornell.rad" > ours.oct

# Best of $runs: prints "wall cpu rss_mib".
best() {
    local best_line="" best_cpu=""
    for _ in $(seq "$runs"); do
        /usr/bin/time -f "%e %U %S %M" -o "$work/time.txt" "$@" > /dev/null 2> "$work/err.txt" ||
            { cat "$work/err.txt" >&2; return 1; }
        read -r wall user sys rss < "$work/time.txt"
        cpu=$(echo "$user + $sys" | bc -l)
        if [ -z "$best_cpu" ] || [ "$(echo "$cpu < $best_cpu" | bc -l)" = 1 ]; then
            best_cpu=$cpu
            best_line="$wall $cpu $(echo "$rss / 1024" | bc)"
        fi
    done
    echo "$best_line"
}

echo "date: $(date -u '+%F %H:%M UTC'); load: $(cut -d' ' -f1-3 /proc/loadavg); cores: $(nproc)"
echo "run                              wall_s  cpu_s  rss_MiB"
ours1=$(best "$bin/mkpmap" -fo+ -apg g.pm "$photons" -apc c.pm "$photons" -n 1 ours.oct)
printf "%-32s %s\n" "radphoton -n 1" "$ours1"
if [ -n "${CMP_WITH:-}" ]; then
    cmp g.pm "$CMP_WITH/g.pm" && cmp c.pm "$CMP_WITH/c.pm" && echo "maps byte-identical to $CMP_WITH"
fi
if [ "${KEEP:-0}" = 1 ]; then
    mkdir -p kept && cp g.pm c.pm kept/ && echo "maps kept in $work/kept"
fi
ours2=$(best "$bin/mkpmap" -fo+ -apg g.pm "$photons" -apc c.pm "$photons" -n 2 ours.oct)
printf "%-32s %s\n" "radphoton -n 2" "$ours2"
set -- $ours1
o1_wall=$1 o1_cpu=$2
set -- $ours2
o2_wall=$1
echo "scaling 1 -> 2 threads (wall): $(echo "scale=2; $o1_wall / $o2_wall" | bc -l)x"
if [ -x "$rad/mkpmap" ]; then
    export RAYPATH=".:$rad/../lib"
    "$rad/oconv" "$root/examples/cornell/cornell.rad" > rad.oct
    radr=$(best "$rad/mkpmap" -fo+ -apg rg.pm "$photons" -apc rc.pm "$photons" rad.oct)
    printf "%-32s %s\n" "RADIANCE mkpmap" "$radr"
    set -- $radr
    echo "photons per CPU second, ours -n 1 / RADIANCE: $(echo "scale=2; $2 / $o1_cpu" | bc -l)x"
    echo "(against the issue's RADIANCE 6.1 figure of 18.8 s CPU: $(echo "scale=2; 18.8 / $o1_cpu" | bc -l)x)"
fi
if [ "${CALLGRIND:-0}" = 1 ]; then
    valgrind --tool=callgrind --callgrind-out-file=cg.out "$bin/mkpmap" -fo+ \
        -apg g.pm 100k -apc c.pm 100k -n 1 ours.oct 2>&1 |
        grep "refs" | sed 's/^==[0-9]*== */instructions, 100k + 100k, -n 1: /'
fi
rm -f ./*.pm cg.out
