#!/usr/bin/env bash
# tools/farm/summary.sh takes the frame list from `orbitrace frames`, so a minified (one-line)
# path file with a missing frame is reported as such: exit 1, the frame named. Needs no Slurm.
#   bash tests/farm/summary_test.sh ORBITRACE SOURCE_DIR
set -euo pipefail
orbitrace=$1 src=$2
work=$(mktemp -d "${TMPDIR:-/tmp}/orbitrace_summary_test.XXXXXX")
fail() { echo "FAIL: $*" >&2; echo "kept for inspection: $work" >&2; exit 1; }
cd "$work"
printf '%s' '{"frames": 12, "fps": 24, "camera": {"position": [0,0,3], "look_at": [0,0,0]}, "moves": [{"type":"orbit","pivot":[0,0,0],"axis":[0,1,0],"deg_per_frame":30}]}' >min.json
mkdir out
"$orbitrace" render "$src/scenes/blog_scene.gltf" --path min.json --out 'out/f_####.exr' --width 8 --height 6 --spp 1 -q
rm out/f_0010.exr
set +e
ORBITRACE=$orbitrace bash "$src/tools/farm/summary.sh" min.json 'out/f_####.exr' >summary.log 2>&1
status=$?
set -e
[ "$status" -eq 1 ] || fail "summary.sh exited $status, expected 1: $(cat summary.log)"
grep -q '^frames done: *11 of 12' summary.log || fail "no '11 of 12': $(cat summary.log)"
grep -q '^missing frames: *10$' summary.log || fail "frame 10 not named: $(cat summary.log)"

# A frame list and an offset: exactly the frames the render wrote, all there: exit 0.
mkdir out2
"$orbitrace" render "$src/scenes/blog_scene.gltf" --path min.json --out 'out2/f_####.exr' --width 8 --height 6 --spp 1 -q \
    --frames 1001-1003,1005,1007-1011:4 --frame-offset 1001
ORBITRACE=$orbitrace bash "$src/tools/farm/summary.sh" min.json 'out2/f_####.exr' --frames 1001-1003,1005,1007-1011:4 \
    --frame-offset 1001 >summary2.log 2>&1 || fail "summary of a complete list failed: $(cat summary2.log)"
grep -q '^frames done: *6 of 6' summary2.log || fail "list: $(cat summary2.log)"
[ "$(ls out2 | grep -c '^f_')" -eq 6 ] || fail "render wrote $(ls out2)"
rm -rf "$work"
echo "summary.sh: minified path with a missing frame exits 1 and names it; frame lists with an offset are complete"
