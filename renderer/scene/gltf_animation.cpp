// glTF animations: channels on node translation / rotation / scale, read with their samplers
// (LINEAR, STEP, CUBICSPLINE) so that a camera can ride the node hierarchy.
#include "scene/gltf_internal.h"

#include <cmath>

namespace orbitrace::gltf_detail {

// Animation channels on nodes (translation / rotation / scale), so a camera can ride the node
// hierarchy. Two animations driving the same property: the first one wins, with a warning.
void read_animations(Context& ctx, Scene& scene) {
    const auto& m = ctx.model;
    bool animates_meshes = false;
    for (size_t ai = 0; ai < m.animations.size(); ++ai) {
        const tinygltf::Animation& a = m.animations[ai];
        for (size_t ci = 0; ci < a.channels.size(); ++ci) {
            const tinygltf::AnimationChannel& c = a.channels[ci];
            const std::string where = idx("animations", ai) + "/channels/" + std::to_string(ci);
            if (c.target_node < 0) continue;  // the spec allows channels without a node (extensions)
            if (size_t(c.target_node) >= scene.nodes.size())
                ctx.fail(where + "/target/node", "node index out of range", "0.." + std::to_string(int(scene.nodes.size()) - 1), std::to_string(c.target_node));
            if (c.sampler < 0 || size_t(c.sampler) >= a.samplers.size())
                ctx.fail(where + "/sampler", "sampler index out of range", "0.." + std::to_string(int(a.samplers.size()) - 1), std::to_string(c.sampler));
            AnimationChannel ch;
            int components = 3;
            if (c.target_path == "translation") ch.target = AnimationChannel::Target::translation;
            else if (c.target_path == "scale") ch.target = AnimationChannel::Target::scale;
            else if (c.target_path == "rotation") { ch.target = AnimationChannel::Target::rotation; components = 4; }
            else {
                ctx.warn_once("animation of '" + c.target_path + "' is not supported; ignored");
                continue;
            }
            const tinygltf::AnimationSampler& smp = a.samplers[c.sampler];
            const std::string swhere = idx("animations", ai) + "/samplers/" + std::to_string(c.sampler);
            if (smp.interpolation == "STEP") ch.interpolation = AnimationChannel::Interpolation::step;
            else if (smp.interpolation == "CUBICSPLINE") ch.interpolation = AnimationChannel::Interpolation::cubic_spline;
            else if (smp.interpolation == "LINEAR" || smp.interpolation.empty()) ch.interpolation = AnimationChannel::Interpolation::linear;
            else ctx.fail(swhere + "/interpolation", "unknown interpolation", "LINEAR, STEP or CUBICSPLINE", smp.interpolation);
            ch.times = read_accessor(ctx, smp.input, 1, swhere + "/input");
            for (size_t k = 1; k < ch.times.size(); ++k)
                if (!(ch.times[k] > ch.times[k - 1]))
                    ctx.fail(swhere + "/input", "key times are not strictly increasing", "t[k] > t[k-1]",
                             "t[" + std::to_string(k) + "] = " + std::to_string(ch.times[k]) + " after " + std::to_string(ch.times[k - 1]));
            const std::vector<double> raw = read_accessor(ctx, smp.output, components, swhere + "/output");
            const size_t per_key = ch.interpolation == AnimationChannel::Interpolation::cubic_spline ? 3 : 1;
            if (raw.size() != ch.times.size() * per_key * components)
                ctx.fail(swhere + "/output", "output count does not match the key times",
                         std::to_string(ch.times.size() * per_key) + " values", std::to_string(raw.size() / components));
            // Rotation keys must be unit quaternions (a zero one normalises to NaN). Keys stored
            // as normalized integers (KHR_mesh_quantization) are only that exact to 1/127.
            const bool quantized = size_t(smp.output) < m.accessors.size() &&
                                   m.accessors[smp.output].componentType != TINYGLTF_COMPONENT_TYPE_FLOAT;
            const double unit_tolerance = quantized ? 0.02 : 1e-3;
            for (size_t v = 0; v < raw.size() / components; ++v) {
                dvec4 val(0.0);
                for (int k = 0; k < components; ++k) val[k] = raw[v * components + k];
                const bool is_key_value = per_key == 1 || v % 3 == 1;  // CUBICSPLINE: in-tangent, value, out-tangent
                const dquat key = quat_from_xyzw({val.x, val.y, val.z, val.w});
                if (ch.target == AnimationChannel::Target::rotation && is_key_value && !is_unit_quaternion(key, unit_tolerance))
                    ctx.fail(swhere + "/output", "rotation key " + std::to_string(v / per_key) + ": " + kNotUnitQuaternion,
                             unit_quaternion_expected(unit_tolerance), quaternion_norm_found(key));
                // Rotations stay in file order (x, y, z, w) until they are turned into dquat.
                ch.values.push_back(val);
            }
            if (ch.times.empty()) continue;
            SceneNode& node = scene.nodes[c.target_node];
            bool duplicate = false;
            for (const AnimationChannel& other : node.channels) duplicate |= other.target == ch.target;
            if (duplicate) {
                ctx.warn_once("node '" + node.name + "' has its " + c.target_path + " animated by more than one animation; the first is used");
                continue;
            }
            node.channels.push_back(std::move(ch));
            animates_meshes |= m.nodes[c.target_node].mesh >= 0;
        }
    }
    if (animates_meshes)
        ctx.warn_once("animated objects are rendered at rest; only a camera (or a node followed with --path gltf:NODE) is animated");
}

}  // namespace orbitrace::gltf_detail
