// libFuzzer target: the camera-path JSON parser. Any input must either parse into a path whose
// poses are finite and unit, or be rejected with an InputError; nothing else may escape.
#include "camera/camera_path.h"
#include "core/error.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        const orbitrace::CameraPath path = orbitrace::parse_camera_path(text, "fuzz.json");
        const int n = path.frame_count();
        for (double f : {0.0, 0.5, double(n - 1), double(n) / 2.0, -1.0, double(n) + 3.25}) {
            const orbitrace::CameraPose p = path.pose_at(f);
            const double len = std::sqrt(glm::dot(p.orientation, p.orientation));
            if (!orbitrace::all_finite(p.position) || !(std::abs(len - 1.0) < 1e-6)) std::abort();
        }
    } catch (const orbitrace::InputError&) {
    }
    return 0;
}
