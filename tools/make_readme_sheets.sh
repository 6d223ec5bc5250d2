#!/usr/bin/env bash
# Renders the six blog paths on scenes/blog_scene.gltf (every 4th frame, 96x72, 16 spp) and
# writes their contact sheets to docs/sheets/<path>.png for the README.
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
mkdir -p docs/sheets
for p in blog_spin_y blog_orbit_x blog_orbit_y blog_orbit_z blog_orbit_xy blog_orbit_offset_pivot; do
    frames=$(build/orbitrace path "camera_paths/$p.json" | tail -n +2 | wc -l)
    step=$(( frames / 24 ))
    [ "$step" -ge 1 ] || step=1
    mkdir -p "$out/$p"
    build/orbitrace render scenes/blog_scene.gltf --path "camera_paths/$p.json" --frames "0-$((frames - 1)):$step" \
        --width 96 --height 72 --spp 16 --quiet --out "$out/$p/f_####.exr"
    build/orbitrace preview "$out/$p/f_####.exr" --contact-sheet "docs/sheets/$p.png" --columns 8
done
ls -la docs/sheets
