#!/usr/bin/env bash
# Start-up and single-frame process costs (issue 23; docs/performance.md "Start-up and the
# texture cache"). Usage: bench/startup_bench.sh [BUILD_DIR] [BEFORE_BINARY]
#   BEFORE_BINARY: an older build/orbitrace to compare with (e.g. one that links OpenImageIO).
# Needs hyperfine (apt-get install hyperfine) and perf; ToyCar from $ORBITRACE_GLTF_SAMPLES for
# the textured frame (skipped without it).
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$src/build}
before=${2:-}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/orbitrace-startup.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

bins=("$build/orbitrace")
[ -n "$before" ] && bins=("$before" "${bins[@]}")
small="--width 8 --height 8 --spp 4 --overwrite -q"
for b in "${bins[@]}"; do
    echo "== $b ($(ldd "$b" | wc -l) shared libraries)"
    hyperfine -N -w 2 -r 10 --style basic \
        "$b --help" \
        "$b path $src/camera_paths/blog_orbit_y.json" \
        "$b render $src/scenes/blog_scene.gltf $small --out $tmp/blog.exr" \
        "$b render $src/tests/data/models/MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.gltf --camera auto --env studio $small --out $tmp/spheres.exr"
    for args in "--help" "path $src/camera_paths/blog_orbit_y.json" "render $src/scenes/blog_scene.gltf $small --out $tmp/blog.exr"; do
        printf '%-60s ' "${args:0:60}"
        perf stat -r 10 "$b" $args 2>&1 >/dev/null | grep -E "task-clock" | awk '{print $1, "ms CPU"}'
    done
done

toycar=${ORBITRACE_GLTF_SAMPLES:-$src/bench/data/samples}/ToyCar/glTF/ToyCar.gltf
if [ -f "$toycar" ]; then
    frame="render $toycar --width 160 --height 120 --spp 16 --env 0.8,0.8,0.8 --overwrite -q --out $tmp/toycar.exr"
    run() { /usr/bin/time -f "%e s wall, %U s user, %S s sys, %M KB peak RSS" "$@" 2>&1 >/dev/null | tail -1; }
    echo "== ToyCar 160x120 16 spp, one process each"
    echo "no cache:   $(run "$build/orbitrace" $frame)"
    echo "cold cache: $(run "$build/orbitrace" $frame --cache-dir "$tmp/cache")"
    echo "warm cache: $(run "$build/orbitrace" $frame --cache-dir "$tmp/cache")"
    echo "warm cache: $(run "$build/orbitrace" $frame --cache-dir "$tmp/cache")"
else
    echo "ToyCar not found at $toycar: set ORBITRACE_GLTF_SAMPLES to the Khronos models' folder" >&2
fi
