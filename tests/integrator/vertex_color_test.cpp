// COLOR_0 vertex colours multiply base colour and alpha (glTF 2.0 core). The albedo AOV of a
// metallic surface is its base colour, so where the colours are an affine function of position
// the AOV must equal that function of the position AOV in every pixel (a pixel's mean over its
// samples keeps an affine function exact).
#include "render_util.h"
#include "scratch.h"

#include <array>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>

namespace orbitrace::test {
namespace {

RenderOutput render_aovs(const Scene& scene, const Environment& env, dvec3 eye, dvec3 target, double yfov, int w, int h,
                         int spp) {
    const Renderer r(scene, env);
    FrameCamera cam;
    cam.pose = {eye, look_at(eye, target, dvec3(0, 1, 0))};
    cam.projection = {yfov, w, h};
    RenderSettings st = settings(w, h, spp, 0);
    st.aovs = true;
    return r.render(cam, st);
}

TEST(VertexColors, BoxVertexColorsAlbedoIsTheColourOfEachPoint) {
    // Khronos's BoxVertexColors: the unit cube [0, 1]^3 with COLOR_0 (float VEC3) = position, the
    // default material (metallic 1: albedo = base colour = the vertex colour).
    const Scene scene = load_quiet(model_path("BoxVertexColors/BoxVertexColors.gltf"));
    const Environment env = Environment::constant(vec3(1.0f));
    const RenderOutput out = render_aovs(scene, env, dvec3(2.2, 1.9, 2.6), dvec3(0.5), radians(35.0), 48, 48, 4);
    int covered = 0;
    double worst = 0.0;
    for (size_t i = 0; i < out.rgba.size(); ++i) {
        if (out.rgba[i].a < 1.0f) continue;
        worst = std::max(worst, double(max_component(glm::abs(out.albedo[i] - glm::clamp(out.position[i], 0.0f, 1.0f)))));
        ++covered;
    }
    std::printf("BoxVertexColors: largest |albedo - position| %.3g over %d pixels\n", worst, covered);
    EXPECT_GT(covered, 600);
    EXPECT_LT(worst, 1e-4) << "largest |albedo - position| over " << covered << " pixels";
}

// Quads in the z = 0 plane, facing +Z, with colours given per corner as one accessor type.
struct Quad {
    float x0, y0, x1, y1;
    int component_type = 0;  // 0: no COLOR_0; else 5121 / 5123 (normalized) or 5126
    int components = 4;      // VEC3 or VEC4
    vec4 corner[4];          // (x0,y0) (x1,y0) (x1,y1) (x0,y1)
    int material = 0;
    int mesh = 0;            // quads with the same mesh are primitives of it
};

class GltfWriter {
public:
    int accessor(const void* data, size_t bytes, int component_type, int count, const char* type, bool normalized,
                 const std::string& extra = "") {
        while (m_bin.size() % 4) m_bin.push_back('\0');
        const size_t offset = m_bin.size();
        m_bin.append(static_cast<const char*>(data), bytes);
        m_views.push_back(R"({"buffer": 0, "byteOffset": )" + std::to_string(offset) + R"(, "byteLength": )" +
                          std::to_string(bytes) + "}");
        m_accessors.push_back(R"({"bufferView": )" + std::to_string(m_views.size() - 1) + R"(, "componentType": )" +
                              std::to_string(component_type) + R"(, "count": )" + std::to_string(count) + R"(, "type": ")" +
                              type + "\"" + (normalized ? R"(, "normalized": true)" : "") + extra + "}");
        return int(m_accessors.size()) - 1;
    }
    std::string write(const std::filesystem::path& dir, const std::string& meshes_and_nodes) {
        std::ofstream(dir / "scene.bin", std::ios::binary) << m_bin;
        std::string text = R"({"asset": {"version": "2.0"}, "scene": 0, )" + meshes_and_nodes +
                           R"(, "buffers": [{"byteLength": )" + std::to_string(m_bin.size()) + R"(, "uri": "scene.bin"}], "bufferViews": [)";
        for (size_t i = 0; i < m_views.size(); ++i) text += (i ? ", " : "") + m_views[i];
        text += R"(], "accessors": [)";
        for (size_t i = 0; i < m_accessors.size(); ++i) text += (i ? ", " : "") + m_accessors[i];
        text += "]}";
        std::ofstream(dir / "scene.gltf") << text;
        return (dir / "scene.gltf").string();
    }

private:
    std::string m_bin;
    std::vector<std::string> m_views, m_accessors;
};

// `instance_first`: mesh 0 is placed a second time, far off to the side, so both its placements
// are instances (not baked) and their materials come from the per-instance table.
std::string write_quads(const std::string& name, const std::vector<Quad>& quads, const std::string& materials,
                        bool instance_first = false) {
    GltfWriter g;
    std::map<int, std::vector<std::string>> prims;
    for (const Quad& q : quads) {
        const float p[12] = {q.x0, q.y0, 0, q.x1, q.y0, 0, q.x1, q.y1, 0, q.x0, q.y1, 0};
        const float n[12] = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
        const uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
        const std::string bounds = R"(, "min": [)" + std::to_string(q.x0) + ", " + std::to_string(q.y0) + R"(, 0], "max": [)" +
                                   std::to_string(q.x1) + ", " + std::to_string(q.y1) + ", 0]";
        std::string prim = R"({"attributes": {"POSITION": )" + std::to_string(g.accessor(p, sizeof p, 5126, 4, "VEC3", false, bounds)) +
                           R"(, "NORMAL": )" + std::to_string(g.accessor(n, sizeof n, 5126, 4, "VEC3", false));
        if (q.component_type) {
            const char* type = q.components == 3 ? "VEC3" : "VEC4";
            std::vector<float> f;
            std::vector<uint8_t> b;
            std::vector<uint16_t> s;
            for (const vec4& c : q.corner)
                for (int k = 0; k < q.components; ++k) {
                    f.push_back(c[k]);
                    b.push_back(uint8_t(std::lround(c[k] * 255.0f)));
                    s.push_back(uint16_t(std::lround(c[k] * 65535.0f)));
                }
            int a = -1;
            if (q.component_type == 5126) a = g.accessor(f.data(), f.size() * 4, 5126, 4, type, false);
            if (q.component_type == 5121) a = g.accessor(b.data(), b.size(), 5121, 4, type, true);
            if (q.component_type == 5123) a = g.accessor(s.data(), s.size() * 2, 5123, 4, type, true);
            prim += R"(, "COLOR_0": )" + std::to_string(a);
        }
        prim += R"(}, "indices": )" + std::to_string(g.accessor(idx, sizeof idx, 5123, 6, "SCALAR", false)) +
                R"(, "material": )" + std::to_string(q.material) + "}";
        prims[q.mesh].push_back(prim);
    }
    std::string meshes = R"("meshes": [)", nodes = R"("nodes": [)", roots = R"("scenes": [{"nodes": [)";
    for (const auto& [mesh, ps] : prims) {
        meshes += (mesh ? ", " : "") + std::string(R"({"primitives": [)");
        for (size_t i = 0; i < ps.size(); ++i) meshes += (i ? ", " : "") + ps[i];
        meshes += "]}";
        nodes += (mesh ? ", " : "") + std::string(R"({"mesh": )") + std::to_string(mesh) + "}";
        roots += (mesh ? ", " : "") + std::to_string(mesh);
    }
    if (instance_first) {
        nodes += R"(, {"mesh": 0, "translation": [100, 0, 0]})";
        roots += ", " + std::to_string(prims.size());
    }
    return g.write(scratch_dir("vertex_colors_" + name), meshes + "], " + nodes + "], " + roots + "]}], " + materials);
}

// Colours affine in position over a quad: (0.2 + 0.6 u, 0.2 + 0.6 v, 0.8 - 0.6 u), exact in 8 and
// 16 bits (51/255, 204/255; 13107/65535, 52428/65535), with alpha `a`.
void affine_corners(Quad& q, float a0, float a1) {
    q.corner[0] = vec4(0.2f, 0.2f, 0.8f, a0);
    q.corner[1] = vec4(0.8f, 0.2f, 0.2f, a1);
    q.corner[2] = vec4(0.8f, 0.8f, 0.2f, a1);
    q.corner[3] = vec4(0.2f, 0.8f, 0.8f, a0);
}
vec3 affine_color(const Quad& q, vec3 p) {
    const float u = (p.x - q.x0) / (q.x1 - q.x0), v = (p.y - q.y0) / (q.y1 - q.y0);
    return vec3(0.2f + 0.6f * u, 0.2f + 0.6f * v, 0.8f - 0.6f * u);
}

void expect_every_accessor_type(bool instanced) {
    // Row 1: unsigned byte VEC4 and, in the same mesh, a primitive without COLOR_0;
    // row 2: unsigned short VEC3 and float VEC4. Material 0: metallic, base colour (0.5, 1, 0.75).
    std::vector<Quad> quads(4);
    quads[0] = {-1.1f, 0.1f, -0.1f, 1.1f, 5121, 4};
    quads[1] = {0.1f, 0.1f, 1.1f, 1.1f, 0};
    quads[2] = {-1.1f, -1.1f, -0.1f, -0.1f, 5123, 3};
    quads[3] = {0.1f, -1.1f, 1.1f, -0.1f, 5126, 4};
    for (Quad& q : quads) affine_corners(q, 1.0f, 1.0f);
    quads[2].mesh = 1;
    quads[3].mesh = 2;
    const std::string file = write_quads(
        instanced ? "types_instanced" : "types", quads,
        R"("materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.5, 1, 0.75, 1], "metallicFactor": 1}}])", instanced);
    const Scene scene = load_quiet(file);
    ASSERT_EQ(scene.meshes.size(), 3u);
    EXPECT_EQ(scene.instances[0].identity, !instanced);
    EXPECT_EQ(scene.meshes[scene.instances[0].mesh].colors.size(), 8u);  // the primitive without COLOR_0 got white
    const Environment env = Environment::constant(vec3(1.0f));
    const RenderOutput out = render_aovs(scene, env, dvec3(0, 0, 6), dvec3(0), 2.0 * std::atan(1.2 / 6.0), 48, 48, 4);
    const vec3 factor(0.5f, 1.0f, 0.75f);
    std::array<double, 4> worst{};
    std::array<int, 4> pixels{};
    for (size_t i = 0; i < out.rgba.size(); ++i) {
        if (out.rgba[i].a < 1.0f) continue;
        const vec3 p = out.position[i];
        const int k = (p.y < 0.0f ? 2 : 0) + (p.x > 0.0f ? 1 : 0);
        const vec3 expected = k == 1 ? factor : factor * affine_color(quads[k], p);
        worst[k] = std::max(worst[k], double(max_component(glm::abs(out.albedo[i] - expected))));
        ++pixels[k];
    }
    const char* what[4] = {"unsigned byte VEC4", "no COLOR_0", "unsigned short VEC3", "float VEC4"};
    for (int k = 0; k < 4; ++k) {
        std::printf("%s%s: largest |albedo - expected| %.3g over %d pixels\n", what[k], instanced ? " (instanced)" : "",
                    worst[k], pixels[k]);
        EXPECT_GT(pixels[k], 200) << what[k];
        EXPECT_LT(worst[k], 2e-5) << what[k];
    }
}

TEST(VertexColors, EveryAccessorTypeMultipliesTheBaseColourAndPrimitivesWithoutAreWhite) {
    expect_every_accessor_type(false);
}

TEST(VertexColors, InstancedMeshesReadTheirColoursToo) { expect_every_accessor_type(true); }

TEST(VertexColors, VertexAlphaIsCutByMaskAndBlended) {
    // Left: MASK (cutoff 0.5) with alpha running 0 -> 1 from left to right: the left half is cut.
    // Right: BLEND with alpha 0.25 everywhere: a quarter of the camera samples stop there.
    std::vector<Quad> quads(2);
    quads[0] = {-1.1f, -0.5f, -0.1f, 0.5f, 5126, 4};
    quads[1] = {0.1f, -0.5f, 1.1f, 0.5f, 5121, 4};
    affine_corners(quads[0], 0.0f, 1.0f);
    affine_corners(quads[1], 0.25f, 0.25f);
    quads[0].material = 0;
    quads[1].material = 1;
    quads[1].mesh = 1;
    const std::string file = write_quads("alpha", quads,
                                         R"("materials": [{"alphaMode": "MASK", "alphaCutoff": 0.5}, {"alphaMode": "BLEND"}])");
    const Scene scene = load_quiet(file);
    const Environment env = Environment::constant(vec3(1.0f));
    const int w = 48, h = 24;
    const RenderOutput out = render_aovs(scene, env, dvec3(0, 0, 6), dvec3(0), 2.0 * std::atan(0.6 / 6.0), w, h, 64);
    // Columns by world x on the z = 0 plane (camera at x = 0, half-width 1.2).
    auto column_x = [&](int x) { return ((x + 0.5) / w * 2.0 - 1.0) * 1.2; };
    double blend = 0.0;
    int blend_n = 0;
    for (int y = 4; y < h - 4; ++y)
        for (int x = 0; x < w; ++x) {
            const double wx = column_x(x);
            const float a = out.rgba[size_t(y) * w + x].a;
            if (wx > -1.0 && wx < -0.7) {
                EXPECT_EQ(a, 0.0f) << "masked out at x = " << wx;
            }
            if (wx > -0.5 && wx < -0.2) {
                EXPECT_EQ(a, 1.0f) << "kept at x = " << wx;
            }
            if (wx > 0.2 && wx < 1.0) {
                blend += a;
                ++blend_n;
            }
        }
    std::printf("BLEND alpha 0.25: mean coverage %.4f over %d pixels\n", blend / blend_n, blend_n);
    ASSERT_GT(blend_n, 100);
    EXPECT_NEAR(blend / blend_n, 0.25, 0.02);  // 0.25 +- 5 sigma of 64 spp x ~230 px
}

}  // namespace
}  // namespace orbitrace::test
