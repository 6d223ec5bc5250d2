// KHR_materials_unlit: a black surface emitting its base colour (scene/gltf_materials.cpp), so the
// camera sees exactly the base colour whatever lights the scene, and the material's own
// emission is ignored, as the extension says.
#include "render_util.h"
#include "scratch.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

namespace orbitrace::test {

TEST(Unlit, CameraSeesTheBaseColourInAnyEnvironment) {
    const Scene scene = load_quiet(source_path("scenes/test/unlit_sphere.gltf"));  // requires the extension
    ASSERT_FALSE(scene.materials.empty());
    EXPECT_TRUE(scene.materials[0].unlit);  // (the loader appends glTF's default material)
    for (float sky : {0.0f, 1.0f, 5.0f}) {
        const Environment env = Environment::constant(vec3(sky));
        const Renderer r(scene, env);
        const RenderOutput out = r.render(scene_camera(scene, 24, 24), settings(24, 24, 16));
        int covered = 0;
        for (size_t i = 0; i < out.rgba.size(); ++i) {
            if (out.rgba[i].a < 1.0f) continue;  // silhouette pixels mix sphere and sky
            ++covered;
            EXPECT_NEAR(out.rgba[i].x, 0.25f, 1e-6f) << "sky " << sky << " pixel " << i;
            EXPECT_NEAR(out.rgba[i].y, 0.5f, 1e-6f) << "sky " << sky << " pixel " << i;
            EXPECT_NEAR(out.rgba[i].z, 0.75f, 1e-6f) << "sky " << sky << " pixel " << i;
        }
        EXPECT_GT(covered, 100);
    }
}

// COLOR_0 multiplies the colour shown: Khronos's BoxVertexColors (COLOR_0 = position on the unit
// cube) given an unlit material shows, in every covered pixel, the position AOV as colour, in a
// white sky that would otherwise light it.
TEST(Unlit, VertexColourMultipliesTheColourShown) {
    const std::filesystem::path dir = scratch_dir("unlit_box");
    std::filesystem::copy_file(model_path("BoxVertexColors/buffer.bin"), dir / "buffer.bin");
    nlohmann::json doc = nlohmann::json::parse(std::ifstream(model_path("BoxVertexColors/BoxVertexColors.gltf")));
    doc["materials"] = nlohmann::json::array({{{"extensions", {{"KHR_materials_unlit", nlohmann::json::object()}}}}});
    doc["extensionsUsed"] = {"KHR_materials_unlit"};
    for (auto& mesh : doc["meshes"])
        for (auto& prim : mesh["primitives"]) prim["material"] = 0;
    std::ofstream(dir / "box.gltf") << doc.dump();
    const Scene scene = load_quiet((dir / "box.gltf").string());
    const Environment env = Environment::constant(vec3(1.0f));
    const Renderer r(scene, env);
    const dvec3 eye(2.2, 1.9, 2.6);
    FrameCamera cam;
    cam.pose = {eye, look_at(eye, dvec3(0.5), dvec3(0, 1, 0))};
    cam.projection = {radians(35.0), 48, 48};
    RenderSettings st = settings(48, 48, 4);
    st.aovs = true;
    const RenderOutput out = r.render(cam, st);
    int covered = 0;
    double worst = 0.0;
    for (size_t i = 0; i < out.rgba.size(); ++i) {
        if (out.rgba[i].a < 1.0f) continue;
        worst = std::max(worst, double(max_component(glm::abs(vec3(out.rgba[i]) - glm::clamp(out.position[i], 0.0f, 1.0f)))));
        ++covered;
    }
    EXPECT_GT(covered, 600);
    EXPECT_LT(worst, 1e-4) << "largest |colour - position| over " << covered << " pixels";
}

}  // namespace orbitrace::test
