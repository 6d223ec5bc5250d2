#!/usr/bin/env bash
# The processed-mesh cache on single-frame processes (issue 23; docs/performance.md "Start-up and
# the processed-scene cache"). Usage: bench/mesh_cache_bench.sh [BUILD_DIR] [BEFORE_BINARY]
#   BEFORE_BINARY: a build/orbitrace without the mesh cache (its --cache-dir keeps textures only;
#   keep its liborbitrace_oiio.so beside it). Without it only this build's rows are printed.
# Each model: 160x120, 16 spp, --env 0.8,0.8,0.8, its own camera (else framed), one process a run,
# two runs a row; every row has a warm texture cache, so the rows differ by the mesh cache only.
# Models from $ORBITRACE_GLTF_SAMPLES (else bench/data/samples) and the generated courtyard
# (bench/data/textured/textured.gltf, or $ORBITRACE_TEXTURED_SCENE); missing ones are skipped.
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$src/build}
before=${2:-}
samples=${ORBITRACE_GLTF_SAMPLES:-$src/bench/data/samples}
courtyard=${ORBITRACE_TEXTURED_SCENE:-$src/bench/data/textured/textured.gltf}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/orbitrace-meshcache.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

models=(
    "ToyCar $samples/ToyCar/glTF/ToyCar.gltf"
    "DracoSphereLights $samples/DracoSphereLights/glTF/sphere_lights.gltf"
    "Avocado-Draco $samples/Avocado/glTF-Draco/Avocado.gltf"
    "Avocado-Quantized $samples/Avocado/glTF-Quantized/Avocado.gltf"
    "NormalTangentTest $samples/NormalTangentTest/glTF/NormalTangentTest.gltf"
    "courtyard $courtyard"
)
frame="--allow-outside-uris --width 160 --height 120 --spp 16 --env 0.8,0.8,0.8 --overwrite --progress none"
run() {  # CPU = user + sys
    /usr/bin/time -f "%U %S %M %e" "$@" 2>"$tmp/time" >/dev/null || { cat "$tmp/time" >&2; return 1; }
    tail -1 "$tmp/time" | awk '{printf "%.2f s CPU (%.2f user + %.2f sys), %d MB peak RSS, %.2f s wall", $1 + $2, $1, $2, $3 / 1024, $4}'
}
for m in "${models[@]}"; do
    set -- $m
    name=$1 file=$2
    [ -f "$file" ] || { echo "$name: $file not found, skipped" >&2; continue; }
    echo "== $name"
    textures="$tmp/$name-textures"
    "$build/orbitrace" render "$file" $frame --out "$tmp/plain.exr" 2>/dev/null
    "$build/orbitrace" render "$file" $frame --cache-dir "$textures" --out "$tmp/t.exr" 2>/dev/null
    rm -rf "$textures/meshes"  # textures only, warm
    if [ -n "$before" ]; then
        for r in 1 2; do echo "before, warm textures:        $(run "$before" render "$file" $frame --cache-dir "$textures" --out "$tmp/b.exr")"; done
    fi
    for r in 1 2; do
        rm -rf "$textures/meshes"
        echo "after, cold meshes (store):    $(run "$build/orbitrace" render "$file" $frame --cache-dir "$textures" --out "$tmp/c.exr")"
    done
    for r in 1 2; do echo "after, warm meshes + textures: $(run "$build/orbitrace" render "$file" $frame --cache-dir "$textures" --out "$tmp/w.exr")"; done
    # The same without the render: an 8x8 frame at 1 spp is load + BVH + light set-up.
    if command -v perf >/dev/null; then
        tiny="--allow-outside-uris --width 8 --height 8 --spp 1 --env 0.8,0.8,0.8 --overwrite --progress none --out $tmp/tiny.exr"
        stat() { perf stat -r 5 "$@" 2>&1 >/dev/null | awk '/task-clock/ {printf "%.0f ms CPU", $1}'; }
        [ -n "$before" ] && echo "8x8 1 spp, before:             $(stat "$before" render "$file" $tiny --cache-dir "$textures") (perf stat -r 5)"
        echo "8x8 1 spp, after (warm):       $(stat "$build/orbitrace" render "$file" $tiny --cache-dir "$textures") (perf stat -r 5)"
    fi
    echo "mesh entries: $(ls "$textures/meshes" | wc -l), $(du -sk "$textures/meshes" | cut -f1) KB"
    for f in c w; do
        "$build/orbitrace" diff "$tmp/plain.exr" "$tmp/$f.exr" --threshold 0 >/dev/null || echo "IMAGES DIFFER: $f.exr" >&2
    done
done
