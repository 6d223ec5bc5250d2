#!/usr/bin/env bash
# The installed package works for a program of one's own (issue 20): `cmake --install` into a
# temporary prefix, then examples/library (a separate CMake project, find_package(orbitrace))
# is configured and built against it, and its three frames must equal the installed CLI's bit
# for bit (pixels compared at threshold 0).
# Usage: install_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1
build=$2
tmp=$(mktemp -d "${TMPDIR:-/tmp}/orbitrace-install.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"
cmake --install "$build" --prefix "$prefix" >/dev/null
for f in bin/orbitrace include/orbitrace/sequence/sequence.h include/orbitrace/core/error.h \
         lib/cmake/orbitrace/orbitraceConfig.cmake lib/cmake/orbitrace/orbitraceConfigVersion.cmake \
         lib/liborbitrace_sequence.a lib/orbitrace/liborbitrace_oiio.so share/orbitrace/scenes/blog_scene.gltf share/orbitrace/camera_paths/blog_orbit_y.json; do
    [ -e "$prefix/$f" ] || { echo "install_test: $f was not installed" >&2; exit 1; }
done
if [ -e "$prefix/include/orbitrace/cli" ]; then echo "install_test: the CLI's private headers were installed" >&2; exit 1; fi
version=$("$prefix/bin/orbitrace" --version)
echo "$version" | grep -Eq '^orbitrace [0-9.]+ \(commit [0-9a-z-]+, image revision [0-9]+\)$' ||
    { echo "install_test: --version does not name the commit and image revision: $version" >&2; exit 1; }
# The commit is the checkout's HEAD, not the one CMake was configured at (it is written at build
# time; "-dirty" is left out of the comparison: edits since the build do not count here).
if now=$(git -C "$src" describe --always --abbrev=12 2>/dev/null); then
    case "$version" in *"(commit $now,"* | *"(commit $now-dirty,"*) ;;
        *) echo "install_test: --version names another commit than HEAD ($now; rebuilt since?): $version" >&2; exit 1 ;;
    esac
fi

generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
cmake -S "$src/examples/library" -B "$tmp/example" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$prefix" >"$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log"; exit 1; }
cmake --build "$tmp/example" >"$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; exit 1; }

share="$prefix/share/orbitrace"
"$tmp/example/render_three_frames" "$share/scenes/blog_scene.gltf" "$share/camera_paths/blog_orbit_y.json" "$tmp/lib"
"$prefix/bin/orbitrace" render "$share/scenes/blog_scene.gltf" --path "$share/camera_paths/blog_orbit_y.json" \
    --frames 0-2 --width 64 --height 48 --spp 8 --seed 0 --out "$tmp/cli/frame_####.exr" -q
for f in 0000 0001 0002; do
    "$prefix/bin/orbitrace" diff "$tmp/lib/frame_$f.exr" "$tmp/cli/frame_$f.exr" --threshold 0 >"$tmp/diff.log" ||
        { cat "$tmp/diff.log"; echo "install_test: frame $f of the library example differs from the CLI's" >&2; exit 1; }
done
# OpenImageIO is a plugin loaded on first use (issue 23): neither program links it, and the
# library example, decoding a textured scene, loads the installed plugin through the run path
# orbitraceConfig.cmake gave it (not the build tree's).
for exe in "$prefix/bin/orbitrace" "$tmp/example/render_three_frames"; do
    if ldd "$exe" | grep -q OpenImageIO; then echo "install_test: $exe links OpenImageIO" >&2; exit 1; fi
done
LD_DEBUG=libs "$tmp/example/render_three_frames" "$src/tests/data/models/AnimatedCube/AnimatedCube.gltf" \
    "$share/camera_paths/blog_orbit_y.json" "$tmp/textured" >"$tmp/textured.log" 2>&1 ||
    { cat "$tmp/textured.log"; echo "install_test: the library example cannot render a textured scene" >&2; exit 1; }
grep -q "calling init: $prefix/lib/orbitrace/liborbitrace_oiio.so" "$tmp/textured.log" ||
    { grep liborbitrace_oiio "$tmp/textured.log" >&2; echo "install_test: the library example did not load the installed plugin" >&2; exit 1; }
echo "install_test: installed, built examples/library against it, 3 frames equal the CLI's, plugin found"
