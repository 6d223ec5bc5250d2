// Compressed glTF geometry, decoded before any stage reads an accessor: KHR_draco_mesh_compression
// (Draco, Debian's libdraco) and EXT_meshopt_compression (meshoptimizer). Decoded bytes become new
// buffers and bufferViews of the model, and the accessors are pointed at them, so everything
// decoded then goes through the same checked accessor reading as uncompressed data (counts,
// types, ranges, index bounds). A buffer the decoder rejects is an InputError naming its place.
#include "scene/gltf_internal.h"

#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>
#include <meshoptimizer.h>

#include <cmath>
#include <cstring>
#include <limits>

namespace orbitrace::gltf_detail {

namespace {

constexpr const char* kDraco = "KHR_draco_mesh_compression";
constexpr const char* kMeshopt = "EXT_meshopt_compression";
// A meshopt bufferView states its decoded size (count x byteStride) in a few bytes of JSON.
constexpr size_t kMaxDecodedViewBytes = size_t(1) << 30;

// Appends `bytes` as a new buffer with one bufferView over all of it; returns the view's index.
int add_decoded_view(tinygltf::Model& model, std::vector<unsigned char> bytes) {
    tinygltf::Buffer buffer;
    buffer.data = std::move(bytes);
    tinygltf::BufferView view;
    view.buffer = int(model.buffers.size());
    view.byteOffset = 0;
    view.byteLength = buffer.data.size();
    model.buffers.push_back(std::move(buffer));
    model.bufferViews.push_back(view);
    return int(model.bufferViews.size()) - 1;
}

template <typename T>
std::vector<unsigned char> convert_attribute(const draco::PointAttribute& att, uint32_t points, int components,
                                             bool* ok) {
    std::vector<unsigned char> out(size_t(points) * components * sizeof(T));
    T value[4] = {};  // components <= 4
    for (uint32_t p = 0; p < points && *ok; ++p) {
        *ok = att.ConvertValue<T>(att.mapped_index(draco::PointIndex(p)), int8_t(components), value);
        std::memcpy(out.data() + size_t(p) * components * sizeof(T), value, components * sizeof(T));
    }
    return out;
}

void decode_draco_primitive(Context& ctx, tinygltf::Model& model, tinygltf::Primitive& prim, const std::string& where) {
    const tinygltf::Value& ext = prim.extensions.at(kDraco);
    const std::string ewhere = where + "/extensions/" + kDraco;
    if (!ext.Has("bufferView")) ctx.fail(ewhere + "/bufferView", "missing bufferView", "a bufferView index");
    const int view = number_as_int(ext.Get("bufferView"));
    const std::span<const uint8_t> bytes = view_bytes(ctx, view, ewhere + "/bufferView");
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    draco::Decoder decoder;
    std::unique_ptr<draco::Mesh> mesh;
    try {
        auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
        if (!decoded.ok())
            ctx.fail(ewhere + "/bufferView", "Draco data cannot be decoded", "a Draco-encoded triangle mesh",
                     decoded.status().error_msg_string());
        mesh = std::move(decoded).value();
    } catch (const std::bad_alloc&) {
        ctx.fail(ewhere + "/bufferView", "Draco data cannot be decoded", "a Draco-encoded triangle mesh", "out of memory");
    }
    if (!mesh) ctx.fail(ewhere + "/bufferView", "Draco data cannot be decoded", "a Draco-encoded triangle mesh");
    const uint32_t points = mesh->num_points();

    // Indices: the accessor names the count, the data is the decoded faces (as 32-bit indices).
    if (prim.indices >= 0) {
        if (size_t(prim.indices) >= model.accessors.size())
            ctx.fail(where + "/indices", "accessor index out of range",
                     "0.." + std::to_string(int(model.accessors.size()) - 1), std::to_string(prim.indices));
        tinygltf::Accessor& acc = model.accessors[prim.indices];
        const size_t corners = size_t(mesh->num_faces()) * 3;
        if (acc.count != corners)
            ctx.fail(idx("accessors", prim.indices) + "/count", "Draco index count differs from the accessor's",
                     std::to_string(acc.count), std::to_string(corners));
        std::vector<unsigned char> out(corners * 4);
        for (uint32_t f = 0; f < mesh->num_faces(); ++f)
            for (int k = 0; k < 3; ++k) {
                const uint32_t v = mesh->face(draco::FaceIndex(f))[k].value();
                std::memcpy(out.data() + (size_t(f) * 3 + k) * 4, &v, 4);
            }
        acc.bufferView = add_decoded_view(model, std::move(out));
        acc.byteOffset = 0;
        acc.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        acc.sparse = {};
    }
    // Attributes: the extension maps a glTF attribute name to a Draco attribute id; the data is
    // written in the accessor's own component type, so its `normalized` applies as usual.
    if (!ext.Has("attributes") || !ext.Get("attributes").IsObject())
        ctx.fail(ewhere + "/attributes", "missing attributes", "an object of attribute ids");
    const tinygltf::Value& ids = ext.Get("attributes");
    for (const std::string& name : ids.Keys()) {
        const std::string awhere = ewhere + "/attributes/" + name;
        auto it = prim.attributes.find(name);
        if (it == prim.attributes.end())
            ctx.fail(awhere, "Draco attribute not among the primitive's attributes", "an attribute of the primitive", name);
        const int id = number_as_int(ids.Get(name));
        const draco::PointAttribute* att = id >= 0 ? mesh->GetAttributeByUniqueId(uint32_t(id)) : nullptr;
        if (!att) ctx.fail(awhere, "no such attribute in the Draco data", "a Draco attribute id", describe_value(ids.Get(name)));
        if (it->second < 0 || size_t(it->second) >= model.accessors.size())
            ctx.fail(where + "/attributes/" + name, "accessor index out of range",
                     "0.." + std::to_string(int(model.accessors.size()) - 1), std::to_string(it->second));
        tinygltf::Accessor& acc = model.accessors[it->second];
        const int components = component_count(acc.type);
        if (components == 0 || components > 4 || component_size(acc.componentType) == 0)
            ctx.fail(idx("accessors", it->second), "unknown accessor type or componentType");
        if (acc.count != points)
            ctx.fail(idx("accessors", it->second) + "/count", "Draco point count differs from the accessor's",
                     std::to_string(acc.count), std::to_string(points));
        bool ok = true;
        std::vector<unsigned char> out;
        switch (acc.componentType) {
            case TINYGLTF_COMPONENT_TYPE_BYTE: out = convert_attribute<int8_t>(*att, points, components, &ok); break;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out = convert_attribute<uint8_t>(*att, points, components, &ok); break;
            case TINYGLTF_COMPONENT_TYPE_SHORT: out = convert_attribute<int16_t>(*att, points, components, &ok); break;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: out = convert_attribute<uint16_t>(*att, points, components, &ok); break;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: out = convert_attribute<uint32_t>(*att, points, components, &ok); break;
            default: out = convert_attribute<float>(*att, points, components, &ok); break;
        }
        if (!ok) ctx.fail(awhere, "Draco attribute cannot be converted to the accessor's type");
        acc.bufferView = add_decoded_view(model, std::move(out));
        acc.byteOffset = 0;
        acc.sparse = {};
    }
}

// EXT_meshopt_compression: a bufferView whose bytes are the decoded form of a range of another
// (compressed) buffer; its own buffer is a fallback that may hold nothing.
void decode_meshopt_views(Context& ctx, tinygltf::Model& model) {
    for (size_t vi = 0; vi < model.bufferViews.size(); ++vi) {
        auto it = model.bufferViews[vi].extensions.find(kMeshopt);
        if (it == model.bufferViews[vi].extensions.end()) continue;
        const tinygltf::Value ext = it->second;
        const std::string where = idx("bufferViews", vi) + "/extensions/" + kMeshopt;
        auto integer = [&](const char* key, bool required, int64_t fallback) -> int64_t {
            if (!ext.Has(key)) {
                if (required) ctx.fail(where + "/" + key, "missing property", "a non-negative integer");
                return fallback;
            }
            const tinygltf::Value& v = ext.Get(key);
            const double d = v.IsNumber() ? v.GetNumberAsDouble() : -1.0;
            if (!(d >= 0.0 && d <= 9007199254740992.0 && d == std::floor(d)))
                ctx.fail(where + "/" + key, "wrong value", "a non-negative integer", describe_value(v));
            return int64_t(d);
        };
        auto text = [&](const char* key, const char* fallback) {
            return ext.Has(key) && ext.Get(key).IsString() ? ext.Get(key).Get<std::string>() : std::string(fallback);
        };
        const int64_t buffer = integer("buffer", true, 0);
        const int64_t offset = integer("byteOffset", false, 0);
        const int64_t length = integer("byteLength", true, 0);
        const int64_t stride = integer("byteStride", true, 0);
        const int64_t count = integer("count", true, 0);
        const std::string mode = text("mode", "");
        const std::string filter = text("filter", "NONE");
        if (buffer >= int64_t(model.buffers.size()))
            ctx.fail(where + "/buffer", "buffer index out of range", "0.." + std::to_string(int(model.buffers.size()) - 1),
                     std::to_string(buffer));
        const std::vector<unsigned char>& data = model.buffers[size_t(buffer)].data;
        if (size_t(offset) > data.size() || size_t(length) > data.size() - size_t(offset))
            ctx.fail(where, "compressed range extends past its buffer", "byteOffset + byteLength <= " + std::to_string(data.size()),
                     "byteOffset " + std::to_string(offset) + ", byteLength " + std::to_string(length));
        if (stride == 0 || stride > 256 || (mode == "ATTRIBUTES" ? stride % 4 != 0 : stride != 2 && stride != 4))
            ctx.fail(where + "/byteStride", "byteStride not allowed for mode " + mode,
                     mode == "ATTRIBUTES" ? "a multiple of 4 up to 256" : "2 or 4", std::to_string(stride));
        if (count > int64_t(kMaxDecodedViewBytes) / stride)
            ctx.fail(where + "/count", "decoded bufferView too large", "count x byteStride <= 1 GiB",
                     std::to_string(count) + " x " + std::to_string(stride));
        // meshopt's codecs compress at most 64:1 (an attribute byte of 16 equal vertices costs 2
        // bits) and far less for indices: a stream claiming more is refused before the allocation.
        if (count * stride > 256 * length + 4096)
            ctx.fail(where + "/count", "decoded size implausible for the compressed length",
                     "count x byteStride <= 256 x byteLength + 4096",
                     std::to_string(count) + " x " + std::to_string(stride) + " from " + std::to_string(length) + " bytes");
        std::vector<unsigned char> out(size_t(count * stride));
        const unsigned char* src = data.data() + offset;
        int rc = -1;
        if (mode == "ATTRIBUTES") rc = meshopt_decodeVertexBuffer(out.data(), size_t(count), size_t(stride), src, size_t(length));
        else if (mode == "TRIANGLES") rc = count % 3 ? -1 : meshopt_decodeIndexBuffer(out.data(), size_t(count), size_t(stride), src, size_t(length));
        else if (mode == "INDICES") rc = meshopt_decodeIndexSequence(out.data(), size_t(count), size_t(stride), src, size_t(length));
        else ctx.fail(where + "/mode", "unknown mode", "ATTRIBUTES, TRIANGLES or INDICES", mode);
        if (rc != 0) ctx.fail(where, "meshopt data cannot be decoded", "a valid " + mode + " stream of " + std::to_string(count) + " elements");
        if (filter == "OCTAHEDRAL" || filter == "QUATERNION" || filter == "EXPONENTIAL") {
            if (mode != "ATTRIBUTES" || (filter == "EXPONENTIAL" ? stride % 4 != 0 : stride != 4 && stride != 8) ||
                (filter == "QUATERNION" && stride != 8))
                ctx.fail(where + "/filter", "filter " + filter + " not allowed with this mode and byteStride", "the extension's rules",
                         mode + ", byteStride " + std::to_string(stride));
            if (filter == "OCTAHEDRAL") meshopt_decodeFilterOct(out.data(), size_t(count), size_t(stride));
            else if (filter == "QUATERNION") meshopt_decodeFilterQuat(out.data(), size_t(count), size_t(stride));
            else meshopt_decodeFilterExp(out.data(), size_t(count), size_t(stride));
        } else if (filter != "NONE") {
            ctx.fail(where + "/filter", "unknown filter", "NONE, OCTAHEDRAL, QUATERNION or EXPONENTIAL", filter);
        }
        const int decoded = add_decoded_view(model, std::move(out));
        tinygltf::BufferView& view = model.bufferViews[vi];
        view.buffer = model.bufferViews[decoded].buffer;
        view.byteOffset = 0;
        view.byteLength = size_t(count * stride);
        model.bufferViews.pop_back();  // only its buffer is kept: the view itself now reads it
        view.extensions.erase(kMeshopt);
    }
}

}  // namespace

void decode_meshopt_compression(Context& ctx, tinygltf::Model& model) { decode_meshopt_views(ctx, model); }

void decode_draco_compression(Context& ctx, tinygltf::Model& model, const std::vector<bool>& skip_mesh) {
    for (size_t mi = 0; mi < model.meshes.size(); ++mi) {
        if (mi < skip_mesh.size() && skip_mesh[mi]) continue;
        for (size_t pi = 0; pi < model.meshes[mi].primitives.size(); ++pi) {
            tinygltf::Primitive& prim = model.meshes[mi].primitives[pi];
            if (prim.extensions.count(kDraco))
                decode_draco_primitive(ctx, model, prim, idx("meshes", mi) + "/primitives/" + std::to_string(pi));
        }
    }
}

}  // namespace orbitrace::gltf_detail
