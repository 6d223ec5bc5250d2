#!/usr/bin/env bash
# Configures the sanitizer tree build-fuzz (clang, ASan + UBSan, libFuzzer coverage) and builds
# the given targets. One tree serves the fuzzers and the library unit tests run under
# sanitizers, so CI compiles the libraries with sanitizers once (tools/run_tests.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
    -DORBITRACE_FUZZ=ON -DORBITRACE_BENCHMARKS=OFF >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target "$@"
