// Motion blur follows the path: during an orbit's shutter the camera moves along the arc, so the
// pivot stays sharp on its pixel while the rest of the frame smears.
#include "camera/camera_path.h"
#include "render_util.h"

namespace orbitrace::test {

TEST(MotionBlur, OrbitKeepsThePivotSharpAndBlursTheRest) {
    const Scene scene = load_quiet(source_path("scenes/blog_scene.gltf"));
    const CameraPath path = load_camera_path(source_path("camera_paths/blog_orbit_y.json"));
    const Environment env = Environment::constant(vec3(0.0f));
    const Renderer r(scene, env);
    const int w = 64, h = 48;
    FrameCamera cam;
    cam.projection = {path.yfov_rad().value_or(radians(40.0)), w, h};
    cam.path = &path;
    cam.frame = 10;
    RenderSettings st = settings(w, h, 64, 2);
    const RenderOutput sharp = r.render(cam, st);
    cam.shutter = 1.0;  // 3 degrees of orbit during the exposure
    const RenderOutput blurred = r.render(cam, st);

    // Mean absolute difference near the image centre (the pivot, the cube at the origin) and
    // in a band at the left and right edges, which sweep the most.
    auto region_diff = [&](int x0, int x1, int y0, int y1) {
        double d = 0.0;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                const size_t i = size_t(y) * w + x;
                d += luminance(glm::abs(vec3(sharp.rgba[i]) - vec3(blurred.rgba[i])));
            }
        return d / double((x1 - x0) * (y1 - y0));
    };
    const double centre = region_diff(w / 2 - 3, w / 2 + 3, h / 2 - 3, h / 2 + 3);
    const double edges = 0.5 * (region_diff(0, 8, 0, h) + region_diff(w - 8, w, 0, h));
    EXPECT_LT(centre, 0.25 * edges) << "centre " << centre << " edges " << edges;

    // The camera positions the shutter samples lie on the orbit's circle, not on its chord.
    const double radius = glm::length(path.pose_at(10).position);
    for (double t = 0.0; t <= 1.0; t += 0.125)
        EXPECT_NEAR(glm::length(path.pose_at(10 + t).position), radius, 1e-9);
}

}  // namespace orbitrace::test
