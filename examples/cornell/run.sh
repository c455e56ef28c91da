#!/usr/bin/env bash
# The main job on the bundled example scene: octree, photon maps, and a rendered picture.
# Usage: examples/cornell/run.sh [output-dir]   (default: out/cornell)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="${1:-out/cornell}"
mkdir -p "$out"
cargo build --release -p radphoton-tools --manifest-path "$root/Cargo.toml"
bin="$root/target/release"

"$bin/oconv" "$here/cornell.rad" > "$out/cornell.oct"
# Global and caustic photon maps (the glass sphere's caustic); -fo+ lets a rerun overwrite.
"$bin/mkpmap" -fo+ -apg "$out/cornell.gpm" 200k -apc "$out/cornell.cpm" 50k -n 2 -t 5 \
    "$out/cornell.oct"
"$bin/pmapinfo" "$out/cornell.gpm" "$out/cornell.cpm"
# Photon-mapped render: caustic photons at the primary hits, global photons at the ends of
# one bounce of ambient sampling (final gather), bandwidth 50 each; -t prints the photon
# statistics. -aa 0: a Monte Carlo final gather at every pixel (drop it, or give -aa .15
# -ar 64, to cache the final gather as RADIANCE does; see docs/irrcache.md).
"$bin/rpict" -vf "$here/view.vf" -x 512 -y 512 -ab 1 -ad 128 -aa 0 -as 0 -n 2 -t 10 \
    -ap "$out/cornell.gpm" 50 -ap "$out/cornell.cpm" 50 \
    -o "$out/cornell.hdr" "$out/cornell.oct"
"$bin/getinfo" "$out/cornell.hdr"
# Optional: the RADIANCE-Classic render for comparison (CLASSIC=1); it misses the glass
# sphere's caustic, which only the photon map carries.
if [ "${CLASSIC:-0}" = 1 ]; then
    "$bin/rpict" -vf "$here/view.vf" -x 512 -y 512 -ab 2 -ad 128 -aa 0 -as 0 -n 2 -t 10 \
        -o "$out/cornell-classic.hdr" "$out/cornell.oct"
fi
echo "wrote $out/cornell.oct, cornell.gpm, cornell.cpm, cornell.hdr"
