#!/bin/bash
# Where a 1-thread courtyard render spends its time (issue 23), and Embree's share of it:
#   bash bench/profile_textured.sh [ORBITRACE_BINARY] [RUNS]
# perf samples one `orbitrace render` of bench/data/textured (320x240, 16 spp, black sky) per run;
# a warm --cache-dir ($ORBITRACE_PROFILE_CACHE, else build/profile-cache: several hundred MB,
# kept out of the source tree's 4 MiB check; filled first) keeps the load to about a second, so
# nearly all samples are the render's. Prints, per run, Embree's share of the samples
# that are Embree's or the renderer's own: about the renderer / raw-Embree ratio of
# orbitrace_bench (the replay costs what the render's own Embree calls cost), but measured within
# one run, where Embree and the renderer see the same machine (on a shared machine the bench's
# render and replay, seconds apart, may not); what runs before the render (LOAD below) is left
# out. Then the top functions of each run. Textures come from the cache's mapped files here, the
# bench decodes them into memory: texture lookups may weigh a little differently.
# Needs perf (tools/install_deps.sh --bench). Runs alternate when comparing two builds by hand:
# the shares drift by about +-0.01 with what else the machine runs.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$here/build/orbitrace}
runs=${2:-1}
scene=$here/bench/data/textured/textured.gltf
cache=${ORBITRACE_PROFILE_CACHE:-$here/build/profile-cache}
[ -f "$scene" ] || { echo "profile_textured.sh: $scene not found (python3 bench/make_textured_scene.py makes it)" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# Fill the cache first (a tiny render), so that every profiled run loads from it.
"$bin" render "$scene" --allow-outside-uris --cache-dir "$cache" --out "$out/warm.exr" \
    --width 8 --height 6 --spp 1 --overwrite --quiet 2>/dev/null
for r in $(seq 1 "$runs"); do
    perf record -q -o "$out/perf.data" -F 1999 "$bin" render "$scene" --allow-outside-uris \
        --cache-dir "$cache" --out "$out/f.exr" --width 320 --height 240 --spp 16 \
        --threads 1 --overwrite --quiet 2>/dev/null
    perf report -i "$out/perf.data" --no-children --sort dso,symbol 2>/dev/null | grep -v '^#' | grep -v '^$' > "$out/report.txt"
    python3 - "$out/report.txt" "$(basename "$bin")" <<'PY'
import sys
embree = own = 0.0
rows = []
# The process's own functions that run before the render (the cache's content hash of the scene's
# files, the light sampler's and tree's build): not the renderer's work per ray.
LOAD = ('orbitrace::(anonymous namespace)::chunk_hash', 'orbitrace::LightSampler::LightSampler',
        'orbitrace::LightTree::build', 'orbitrace::(anonymous namespace)::EmissionFootprint', 'orbitrace::(anonymous namespace)::texels_read')
for line in open(sys.argv[1]):
    f = line.split(None, 3)
    if len(f) < 4:
        continue
    share, dso, name = float(f[0].rstrip('%')), f[1], f[3].replace('[.]', '').strip()
    if dso.startswith('libembree'):
        embree += share
    elif any(name.startswith(p) for p in LOAD):
        continue
    elif dso == sys.argv[2] or dso.startswith('libm.'):
        own += share
        rows.append((share, name[:90]))
print('embree %.1f %%, renderer %.1f %%: embree / (embree + renderer) = %.3f' % (embree, own, embree / (embree + own)))
if rows:
    top = sorted(rows, reverse=True)[:15]
    print('\n'.join('  %5.2f %%  %s' % r for r in top))
PY
done
