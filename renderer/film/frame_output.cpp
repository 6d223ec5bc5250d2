#include "film/frame_output.h"

#include "camera/camera.h"

#include <algorithm>
#include <cstdio>

namespace orbitrace {

mat4 exr_world_to_camera(const CameraPose& pose) {
    dmat4 flip(1.0);
    flip[2][2] = -1.0;
    return mat4(flip * camera_from_world(pose));
}

mat4 exr_world_to_ndc(const CameraPose& pose, const PinholeProjection& projection) {
    // From OpenEXR camera space (z forward): ndc_x = 1/2 + x / (2 z tan * aspect),
    // ndc_y = 1/2 - y / (2 z tan); w = z, and z' = 1 so that z/w = 1/depth.
    const double t = std::tan(0.5 * projection.yfov_rad);
    const double a = projection.aspect();
    dmat4 ndc(0.0);  // glm: ndc[column][row]
    ndc[0][0] = 1.0 / (2.0 * t * a);
    ndc[1][1] = -1.0 / (2.0 * t);
    ndc[2][0] = 0.5;
    ndc[2][1] = 0.5;
    ndc[2][3] = 1.0;  // w = z
    ndc[3][2] = 1.0;  // z' = 1
    return mat4(ndc * dmat4(exr_world_to_camera(pose)));
}

const std::vector<std::string>& known_aovs() {
    static const std::vector<std::string> names = {"albedo", "normal", "depth", "position"};
    return names;
}

namespace {

ExrLayer vec3_layer(const std::string& name, const std::vector<vec3>& v, const char* a, const char* b, const char* c) {
    ExrLayer l{name, {a, b, c}, {}};
    l.pixels.reserve(v.size() * 3);
    for (const vec3& p : v) l.pixels.insert(l.pixels.end(), {p.x, p.y, p.z});
    return l;
}

}  // namespace

ExrImage make_frame_exr(const RenderOutput& out, const FrameInfo& info, const std::vector<std::string>& aovs) {
    ExrImage img;
    img.width = out.width;
    img.height = out.height;
    ExrLayer main{"", {"R", "G", "B", "A"}, {}};
    main.pixels.reserve(out.rgba.size() * 4);
    for (const vec4& p : out.rgba) main.pixels.insert(main.pixels.end(), {p.r, p.g, p.b, p.a});
    img.layers.push_back(std::move(main));
    for (const std::string& a : aovs) {
        if (a == "albedo") img.layers.push_back(vec3_layer("albedo", out.albedo, "R", "G", "B"));
        else if (a == "normal") img.layers.push_back(vec3_layer("normal", out.normal, "X", "Y", "Z"));
        else if (a == "position") img.layers.push_back(vec3_layer("position", out.position, "X", "Y", "Z"));
        else if (a == "depth") img.layers.push_back({"depth", {"Z"}, out.depth});
    }
    auto& at = img.attributes;
    at.emplace_back("worldToCamera", exr_world_to_camera(info.pose));
    at.emplace_back("worldToNDC", exr_world_to_ndc(info.pose, info.projection));
    at.emplace_back("orbitrace:frame", info.frame);
    at.emplace_back("orbitrace:fps", info.fps);
    at.emplace_back("orbitrace:spp", info.spp);
    at.emplace_back("orbitrace:seed", int(info.seed));
    at.emplace_back("orbitrace:maxDepth", info.max_depth);
    at.emplace_back("orbitrace:shutter", info.shutter);
    at.emplace_back("orbitrace:renderSeconds", info.render_seconds);
    at.emplace_back("orbitrace:cameraPosition", vec3(info.pose.position));
    const dquat& q = info.pose.orientation;
    char quat[128];
    std::snprintf(quat, sizeof quat, "%.17g,%.17g,%.17g,%.17g", q.w, q.x, q.y, q.z);
    at.emplace_back("orbitrace:cameraQuatWXYZ", std::string(quat));
    at.emplace_back("orbitrace:yfovDeg", degrees(info.projection.yfov_rad));
    at.emplace_back("orbitrace:scene", info.scene_file);
    at.emplace_back("orbitrace:version", std::string(ORBITRACE_VERSION));
    for (const auto& [key, value] : info.string_attributes) at.emplace_back("orbitrace:" + key, value);
    return img;
}

}  // namespace orbitrace
