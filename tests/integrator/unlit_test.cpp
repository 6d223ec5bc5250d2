// KHR_materials_unlit: a black surface emitting its base colour (scene/gltf_loader.cpp), so the
// camera sees exactly the base colour whatever lights the scene, and the material's own
// emission is ignored, as the extension says.
#include "render_util.h"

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

}  // namespace orbitrace::test
