// Normal maps: the tangent frame they are read in. Khronos's NormalTangentTest pairs each
// hemispherical bump of real geometry (left tile of a pair) with a flat quad whose normal map
// was baked from that bump (right tile, 0.32 to the right), in 5 UV orientations x 3 materials;
// the file has no TANGENT attribute, so the loader must generate tangents (MikkTSpace). The
// normal AOV of each normal-mapped tile is compared pixel by pixel with its geometry tile.
#include "render_util.h"
#include "scratch.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace orbitrace::test {
namespace {

constexpr int kTile = 32;          // pixels across a tile's render
constexpr double kHalf = 0.1;      // half the width of the square each render covers (world units)
constexpr double kDistance = 20.0;  // far away: nearly orthographic, parallax of the 0.08 bump ~ 0

// Per-pixel normal AOV (normalised) of a kTile x kTile render centred on (cx, cy), looking down -Z.
std::vector<vec3> front_normals(const Renderer& r, double cx, double cy) {
    FrameCamera cam;
    const dvec3 eye(cx, cy, kDistance);
    cam.pose = {eye, look_at(eye, dvec3(cx, cy, 0.0), dvec3(0, 1, 0))};
    cam.projection = {2.0 * std::atan(kHalf / kDistance), kTile, kTile};
    RenderSettings st = settings(kTile, kTile, 4, 0);
    st.aovs = true;
    const RenderOutput out = r.render(cam, st);
    std::vector<vec3> n(out.normal.size(), vec3(0.0f));
    for (size_t i = 0; i < n.size(); ++i)
        if (out.rgba[i].a > 0.999f && glm::length2(out.normal[i]) > 0.0f) n[i] = glm::normalize(out.normal[i]);
    return n;
}

struct PairError {
    double mean_deg = 0.0;  // mean angle between the mapped and the real normal, inside the bump
    double y_agreement = 0.0;  // mean of sign(n_map.y) == sign(n_geo.y) where |n_geo.y| > 0.3
    int pixels = 0;
};

PairError compare_pair(const Renderer& r, double geometry_x, double y) {
    const std::vector<vec3> geo = front_normals(r, geometry_x, y);
    const std::vector<vec3> map = front_normals(r, geometry_x + 0.32, y);
    PairError e;
    int tilted = 0, agree = 0;
    for (int py = 0; py < kTile; ++py)
        for (int px = 0; px < kTile; ++px) {
            const double wx = ((px + 0.5) / kTile * 2.0 - 1.0) * kHalf, wy = ((py + 0.5) / kTile * 2.0 - 1.0) * kHalf;
            if (wx * wx + wy * wy > 0.08 * 0.08) continue;  // inside the bump (radius 0.092), off its rim
            const size_t i = size_t(py) * kTile + px;
            if (geo[i] == vec3(0.0f) || map[i] == vec3(0.0f)) continue;
            e.mean_deg += std::acos(std::clamp(double(glm::dot(geo[i], map[i])), -1.0, 1.0)) * 180.0 / kPiD;
            ++e.pixels;
            if (std::abs(geo[i].y) > 0.3f) {
                ++tilted;
                agree += (geo[i].y > 0.0f) == (map[i].y > 0.0f);
            }
        }
    if (e.pixels) e.mean_deg /= e.pixels;
    if (tilted) e.y_agreement = double(agree) / tilted;
    return e;
}

TEST(NormalMap, GeneratedTangentsMatchTheRealGeometryOfNormalTangentTest) {
    const Scene scene = load_quiet(model_path("NormalTangentTest/NormalTangentTest.gltf"));
    const Environment env = Environment::constant(vec3(1.0f));
    const Renderer r(scene, env);
    double worst = 0.0, worst_agreement = 1.0;
    for (double x : {-0.96, -0.16, 0.64})
        for (double y : {-0.8, -0.4, 0.0, 0.4, 0.8}) {
            const PairError e = compare_pair(r, x, y);
            std::printf("pair at (%5.2f, %5.2f): mean angle %6.2f deg, green agreement %.3f over %d px\n", x, y, e.mean_deg,
                        e.y_agreement, e.pixels);
            ASSERT_GT(e.pixels, 400) << "the tiles were not where the test looked";
            worst = std::max(worst, e.mean_deg);
            worst_agreement = std::min(worst_agreement, e.y_agreement);
        }
    EXPECT_LT(worst, 2.0);  // 0.3 degrees with MikkTSpace; 42 with the handedness the wrong way
    EXPECT_GT(worst_agreement, 0.95);
}

// A normal-mapped quad (x in [0.2, 1.2], facing +Z, the usual UV layout) and a second placement
// of it mirrored by scale -1 in x. The normal map is one colour: a normal tilted to +T and +B.
// `instanced`: both nodes use one mesh (an Instance with mirrored = true); otherwise each node
// has its own accessors and the loader bakes both into world space. `tangents`: the file
// supplies TANGENT (1, 0, 0, 1), else they are generated.
std::string write_mirrored_quads(const std::string& name, bool instanced, bool tangents) {
    const std::filesystem::path dir = scratch_dir("mirror_" + name);
    std::vector<float> f = {0.2f, -0.5f, 0, 1.2f, -0.5f, 0, 1.2f, 0.5f, 0, 0.2f, 0.5f, 0,  // POSITION
                            0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1,                          // NORMAL
                            0, 1, 1, 1, 1, 0, 0, 0,                                      // TEXCOORD_0 (v down)
                            1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1};             // TANGENT
    const uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
    std::string bin(f.size() * 4 + sizeof idx, '\0');
    std::memcpy(bin.data(), f.data(), f.size() * 4);
    std::memcpy(bin.data() + f.size() * 4, idx, sizeof idx);
    std::ofstream(dir / "quad.bin", std::ios::binary) << bin;
    auto mesh = [&](int first) {
        std::string a = R"({"primitives": [{"attributes": {"POSITION": )" + std::to_string(first) +
                        R"(, "NORMAL": )" + std::to_string(first + 1) + R"(, "TEXCOORD_0": )" + std::to_string(first + 2);
        if (tangents) a += R"(, "TANGENT": )" + std::to_string(first + 3);
        return a + R"(}, "indices": )" + std::to_string(first + 4) + R"(, "material": 0}]})";
    };
    const std::string accessors = R"({"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.2, -0.5, 0], "max": [1.2, 0.5, 0]},
        {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
        {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
        {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC4"},
        {"bufferView": 4, "componentType": 5123, "count": 6, "type": "SCALAR"})";
    const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
      "nodes": [{"mesh": 0}, {"mesh": )" + std::string(instanced ? "0" : "1") + R"(, "scale": [-1, 1, 1]}],
      "meshes": [)" + mesh(0) + ", " + mesh(5) + R"(],
      "materials": [{"normalTexture": {"index": 0}, "pbrMetallicRoughness": {"metallicFactor": 0}}],
      "textures": [{"source": 0}],
      "images": [{"uri": "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAIAAAACCAIAAAD91JpzAAAAEElEQVR4nGPYvOwdEDFAKAA+5gkdIZyTIAAAAABJRU5ErkJggg=="}],
      "buffers": [{"byteLength": )" + std::to_string(bin.size()) + R"(, "uri": "quad.bin"}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                      {"buffer": 0, "byteOffset": 96, "byteLength": 32}, {"buffer": 0, "byteOffset": 128, "byteLength": 64},
                      {"buffer": 0, "byteOffset": 192, "byteLength": 12}],
      "accessors": [)" + accessors + ", " + accessors + "]}";
    std::ofstream(dir / "quads.gltf") << json;
    return (dir / "quads.gltf").string();
}

// The mirror image of a normal map is the mirror image of its normals: at the mirrored pixel,
// (-x, y, z). A bitangent that did not flip with the mirroring would give (-x, -y, z).
void expect_mirror_symmetric_normals(const std::string& file, bool instanced) {
    const Scene scene = load_quiet(file);
    ASSERT_EQ(scene.instances.size(), 2u);
    EXPECT_EQ(scene.instances[1].mirrored, instanced);  // baked meshes are in world space
    const Environment env = Environment::constant(vec3(1.0f));  // the renderer keeps a reference
    const Renderer r(scene, env);
    FrameCamera cam;
    const dvec3 eye(0.0, 0.0, 5.0);
    cam.pose = {eye, look_at(eye, dvec3(0.0), dvec3(0, 1, 0))};
    cam.projection = {2.0 * std::atan(0.65 / 5.0), 64, 32};
    RenderSettings st = settings(64, 32, 4, 0);
    st.aovs = true;
    const RenderOutput out = r.render(cam, st);
    const vec3 mapped = glm::normalize(vec3(179, 166, 238) / 255.0f * 2.0f - 1.0f);  // the texel, in (T, B, N)
    int compared = 0;
    double worst = 0.0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            const size_t left = size_t(y) * 64 + x, right = size_t(y) * 64 + (63 - x);
            if (out.rgba[left].a < 1.0f || out.rgba[right].a < 1.0f) continue;
            const vec3 nl = glm::normalize(out.normal[left]), nr = glm::normalize(out.normal[right]);
            worst = std::max(worst, double(glm::distance(nr, mapped)));  // unmirrored: T = +x, B = +y
            worst = std::max(worst, double(glm::distance(nl, vec3(-mapped.x, mapped.y, mapped.z))));
            ++compared;
        }
    EXPECT_GT(compared, 200);
    EXPECT_LT(worst, 2e-3) << "largest distance from the expected shading normal";
}

TEST(NormalMap, MirroredInstanceFlipsTheBitangent) {
    expect_mirror_symmetric_normals(write_mirrored_quads("inst_gen", true, false), true);
    expect_mirror_symmetric_normals(write_mirrored_quads("inst_given", true, true), true);
}

TEST(NormalMap, MirroredBakedMeshFlipsTheBitangent) {
    expect_mirror_symmetric_normals(write_mirrored_quads("baked_gen", false, false), false);
    expect_mirror_symmetric_normals(write_mirrored_quads("baked_given", false, true), false);
}

}  // namespace
}  // namespace orbitrace::test
