// KHR_materials_specular textures: specularTexture's alpha scales specularFactor, and
// specularColorTexture's RGB (sRGB) scales specularColorFactor. The albedo AOV of a dielectric
// is its directional albedo, base x (1 - E(wo)) + E(wo), with the specular layer's E from F0 =
// min(((ior - 1) / (ior + 1))^2 x specular colour, 1) x specular, so each quad's AOV must be
// what GltfBsdf gives for the expected textured parameters, seen from the camera.
#include "integrator/bsdf.h"
#include "render_util.h"
#include "scratch.h"

#include <cmath>
#include <cstdio>
#include <fstream>

namespace orbitrace::test {
namespace {

// 2x2 PNGs: RGBA (255, 255, 255, 128) and RGB (255, 128, 0).
const char* kAlpha128 = "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAIAAAACCAYAAABytg0kAAAAEUlEQVR4nGP4//9/AwgzwBgAgKAN9bWuqBwAAAAASUVORK5CYII=";
const char* kOrange = "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAIAAAACCAIAAAD91JpzAAAAEElEQVR4nGP438AARAwQCgAt7gX9iz9uhAAAAABJRU5ErkJggg==";

float srgb_decode(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

// Three quads side by side (x in [-1.5, -0.5], [-0.5, 0.5], [0.5, 1.5], facing +Z), one mesh
// each, with materials 0..2.
std::string write_scene(const std::string& materials) {
    const std::filesystem::path dir = scratch_dir("specular_textures");
    std::string bin;
    auto put = [&](const void* p, size_t n) { bin.append(static_cast<const char*>(p), n); };
    for (int q = 0; q < 3; ++q) {
        const float x0 = -1.45f + q, x1 = x0 + 0.9f;
        const float pos[12] = {x0, -0.45f, 0, x1, -0.45f, 0, x1, 0.45f, 0, x0, 0.45f, 0};
        put(pos, sizeof pos);
    }
    const float n[12] = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    const float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
    const uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
    put(n, sizeof n);
    put(uv, sizeof uv);
    put(idx, sizeof idx);
    std::ofstream(dir / "quads.bin", std::ios::binary) << bin;
    std::string meshes, nodes, accessors, views;
    for (int q = 0; q < 3; ++q) {
        const std::string c = std::to_string(q);
        meshes += std::string(q ? ", " : "") + R"({"primitives": [{"attributes": {"POSITION": )" + c +
                  R"(, "NORMAL": 3, "TEXCOORD_0": 4}, "indices": 5, "material": )" + c + "}]}";
        nodes += std::string(q ? ", " : "") + R"({"mesh": )" + c + "}";
        views += R"({"buffer": 0, "byteOffset": )" + std::to_string(48 * q) + R"(, "byteLength": 48}, )";
        accessors += R"({"bufferView": )" + c + R"(, "componentType": 5126, "count": 4, "type": "VEC3", "min": [)" +
                     std::to_string(-1.45 + q) + R"(, -0.45, 0], "max": [)" + std::to_string(-0.55 + q) + R"(, 0.45, 0]}, )";
    }
    views += R"({"buffer": 0, "byteOffset": 144, "byteLength": 48}, {"buffer": 0, "byteOffset": 192, "byteLength": 32},
                {"buffer": 0, "byteOffset": 224, "byteLength": 12})";
    accessors += R"({"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC3"},
                    {"bufferView": 4, "componentType": 5126, "count": 4, "type": "VEC2"},
                    {"bufferView": 5, "componentType": 5123, "count": 6, "type": "SCALAR"})";
    const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1, 2]}],
      "extensionsUsed": ["KHR_materials_specular", "KHR_materials_ior"],
      "nodes": [)" + nodes + R"(], "meshes": [)" + meshes + R"(], "materials": [)" + materials + R"(],
      "textures": [{"source": 0}, {"source": 1}],
      "images": [{"uri": ")" + std::string(kAlpha128) + R"("}, {"uri": ")" + kOrange + R"("}],
      "buffers": [{"byteLength": )" + std::to_string(bin.size()) + R"(, "uri": "quads.bin"}],
      "bufferViews": [)" + views + R"(], "accessors": [)" + accessors + "]}";
    std::ofstream(dir / "quads.gltf") << json;
    return (dir / "quads.gltf").string();
}

TEST(SpecularTextures, StrengthAndColourTexturesScaleTheirFactors) {
    // ior 3 makes the dielectric F0 0.25, so the textures move the albedo by up to a quarter of
    // (1 - base): a grey base, since a white one's albedo is 1 whatever the specular layer.
    const std::string common = R"("pbrMetallicRoughness": {"baseColorFactor": [0.25, 0.25, 0.25, 1], "metallicFactor": 0, "roughnessFactor": 0.5}, "extensions": {"KHR_materials_ior": {"ior": 3}, )";
    const std::string file = write_scene(
        "{" + common + R"("KHR_materials_specular": {"specularTexture": {"index": 0}}}}, )" +
        "{" + common + R"("KHR_materials_specular": {"specularColorTexture": {"index": 1}, "specularColorFactor": [1, 1, 0.5]}}}, )" +
        "{" + common + R"("KHR_materials_specular": {"specularFactor": 0.8, "specularTexture": {"index": 0},
                           "specularColorFactor": [0.5, 1, 1], "specularColorTexture": {"index": 1}}}})");
    const Scene scene = load_quiet(file);
    const Environment env = Environment::constant(vec3(1.0f));
    const Renderer r(scene, env);
    FrameCamera cam;
    const dvec3 eye(0, 0, 8);
    cam.pose = {eye, look_at(eye, dvec3(0.0), dvec3(0, 1, 0))};
    cam.projection = {2.0 * std::atan(0.5 / 8.0), 60, 20};  // x in [-1.5, 1.5], y in [-0.5, 0.5]
    RenderSettings st = settings(60, 20, 4, 0);
    st.aovs = true;
    const RenderOutput out = r.render(cam, st);

    const float a = 128.0f / 255.0f;
    const vec3 orange(1.0f, srgb_decode(128.0f / 255.0f), 0.0f);
    const GltfBsdf expected[3] = {
        GltfBsdf(vec3(0.25f), 0.0f, 0.5f, 3.0f, a, vec3(1.0f)),
        GltfBsdf(vec3(0.25f), 0.0f, 0.5f, 3.0f, 1.0f, orange * vec3(1, 1, 0.5f)),
        GltfBsdf(vec3(0.25f), 0.0f, 0.5f, 3.0f, 0.8f * a, orange * vec3(0.5f, 1, 1)),
    };
    const GltfBsdf untextured(vec3(0.25f), 0.0f, 0.5f, 3.0f, 1.0f, vec3(1.0f));
    const vec3 head_on(0.0f, 0.0f, 1.0f);
    double worst[3] = {0, 0, 0};
    int pixels[3] = {0, 0, 0};
    for (size_t i = 0; i < out.rgba.size(); ++i) {
        if (out.rgba[i].a < 1.0f) continue;
        const int q = std::clamp(int(std::floor(out.position[i].x + 1.5f)), 0, 2);
        // The quads face +z: the view's cosine is the direction to the camera's z.
        const vec3 wo(0.0f, 0.0f, glm::normalize(vec3(eye) - out.position[i]).z);
        worst[q] = std::max(worst[q], double(max_component(glm::abs(out.albedo[i] - expected[q].albedo(wo)))));
        ++pixels[q];
    }
    for (int q = 0; q < 3; ++q) {
        std::printf("quad %d: expected albedo (%.4f, %.4f, %.4f) (untextured %.4f), largest error %.3g over %d px\n", q,
                    expected[q].albedo(head_on).x, expected[q].albedo(head_on).y, expected[q].albedo(head_on).z,
                    untextured.albedo(head_on).x, worst[q], pixels[q]);
        EXPECT_GT(pixels[q], 200);
        EXPECT_LT(worst[q], 1e-3);
    }
}

}  // namespace
}  // namespace orbitrace::test
