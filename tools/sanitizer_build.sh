#!/usr/bin/env bash
# Configures the sanitizer tree build-fuzz (clang, ASan + UBSan, libFuzzer coverage) and builds
# the given targets (-O2 with line tables only: ASan reports need lines, not variables, and full
# debug info doubles the compile time). One tree serves the fuzzers and the library unit tests run under
# sanitizers, so CI compiles the libraries with sanitizers once (tools/run_tests.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
    -DORBITRACE_FUZZ=ON -DORBITRACE_BENCHMARKS=OFF -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only" >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target "$@"
