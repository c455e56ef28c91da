#!/usr/bin/env bash
# radphoton against RADIANCE itself, on the same machine and command lines: the speed
# anchors of issues 3 (rpict/rtrace Classic), 6 (mkpmap) and 7 (rpict with photon maps).
#
# RADIANCE comes from the PyPI wheel `pyradiance` (LBNL's Python bindings, which ship
# RADIANCE's own binaries: rpict, rtrace, mkpmap, oconv, pfilt, lookamb, ...), installed
# into target/radiance-ref/ by pip on the first run. Nothing of it is committed; tests never
# use it. Its version is printed in the table (RADIANCE 6.0a for pyradiance 1.3.1).
#
# Usage: benches/radiance_ref.sh [work-dir]      (default: out/radiance-ref)
#   BUILD=0    skip the release build of our tools
#   QUICK=1    128 x 128 pictures and 100k photons (a smoke run; the figures mean little)
#   REF=0      skip the high-quality reference renders (times only, no error columns)
# Output: work-dir/results.md (a Markdown table: wall, user CPU, peak RSS, and for pictures
# the relative RMS and mean ratio against a high-quality RADIANCE reference, both after
# `pfilt -1 -r 1` to a quarter of the size, as the peer suite compares), and
# work-dir/results.tsv. The references are kept in the work folder and reused by later
# runs: for Classic `-ab 1`/`-ab 2`, RADIANCE without the irradiance cache (`-aa 0 -ad
# 1024 -as 0 -ps 1`, full size: converged Monte Carlo, which neither program's cache
# biases); for the photon anchor, RADIANCE's and radphoton's own (`-ad 1024 -as 256 -aa
# .08 -ar 128` at half size with independent 2M + 2M maps), since the two programs split
# the caustic differently.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
out="$(mkdir -p "${1:-out/radiance-ref}" && cd "${1:-out/radiance-ref}" && pwd)"
scene="$root/examples/cornell"
PYRADIANCE="${PYRADIANCE:-pyradiance==1.3.1}"
ref_dir="$root/target/radiance-ref"
if [ ! -x "$ref_dir/pyradiance/bin/rpict" ]; then
    python3 -m pip install --quiet --no-deps --target "$ref_dir" "$PYRADIANCE"
fi
R="$ref_dir/pyradiance/bin"
export RAYPATH=".:$ref_dir/pyradiance/lib"
if [ "${BUILD:-1}" != 0 ]; then
    cargo build --release -p radphoton-tools --manifest-path "$root/Cargo.toml"
fi
B="$root/target/release"
TIME=/usr/bin/time
[ -x "$TIME" ] || { echo "radiance_ref.sh: needs GNU time at /usr/bin/time" >&2; exit 1; }

if [ "${QUICK:-0}" = 1 ]; then RES=128; PHOTONS=100k; else RES=512; PHOTONS=1m; fi
cd "$out"
tsv="$out/results.tsv"
printf 'run\tprogram\twall_s\tuser_s\tsys_s\trss_mib\trel_rms\tmean_ratio\tours_rms\tours_mean\n' > "$tsv"

# run NAME PROGRAM-LABEL OUTPUT-FILE-or-- command...   (stdout of the command to OUTPUT)
run() {
    local name="$1" label="$2" dest="$3"
    shift 3
    local t
    if [ "$dest" = "--" ]; then
        $TIME -f '%e %U %S %M' -o time.txt "$@" > /dev/null 2> "$name.err"
    else
        $TIME -f '%e %U %S %M' -o time.txt "$@" > "$dest" 2> "$name.err"
    fi
    t=$(tail -1 time.txt)
    read -r wall user sys rss <<< "$t"
    printf '%s\t%s\t%s\t%s\t%s\t%s\t\t\t\t\n' "$name" "$label" "$wall" "$user" "$sys" \
        "$(awk -v k="$rss" 'BEGIN{printf "%.0f", k/1024}')" >> "$tsv"
    echo "$name ($label): $wall s wall, $user s user"
}

# error NAME PICTURE REFERENCE [COLUMN]: fills the last row's error columns for NAME
# (COLUMN 6: against RADIANCE's reference, the default; 8: against radphoton's)
error() {
    local name="$1" pic="$2" refpic="$3" col="${4:-6}"
    [ -f "$refpic" ] || return 0
    "$B/pfilt" -1 -r 1 -x /4 -y /4 "$pic" > "$pic.small"
    local txt rms mean
    txt=$("$B/pcompare" -h "$refpic" "$pic.small" 2>&1 || true)
    rms=$(sed -n 's/.*relative RMS difference .* is \([0-9.eE+-]*\).*/\1/p' <<< "$txt" | head -1)
    mean=$(sed -n 's/.*over mean of .* is \([0-9.eE+-]*\).*/\1/p' <<< "$txt" | head -1)
    python3 - "$tsv" "$name" "$rms" "$mean" "$col" <<'P'
import sys
path, name, rms, mean, col = sys.argv[1:]
col = int(col)
rows = open(path).read().splitlines()
for i in range(len(rows) - 1, 0, -1):
    f = rows[i].split('\t')
    if f[0] == name:
        f[col], f[col + 1] = rms, mean
        rows[i] = '\t'.join(f)
        break
open(path, 'w').write('\n'.join(rows) + '\n')
P
}

# error_values NAME OUTPUT REFERENCE: the same for rtrace -I outputs (one RGB per line),
# relative to the reference's brightness at every point where it is lit.
error_values() {
    local name="$1" got="$2" refv="$3"
    [ -f "$refv" ] || return 0
    python3 - "$tsv" "$name" "$got" "$refv" <<'P'
import math, sys
path, name, got, ref = sys.argv[1:]
def bright(p):
    out = []
    for line in open(p):
        f = line.split()
        if len(f) >= 3:
            r, g, b = map(float, f[:3])
            out.append(0.2651 * r + 0.67 * g + 0.0648 * b)
    return out
v, t = bright(got), bright(ref)
lit = [(a, b) for a, b in zip(v, t) if b > 1e-9]
rms = math.sqrt(sum(((a - b) / b) ** 2 for a, b in lit) / len(lit))
mean = sum(a for a, _ in lit) / sum(b for _, b in lit)
rows = open(path).read().splitlines()
for i in range(len(rows) - 1, 0, -1):
    f = rows[i].split('\t')
    if f[0] == name:
        f[6], f[7] = '%.4f' % rms, '%.4f' % mean
        rows[i] = '\t'.join(f)
        break
open(path, 'w').write('\n'.join(rows) + '\n')
P
}

view=(-vf "$scene/view.vf" -x "$RES" -y "$RES")
"$R/oconv" "$scene/cornell.rad" > rad.oct
"$B/oconv" "$scene/cornell.rad" > ours.oct

# References: RADIANCE at high quality, rendered at half the size and filtered to the
# quarter the pictures are compared at (independent photon maps, another seed, for the
# photon-map one).
# rtrace -I on a 100 x 100 sensor grid 0.8 m above the floor (RADIANCE's rtrace defaults).
python3 -c '
for i in range(100):
    for j in range(100):
        print(0.05 + 5.4 * (i + 0.5) / 100, 0.05 + 5.4 * (j + 0.5) / 100, 0.8, 0, 0, 1)
' > grid.pts

half=$((RES / 2))
refview=(-vf "$scene/view.vf" -x "$half" -y "$half")
refq=(-ad 1024 -as 256 -aa .08 -ar 128)
if [ "${REF:-1}" != 0 ]; then
    # Classic: converged Monte Carlo without the cache (-aa 0), every pixel traced (-ps 1)
    # at the pictures' own size, 16 jittered pixels of 1,024 hemisphere samples each per
    # compared pixel. (Until session 6 these were cached RADIANCE renders at -aa .08,
    # whose own interpolation error, 0.056 relative RMS against this one at -ab 1, is
    # correlated with RADIANCE's pictures at the same seed.)
    for ab in 1 2; do
        [ -f "truth_ab$ab.small" ] || {
            "$R/rpict" "${view[@]}" -ab "$ab" -aa 0 -ad 1024 -as 0 -ps 1 rad.oct \
                > "truth_ab$ab.hdr"
            "$B/pfilt" -1 -r 1 -x /4 -y /4 "truth_ab$ab.hdr" > "truth_ab$ab.small"
        }
    done
    # The sensor grid: converged Monte Carlo too (8,192 samples per point, -aa 0).
    [ -f truth_grid.txt ] || "$R/rtrace" -h -I -ab 1 -aa 0 -ad 8192 -as 0 rad.oct \
        < grid.pts > truth_grid.txt
    [ -f ref_pm.small ] || {
        "$R/mkpmap" -fo+ -apr 7 -apg refg.pm 2m -apc refc.pm 2m rad.oct 2> /dev/null
        "$R/rpict" "${refview[@]}" -ab 1 "${refq[@]}" -ap refg.pm 100 -ap refc.pm 100 \
            rad.oct > ref_pm.hdr
        "$B/pfilt" -1 -r 1 -x /2 -y /2 ref_pm.hdr > ref_pm.small
    }
    # The same reference made by radphoton (its own maps, same seed, counts and settings):
    # the two programs split the caustic differently (docs/radiance-ref.md), so each
    # program's anchor picture is also compared with its own program's reference.
    [ -f ourref_pm.small ] || {
        "$B/mkpmap" -fo+ -apr 7 -apg ourrefg.pm 2m -apc ourrefc.pm 2m ours.oct 2> /dev/null
        "$B/rpict" "${refview[@]}" -ab 1 "${refq[@]}" -ap ourrefg.pm 100 -ap ourrefc.pm 100 \
            ours.oct > ourref_pm.hdr
        "$B/pfilt" -1 -r 1 -x /2 -y /2 ourref_pm.hdr > ourref_pm.small
    }
fi

# Issue 3: RADIANCE's default settings (rpict -aa .2 -ar 64 -ad 512 -as 128).
for ab in 0 1 2; do
    run "rpict -ab $ab" RADIANCE "rad_ab$ab.hdr" "$R/rpict" "${view[@]}" -ab "$ab" rad.oct
    [ "$ab" = 0 ] || error "rpict -ab $ab" "rad_ab$ab.hdr" "truth_ab$ab.small"
    for n in 1 2; do
        run "rpict -ab $ab" "radphoton -n $n" "our_ab$ab.$n.hdr" \
            "$B/rpict" -n "$n" "${view[@]}" -ab "$ab" ours.oct
        [ "$ab" = 0 ] || error "rpict -ab $ab" "our_ab$ab.$n.hdr" "truth_ab$ab.small"
    done
done

# rtrace -I on the sensor grid, RADIANCE's rtrace defaults (-aa .1 -ar 256 -ad 1024 -as 512).
run "rtrace -I -ab 1 (10k points)" RADIANCE rt_rad.txt "$R/rtrace" -h -I -ab 1 rad.oct < grid.pts
error_values "rtrace -I -ab 1 (10k points)" rt_rad.txt truth_grid.txt
for n in 1 2; do
    run "rtrace -I -ab 1 (10k points)" "radphoton -n $n" "rt_our.$n.txt" \
        "$B/rtrace" -n "$n" -h -I -ab 1 ours.oct < grid.pts
    error_values "rtrace -I -ab 1 (10k points)" "rt_our.$n.txt" truth_grid.txt
done

# Issue 6: mkpmap -apg 1m -apc 1m.
run "mkpmap -apg $PHOTONS -apc $PHOTONS" RADIANCE -- \
    "$R/mkpmap" -fo+ -apg radg.pm "$PHOTONS" -apc radc.pm "$PHOTONS" rad.oct
for n in 1 2; do
    run "mkpmap -apg $PHOTONS -apc $PHOTONS" "radphoton -n $n" -- \
        "$B/mkpmap" -fo+ -n "$n" -apg ourg.pm "$PHOTONS" -apc ourc.pm "$PHOTONS" ours.oct
done

# Issue 7: rpict with both maps, RADIANCE's anchor settings.
anchor=(-ab 1 -ad 512 -as 0 -aa .15 -ar 64)
run "rpict photon anchor" RADIANCE rad_pm.hdr \
    "$R/rpict" "${view[@]}" "${anchor[@]}" -ap radg.pm 50 -ap radc.pm 50 rad.oct
error "rpict photon anchor" rad_pm.hdr ref_pm.small
error "rpict photon anchor" rad_pm.hdr ourref_pm.small 8
run "rpict photon anchor" "radphoton -n 2" our_pm.hdr \
    "$B/rpict" -n 2 "${view[@]}" "${anchor[@]}" -ap ourg.pm 50 -ap ourc.pm 50 ours.oct
error "rpict photon anchor" our_pm.hdr ref_pm.small
error "rpict photon anchor" our_pm.hdr ourref_pm.small 8
# Equal error: ours at cheaper settings than the anchor's (the last option given wins, as
# in RADIANCE), against both references.
i=0
for variant in "-aa .2" "-ad 256" "-aa .2 -ad 256"; do
    i=$((i + 1))
    # shellcheck disable=SC2206
    v=($variant)
    run "rpict photon anchor, $variant" "radphoton -n 2" "our_pm_v$i.hdr" \
        "$B/rpict" -n 2 "${view[@]}" "${anchor[@]}" "${v[@]}" -ap ourg.pm 50 -ap ourc.pm 50 ours.oct
    error "rpict photon anchor, $variant" "our_pm_v$i.hdr" ref_pm.small
    error "rpict photon anchor, $variant" "our_pm_v$i.hdr" ourref_pm.small 8
done

version=$("$R/rpict" -version 2>&1 | head -1)
{
    echo "# radphoton vs RADIANCE, $(date -u '+%Y-%m-%d %H:%M UTC')"
    echo
    echo "Machine: $(nproc) cores, $(awk '/MemTotal/{printf "%.0f GiB", $2/1048576}' /proc/meminfo);" \
        "load before the run: $(cut -d' ' -f1-3 /proc/loadavg). RADIANCE: $version" \
        "(pyradiance wheel). Scene: examples/cornell, ${RES}x${RES}, photons $PHOTONS."
    echo
    echo "| run | program | wall s | user s | sys s | peak RSS MiB | rel. RMS vs ref | mean / ref | rel. RMS vs radphoton ref | mean / radphoton ref |"
    echo "|---|---|---|---|---|---|---|---|---|---|"
    tail -n +2 "$tsv" | awk -F'\t' '{printf "| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", $1, $2, $3, $4, $5, $6, $7, $8, $9, $10}'
} > results.md
cat results.md
