// The glTF node forest: rest transforms, the default scene's hierarchy walked depth first (every
// index checked, cycles and nodes claimed twice refused), and what the nodes carry: mesh
// placements, perspective and orthographic cameras and KHR_lights_punctual lights.
#include "scene/gltf_internal.h"

#include "camera/camera.h"

#include <cmath>

namespace orbitrace::gltf_detail {

namespace {

dmat4 local_matrix(const Context& ctx, const tinygltf::Node& node, size_t node_index) {
    const std::string where = idx("nodes", node_index);
    auto check = [&](const std::vector<double>& v, size_t n, const char* key) {
        if (!v.empty() && v.size() != n)
            ctx.fail(where + "/" + key, "wrong array length", std::to_string(n) + " numbers",
                     std::to_string(v.size()));
        for (size_t i = 0; i < v.size(); ++i)
            if (!std::isfinite(v[i]))
                ctx.fail(where + "/" + key + "/" + std::to_string(i), "non-finite number in node transform",
                         "a finite number", std::to_string(v[i]));
            else if (!fits_float(v[i]))
                ctx.fail(where + "/" + key + "/" + std::to_string(i), "number in node transform beyond float range",
                         "|x| <= 3.4e38", number_text(v[i]));
    };
    check(node.matrix, 16, "matrix");
    check(node.translation, 3, "translation");
    check(node.rotation, 4, "rotation");
    check(node.scale, 3, "scale");
    if (!node.matrix.empty()) {
        dmat4 m;
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) m[c][r] = node.matrix[c * 4 + r];  // glTF is column-major
        return m;
    }
    dmat4 t(1.0), r(1.0), s(1.0);
    if (!node.translation.empty())
        t[3] = dvec4(node.translation[0], node.translation[1], node.translation[2], 1.0);
    if (!node.rotation.empty()) {
        const dquat q = quat_from_xyzw({node.rotation[0], node.rotation[1], node.rotation[2], node.rotation[3]});
        if (!is_unit_quaternion(q)) ctx.fail(where + "/rotation", kNotUnitQuaternion, unit_quaternion_expected(), quaternion_norm_found(q));
        r = dmat4(glm::mat3_cast(glm::normalize(q)));
    }
    if (!node.scale.empty()) s = glm::scale(dmat4(1.0), dvec3(node.scale[0], node.scale[1], node.scale[2]));
    return t * r * s;
}

void add_light(Context& ctx, Scene& scene, const tinygltf::Node& node, size_t node_index, const dmat4& world) {
    auto ext = node.extensions.find("KHR_lights_punctual");
    if (ext == node.extensions.end() || !ext->second.Has("light")) return;
    const int li = number_as_int(ext->second.Get("light"));
    if (li < 0 || size_t(li) >= ctx.model.lights.size())
        ctx.fail(idx("nodes", node_index) + "/extensions/KHR_lights_punctual/light", "light index out of range",
                 "0.." + std::to_string(int(ctx.model.lights.size()) - 1), std::to_string(li));
    const tinygltf::Light& gl = ctx.model.lights[li];
    const std::string lwhere = "/extensions/KHR_lights_punctual/lights/" + std::to_string(li);
    for (size_t i = 0; i < gl.color.size(); ++i)
        if (!fits_float(gl.color[i]))
            ctx.fail(lwhere + "/color/" + std::to_string(i), "number beyond float range", "|x| <= 3.4e38", number_text(gl.color[i]));
    if (!fits_float(gl.intensity) || !fits_float(gl.range))
        ctx.fail(lwhere + (fits_float(gl.intensity) ? "/range" : "/intensity"), "number beyond float range", "|x| <= 3.4e38",
                 number_text(fits_float(gl.intensity) ? gl.range : gl.intensity));
    for (int k = 0; k < 3; ++k)
        if (!(std::abs(world[3][k]) <= kMaxCoordinate))
            ctx.fail(idx("nodes", node_index), "light position beyond the scene extent limit",
                     "|coordinate| <= 1e15", number_text(world[3][k]));
    PunctualLight l;
    l.name = gl.name;
    vec3 colour(1.0f);
    if (gl.color.size() == 3) colour = vec3(float(gl.color[0]), float(gl.color[1]), float(gl.color[2]));
    l.intensity = colour * float(gl.intensity);
    l.range = float(gl.range);
    l.position = vec3(world[3]);
    l.direction = vec3(glm::normalize(dmat3(world) * dvec3(0.0, 0.0, -1.0)));  // lights point down local -Z
    if (gl.type == "directional") l.type = PunctualLight::Type::directional;
    else if (gl.type == "spot") {
        l.type = PunctualLight::Type::spot;
        l.cos_inner = std::cos(float(gl.spot.innerConeAngle));
        l.cos_outer = std::cos(float(gl.spot.outerConeAngle));
        if (l.cos_inner <= l.cos_outer) l.cos_inner = std::min(1.0f, l.cos_outer + 1e-4f);
    } else if (gl.type == "point") l.type = PunctualLight::Type::point;
    else {
        ctx.warn_once("light type '" + gl.type + "' is not supported; light ignored");
        return;
    }
    if (!all_finite(l.intensity))
        ctx.fail(lwhere + "/intensity", "color x intensity beyond float range", "a product <= 3.4e38", number_text(gl.intensity));
    if (l.type != PunctualLight::Type::point && !all_finite(l.direction))
        ctx.fail(idx("nodes", node_index), "light has no direction", "a node transform that keeps -Z non-zero (no zero scale)");
    if (max_component(l.intensity) > 0.0f) scene.lights.push_back(l);
}

}  // namespace

std::vector<Placement> read_nodes(Context& ctx, Scene& scene) {
    const tinygltf::Model& model = ctx.model;
    // Nodes of the default scene, depth first.
    std::vector<int> roots;
    int scene_index = -1;
    if (!model.scenes.empty()) {
        scene_index = model.defaultScene >= 0 ? model.defaultScene : 0;
        if (size_t(scene_index) >= model.scenes.size())
            ctx.fail("/scene", "default scene index out of range", "0.." + std::to_string(int(model.scenes.size()) - 1), std::to_string(scene_index));
        roots = model.scenes[scene_index].nodes;
    } else {
        std::vector<bool> is_child(model.nodes.size());
        for (const auto& n : model.nodes)
            for (int c : n.children) if (c >= 0 && size_t(c) < is_child.size()) is_child[c] = true;
        for (size_t i = 0; i < model.nodes.size(); ++i) if (!is_child[i]) roots.push_back(int(i));
    }
    // glTF nodes form a forest: no node is the child of two nodes. A file that breaks this can
    // double its work per level (20 levels of two children lists each: a million placements),
    // so it is refused before anything is placed. A claim is where a node is listed: the parent
    // node (-1 for the scene's roots) and the position in its list.
    struct Claim { int parent = -2; size_t slot = 0; };
    std::vector<Claim> claimed(model.nodes.size());
    auto claim_place = [&](const Claim& c) {
        return c.parent >= 0 ? idx("nodes", c.parent) + "/children/" + std::to_string(c.slot)
                             : idx("scenes", scene_index < 0 ? 0 : scene_index) + "/nodes/" + std::to_string(c.slot);
    };
    auto claim = [&](int node, const Claim& by) {
        if (claimed[node].parent != -2)
            ctx.fail(idx("nodes", node), claim_place(claimed[node]) + " and " + claim_place(by) + " both claim node " + std::to_string(node),
                     "each node in at most one children list (glTF nodes form a forest)");
        claimed[node] = by;
    };
    for (size_t p = 0; p < model.nodes.size(); ++p)
        for (size_t c = 0; c < model.nodes[p].children.size(); ++c) {
            const int child = model.nodes[p].children[c];
            if (child < 0 || size_t(child) >= model.nodes.size())
                ctx.fail(idx("nodes", p) + "/children/" + std::to_string(c), "node index out of range",
                         "0.." + std::to_string(int(model.nodes.size()) - 1), std::to_string(child));
            claim(child, {int(p), c});
        }
    // Every node's rest transform; parents are set for nodes of the default scene below.
    scene.nodes.resize(model.nodes.size());
    for (size_t i = 0; i < model.nodes.size(); ++i) {
        const tinygltf::Node& n = model.nodes[i];
        SceneNode& sn = scene.nodes[i];
        sn.name = n.name;
        const dmat4 local = local_matrix(ctx, n, i);
        sn.has_matrix = !n.matrix.empty();
        sn.matrix = local;
        if (n.translation.size() == 3) sn.translation = dvec3(n.translation[0], n.translation[1], n.translation[2]);
        if (n.rotation.size() == 4) sn.rotation = glm::normalize(quat_from_xyzw({n.rotation[0], n.rotation[1], n.rotation[2], n.rotation[3]}));
        if (n.scale.size() == 3) sn.scale = dvec3(n.scale[0], n.scale[1], n.scale[2]);
    }
    std::vector<Placement> placements;
    // An explicit stack, not recursion: a chain of 15,000 nodes must not overflow the call
    // stack. Pre-order, children in file order, as a recursive visit would place them. A node
    // is popped once to be visited and once more (`leave`) after its subtree.
    struct Visit { int node; Claim from; bool leave; };
    std::vector<Visit> stack;
    std::vector<dmat4> worlds(model.nodes.size());
    std::vector<bool> on_path(model.nodes.size(), false), visited(model.nodes.size(), false);
    std::vector<Claim> reached(model.nodes.size());
    auto visit = [&](int ni, const Claim& from) {
        const tinygltf::Node& node = model.nodes[ni];
        const dmat4 world = (from.parent >= 0 ? worlds[from.parent] : dmat4(1.0)) * scene.nodes[ni].matrix;
        worlds[ni] = world;
        for (int c : node.children) scene.nodes[c].parent = ni;
        if (node.mesh >= 0) {
            if (size_t(node.mesh) >= model.meshes.size())
                ctx.fail(idx("nodes", ni) + "/mesh", "mesh index out of range", "0.." + std::to_string(int(model.meshes.size()) - 1), std::to_string(node.mesh));
            placements.push_back({ni, node.mesh, world});
        }
        if (node.skin >= 0) ctx.warn_once("skins are not supported; meshes are rendered in their bind pose");
        if (node.camera >= 0) {
            if (size_t(node.camera) >= model.cameras.size())
                ctx.fail(idx("nodes", ni) + "/camera", "camera index out of range", "0.." + std::to_string(int(model.cameras.size()) - 1), std::to_string(node.camera));
            const tinygltf::Camera& gc = model.cameras[node.camera];
            if (gc.type == "perspective" || gc.type == "orthographic") {
                SceneCamera cam;
                cam.name = !gc.name.empty() ? gc.name : !node.name.empty() ? node.name : "camera " + std::to_string(node.camera);
                try {
                    cam.pose = pose_from_matrix(world);
                } catch (const InputError& e) {
                    ctx.fail(idx("nodes", ni), e.what());
                }
                for (int k = 0; k < 3; ++k)
                    if (!(std::abs(cam.pose.position[k]) <= kMaxCoordinate))
                        ctx.fail(idx("nodes", ni), "camera position beyond the scene extent limit", "|coordinate| <= 1e15",
                                 number_text(cam.pose.position[k]));
                cam.node = ni;
                scene.nodes[ni].camera = int32_t(scene.cameras.size());
                if (gc.type == "orthographic") {
                    // xmag and ymag are half the view's width and height in metres; glTF says they
                    // MUST NOT be 0 and SHOULD NOT be negative: the magnitude is used.
                    const std::string where = idx("cameras", node.camera) + "/orthographic";
                    const double xmag = std::abs(gc.orthographic.xmag), ymag = std::abs(gc.orthographic.ymag);
                    if (!(xmag > 0.0 && xmag <= kMaxCoordinate))
                        ctx.fail(where + "/xmag", "magnification out of range", "0 < |xmag| <= 1e15", number_text(gc.orthographic.xmag));
                    if (!(ymag > 0.0 && ymag <= kMaxCoordinate))
                        ctx.fail(where + "/ymag", "magnification out of range", "0 < |ymag| <= 1e15", number_text(gc.orthographic.ymag));
                    if (!(xmag / ymag >= 1e-3 && xmag / ymag <= 1e3))
                        ctx.fail(where, "aspect ratio out of range", "0.001 <= xmag / ymag <= 1000", number_text(xmag / ymag));
                    cam.ortho_ymag = ymag;
                    cam.aspect = xmag / ymag;
                } else {
                    if (!(gc.perspective.yfov > 0.0 && gc.perspective.yfov < kPiD))
                        ctx.fail(idx("cameras", node.camera) + "/perspective/yfov", "field of view out of range", "0 < yfov < pi",
                                 std::to_string(gc.perspective.yfov));
                    cam.yfov_rad = gc.perspective.yfov;
                    // The image's missing side is derived from the aspect ratio: 1e-12 would ask for
                    // a frame 1.6e13 pixels high. No camera is more than 1000:1.
                    if (gc.perspective.aspectRatio != 0.0 && !(gc.perspective.aspectRatio >= 1e-3 && gc.perspective.aspectRatio <= 1e3))
                        ctx.fail(idx("cameras", node.camera) + "/perspective/aspectRatio", "aspect ratio out of range",
                                 "0.001 <= aspectRatio <= 1000", number_text(gc.perspective.aspectRatio));
                    if (gc.perspective.aspectRatio > 0.0) cam.aspect = gc.perspective.aspectRatio;
                }
                scene.cameras.push_back(cam);
            } else {
                ctx.warn_once("camera type '" + gc.type + "' is not supported (only perspective and orthographic); camera " +
                              std::to_string(node.camera) + " ignored");
            }
        }
        add_light(ctx, scene, node, ni, world);
    };
    for (size_t r = 0; r < roots.size(); ++r) {
        stack.push_back({roots[r], {-1, r}, false});
        while (!stack.empty()) {
            const Visit v = stack.back();
            stack.pop_back();
            if (v.leave) {
                on_path[v.node] = false;
                continue;
            }
            const int ni = v.node;
            if (ni < 0 || size_t(ni) >= model.nodes.size())
                ctx.fail(claim_place(v.from), "node index out of range", "0.." + std::to_string(int(model.nodes.size()) - 1), std::to_string(ni));
            if (on_path[ni]) ctx.fail(idx("nodes", ni), "the node hierarchy has a cycle");
            // Children were claimed once each above; a node reached twice is a root of the scene
            // that is also listed as a root again or as some node's child.
            if (visited[ni])
                ctx.fail(idx("nodes", ni), claim_place(reached[ni]) + " and " + claim_place(v.from) + " both claim node " + std::to_string(ni),
                         "each node once in the scene's roots and children lists (glTF nodes form a forest)");
            reached[ni] = v.from;
            visited[ni] = on_path[ni] = true;
            visit(ni, v.from);
            stack.push_back({ni, {}, true});
            const std::vector<int>& children = model.nodes[ni].children;
            for (size_t c = children.size(); c > 0; --c) stack.push_back({children[c - 1], {ni, c - 1}, false});
        }
    }
    return placements;
}

}  // namespace orbitrace::gltf_detail
