#!/usr/bin/env bash
# The repository is self-contained: nothing a test, a fuzz corpus, a benchmark or a tool reads
# may live outside the checkout (in particular not in a material folder beside it, which a
# user's clone does not have). .ci/run proves it by running the suite from a copy with nothing
# beside it; this test names the offending line when someone adds such a reference.
#   bash tests/repo_test.sh SOURCE_DIR
set -euo pipefail
cd "$1"
# The pattern is assembled so that this file does not itself name the folder it looks for.
beside='\.\./'"sha""red"
hits=$(grep -rnE "$beside"'|SHARED_DIR|gltf-samples/|peers/cycles' \
    tests tools bench fuzz .ci CMakeLists.txt --exclude=repo_test.sh --exclude-dir=data || true)
if [ -n "$hits" ]; then
    echo "these lines reach outside the repository:"
    echo "$hits"
    exit 1
fi
# Every third-party model ships its licence.
status=0
shopt -s nullglob  # a folder that holds no model (tests/data/refused/ may be gone) is no error
for d in tests/data/models/*/ tests/data/refused/*/ tests/golden/models/*/; do
    [ -f "$d/LICENSE.txt" ] || { echo "$d has no LICENSE.txt"; status=1; }
done
# No file over 4 MiB (the repository's size rule).
# bench/data/textured is generated there by bench/make_textured_scene.py and gitignored.
big=$(find . \( -name '.git' -o -name 'build*' -o -name out -o -path ./bench/data/textured -o -path ./bench/data/samples \) -prune -o -type f -size +4M -print)
[ -z "$big" ] || { echo "files over 4 MiB: $big"; status=1; }
[ "$status" -eq 0 ] && echo "self-contained: no references outside the repository, every model licensed"
exit "$status"
