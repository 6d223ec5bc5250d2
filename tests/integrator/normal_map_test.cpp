// Normal maps: the tangent frame they are read in. Khronos's NormalTangentTest pairs each
// hemispherical bump of real geometry (left tile of a pair) with a flat quad whose normal map
// was baked from that bump (right tile, 0.32 to the right), in 5 UV orientations x 3 materials;
// the file has no TANGENT attribute, so the loader must generate tangents (MikkTSpace). The
// normal AOV of each normal-mapped tile is compared pixel by pixel with its geometry tile.
#include "render_util.h"

#include <cmath>
#include <cstdio>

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
    const Scene scene = load_quiet(source_path("tests/data/models/NormalTangentTest/NormalTangentTest.gltf"));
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

}  // namespace
}  // namespace orbitrace::test
