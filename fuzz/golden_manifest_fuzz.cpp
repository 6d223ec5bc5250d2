// libFuzzer target: the golden manifest parser (golden.json, a file from a user's repository).
// Any input must either parse into cases with the fields check and update rely on, or be
// rejected with an InputError; nothing else may escape.
#include "core/error.h"
#include "golden/golden.h"

#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        const orbitrace::GoldenManifest m = orbitrace::parse_golden_manifest(text, "/fuzz/golden.json");
        for (const orbitrace::GoldenCase& c : m.cases)
            if (c.name.empty() || c.frames.empty()) std::abort();
    } catch (const orbitrace::InputError&) {
    }
    return 0;
}
