// Helpers for render tests: load a shipped scene, render it in-process from its glTF camera.
#pragma once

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

}  // namespace orbitrace::test
