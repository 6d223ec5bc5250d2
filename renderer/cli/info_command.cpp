// `orbitrace info SCENE [--json]`: what a scene holds as orbitrace sees it: world bounds, triangles
// as rendered and as stored, meshes, instances, materials, textures, cameras with their poses,
// lights, emissive triangles, animations, the extensions the file uses and how each is handled,
// and the memory a render will need. The JSON keys are documented in the README and stable.
#include "cli/commands.h"
#include "core/error.h"
#include "integrator/lights.h"
#include "scene/gltf_loader.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

namespace orbitrace::cli {
namespace {

struct InfoArgs {
    std::string scene;
    bool json = false;
    bool allow_outside_uris = false;
    int width = 640, height = 480;
};

nlohmann::ordered_json vec(const dvec3& v) { return {v.x, v.y, v.z}; }

nlohmann::ordered_json describe(const Scene& scene, const InfoArgs& a) {
    using json = nlohmann::ordered_json;
    json j;
    j["file"] = scene.file.string();
    const bool empty = scene.bounds.empty();
    j["bounds"] = empty ? json(nullptr)
                        : json{{"min", vec(dvec3(scene.bounds.lo))},
                               {"max", vec(dvec3(scene.bounds.hi))},
                               {"centre", vec(dvec3(scene.bounds.centre()))},
                               {"radius", double(scene.bounds.radius())}};
    j["triangles"] = {{"rendered", scene.rendered_triangle_count()}, {"stored", scene.stored_triangle_count()}};
    j["meshes"] = scene.meshes.size();
    j["instances"] = scene.instances.size();
    json materials = json::array();
    for (const Material& m : scene.materials) materials.push_back(m.name);
    j["materials"] = materials;
    j["variants"] = scene.material_variants;
    json textures = json::array();
    for (const Texture& t : scene.textures) textures.push_back({{"name", t.name}, {"width", t.width}, {"height", t.height}});
    j["textures"] = textures;
    json cameras = json::array();
    for (const SceneCamera& c : scene.cameras) {
        const dquat& q = c.pose.orientation;
        cameras.push_back({{"name", c.name},
                           {"position", vec(c.pose.position)},
                           {"orientation_xyzw", {q.x, q.y, q.z, q.w}},
                           {"yfov_deg", degrees(c.yfov_rad)}});
    }
    j["cameras"] = cameras;
    json lights = json::array();
    for (const PunctualLight& l : scene.lights) {
        const char* type = l.type == PunctualLight::Type::point ? "point" : l.type == PunctualLight::Type::spot ? "spot" : "directional";
        lights.push_back({{"name", l.name}, {"type", type}, {"position", vec(dvec3(l.position))}, {"intensity", vec(dvec3(l.intensity))}});
    }
    j["lights"] = lights;
    j["emissive_triangles"] = LightSampler(scene, nullptr).emissive_triangle_count();
    json animations = json::array();
    for (size_t i = 0; i < scene.nodes.size(); ++i) {
        const SceneNode& n = scene.nodes[i];
        if (n.channels.empty()) continue;
        json targets = json::array();
        for (const AnimationChannel& c : n.channels)
            targets.push_back(c.target == AnimationChannel::Target::translation ? "translation"
                              : c.target == AnimationChannel::Target::rotation  ? "rotation"
                                                                                 : "scale");
        const auto [t0, t1] = scene.node_animation_span(int32_t(i));
        animations.push_back({{"node", i}, {"name", n.name}, {"channels", targets}, {"start_s", t0}, {"end_s", t1}});
    }
    j["animations"] = animations;
    json extensions = json::array();
    for (const std::string& e : scene.extensions_used) {
        const bool required = std::find(scene.extensions_required.begin(), scene.extensions_required.end(), e) !=
                              scene.extensions_required.end();
        extensions.push_back({{"name", e}, {"required", required}, {"handling", gltf_extension_supported(e) ? "supported" : "ignored"}});
    }
    j["extensions"] = extensions;
    // Scene data, Embree's BVH (about 80 bytes a stored triangle, measured) and two frames' buffers.
    const double scene_bytes = double(scene.memory_bytes()) + 80.0 * double(scene.stored_triangle_count());
    const double frame_bytes = double(a.width) * a.height * (2.0 * 16.0 + 16.0);
    j["memory"] = {{"scene_bytes", scene_bytes}, {"frame_bytes", frame_bytes}, {"width", a.width}, {"height", a.height},
                   {"total_bytes", scene_bytes + frame_bytes}};
    return j;
}

std::string mb(double bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f MB", bytes / 1e6);
    return buf;
}

int run_info(const InfoArgs& a) {
    if (a.width < 1 || a.height < 1 || a.width > 1 << 20 || a.height > 1 << 20)
        throw input_error("--width/--height", "out of range", "1 to 1048576 pixels");
    LoadOptions opt;
    opt.allow_outside_uris = a.allow_outside_uris;
    opt.warn = [](const std::string& m) { std::fprintf(stderr, "orbitrace: warning: %s\n", m.c_str()); };
    const Scene scene = load_gltf(a.scene, opt);
    const nlohmann::ordered_json j = describe(scene, a);
    std::string out;
    if (a.json) {
        out = j.dump(2) + "\n";
    } else {
        char buf[512];
        auto line = [&](const char* fmt, auto... args) {
            std::snprintf(buf, sizeof buf, fmt, args...);
            out += buf;
        };
        line("%s\n", a.scene.c_str());
        if (j["bounds"].is_null()) line("bounds:      empty (no triangles)\n");
        else {
            const auto& b = j["bounds"];
            line("bounds:      min (%g, %g, %g)  max (%g, %g, %g)\n", b["min"][0].get<double>(), b["min"][1].get<double>(),
                 b["min"][2].get<double>(), b["max"][0].get<double>(), b["max"][1].get<double>(), b["max"][2].get<double>());
            line("             centre (%g, %g, %g)  radius %g\n", b["centre"][0].get<double>(), b["centre"][1].get<double>(),
                 b["centre"][2].get<double>(), b["radius"].get<double>());
        }
        line("triangles:   %zu rendered, %zu stored\n", scene.rendered_triangle_count(), scene.stored_triangle_count());
        line("meshes:      %zu, instances %zu, materials %zu, textures %zu\n", scene.meshes.size(), scene.instances.size(),
             scene.materials.size(), scene.textures.size());
        line("lights:      %zu punctual, %zu emissive triangles\n", scene.lights.size(), j["emissive_triangles"].get<size_t>());
        for (const std::string& v : scene.material_variants) line("variant:     '%s' (render with --variant)\n", v.c_str());
        for (const auto& c : j["cameras"])
            line("camera:      '%s' at (%g, %g, %g), yfov %g deg\n", c["name"].get<std::string>().c_str(), c["position"][0].get<double>(),
                 c["position"][1].get<double>(), c["position"][2].get<double>(), c["yfov_deg"].get<double>());
        for (const auto& an : j["animations"])
            line("animation:   node %zu '%s', %zu channels, %g s to %g s\n", an["node"].get<size_t>(), an["name"].get<std::string>().c_str(),
                 an["channels"].size(), an["start_s"].get<double>(), an["end_s"].get<double>());
        for (const auto& e : j["extensions"])
            line("extension:   %s%s: %s\n", e["name"].get<std::string>().c_str(), e["required"].get<bool>() ? " (required)" : "",
                 e["handling"].get<std::string>().c_str());
        line("memory:      about %s for the scene, %s for %dx%d frames\n", mb(j["memory"]["scene_bytes"].get<double>()).c_str(),
             mb(j["memory"]["frame_bytes"].get<double>()).c_str(), a.width, a.height);
    }
    std::fwrite(out.data(), 1, out.size(), stdout);
    if (std::fflush(stdout) != 0 || std::ferror(stdout)) throw std::runtime_error("writing to stdout failed");
    return kExitOk;
}

}  // namespace

void add_info_command(CLI::App& app, CommandList& commands) {
    CLI::App* sub = app.add_subcommand("info", "What a scene holds: bounds, triangles, materials, cameras, lights, animations, extensions, memory");
    auto a = std::make_shared<InfoArgs>();
    sub->add_option("scene", a->scene, "A .gltf or .glb file")->required();
    sub->add_flag("--json", a->json, "Print JSON (keys documented in the README)");
    sub->add_option("--width", a->width, "Frame width for the memory estimate (default 640)");
    sub->add_option("--height", a->height, "Frame height for the memory estimate (default 480)");
    sub->add_flag("--allow-outside-uris", a->allow_outside_uris, "Let buffer and image URIs name files outside the scene's folder");
    commands.push_back({sub, [a] { return run_info(*a); }});
}

}  // namespace orbitrace::cli
