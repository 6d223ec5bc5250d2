// Helpers for render tests: load a shipped scene, render it in-process from its glTF camera.
#pragma once

#include "imageio/diff.h"
#include "integrator/render.h"
#include "scene/gltf_loader.h"

#include <gtest/gtest.h>

#include <string>

namespace orbitrace::test {

inline std::string source_path(const std::string& rel) { return std::string(ORBITRACE_SOURCE_DIR) + "/" + rel; }
inline std::string model_path(const std::string& rel) { return std::string(ORBITRACE_TEST_MODELS_DIR) + "/" + rel; }

inline Scene load_quiet(const std::string& file) {
    LoadOptions opt;
    opt.warn = [](const std::string&) {};
    return load_gltf(file, opt);
}

inline FrameCamera scene_camera(const Scene& scene, int width, int height) {
    FrameCamera cam;
    cam.pose = scene.cameras.at(0).pose;
    cam.projection.yfov_rad = scene.cameras.at(0).yfov_rad;
    cam.projection.width = width;
    cam.projection.height = height;
    return cam;
}

inline RenderSettings settings(int width, int height, int spp, int max_depth = 8) {
    RenderSettings s;
    s.width = width;
    s.height = height;
    s.spp = spp;
    s.max_depth = max_depth;
    return s;
}

// The issues' noise measure: imageio's rel_mse, as `orbitrace diff` computes it.
using orbitrace::rel_mse;
inline std::vector<vec3> rgb_of(const RenderOutput& out) {
    std::vector<vec3> v(out.rgba.size());
    for (size_t i = 0; i < v.size(); ++i) v[i] = vec3(out.rgba[i]);
    return v;
}

}  // namespace orbitrace::test
