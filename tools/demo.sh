#!/usr/bin/env bash
# README command (1): installs what is missing, builds orbitrace, renders the blog_orbit_y orbit
# of the shipped blog scene (120 frames, 192x144, 32 spp) and writes its contact sheet and GIF.
# Re-running it skips frames that are already complete (--resume).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target orbitrace
mkdir -p out/blog_orbit_y
build/orbitrace render scenes/blog_scene.gltf --path camera_paths/blog_orbit_y.json \
    --out 'out/blog_orbit_y/frame_####.exr' --width 192 --height 144 --spp 32 --resume
if build/orbitrace preview --help >/dev/null 2>&1; then
    build/orbitrace preview 'out/blog_orbit_y/frame_####.exr' \
        --contact-sheet out/blog_orbit_y/contact_sheet.png --gif out/blog_orbit_y/orbit.gif
    echo "demo: frames in out/blog_orbit_y/, contact sheet out/blog_orbit_y/contact_sheet.png"
else
    echo "demo: frames in out/blog_orbit_y/"
fi
