// glTF accessors and bufferViews, read with every index and byte range checked (the sums and
// products of numbers from the file written so that they cannot wrap around), plus the small
// helpers every stage of the loader uses for its messages.
#include "scene/gltf_internal.h"

#include "core/numbers.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace orbitrace::gltf_detail {

std::string idx(const char* kind, size_t i) {
    std::string s = "/";  // built piecewise: GCC 12 warns falsely (-Wrestrict) on "/" + string
    s += kind;
    s += '/';
    s += std::to_string(i);
    return s;
}

int number_as_int(const tinygltf::Value& v) {
    if (!v.IsNumber()) return -1;
    const double d = v.GetNumberAsDouble();
    return d >= -2147483648.0 && d <= 2147483647.0 && d == std::floor(d) ? int(d) : -1;
}

bool fits_float(double x) { return std::abs(x) <= double(FLT_MAX); }

std::string number_text(double x) { return format_number(x, 6); }

std::string describe_value(const tinygltf::Value& v) {
    return v.IsNumber() ? std::to_string(v.GetNumberAsDouble()) : std::string("a non-number");
}

int component_count(int type) {
    switch (type) {
        case TINYGLTF_TYPE_SCALAR: return 1;
        case TINYGLTF_TYPE_VEC2: return 2;
        case TINYGLTF_TYPE_VEC3: return 3;
        case TINYGLTF_TYPE_VEC4: return 4;
        case TINYGLTF_TYPE_MAT2: return 4;
        case TINYGLTF_TYPE_MAT3: return 9;
        case TINYGLTF_TYPE_MAT4: return 16;
        default: return 0;
    }
}

int component_size(int component_type) {
    switch (component_type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
        default: return 0;
    }
}

namespace {

// One component as a double; normalized integers map to [0,1] / [-1,1] as the glTF spec says.
double read_component(const unsigned char* p, int component_type, bool normalized) {
    switch (component_type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            int8_t v; std::memcpy(&v, p, 1);
            return normalized ? std::max(v / 127.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
            uint8_t v; std::memcpy(&v, p, 1);
            return normalized ? v / 255.0 : v;
        }
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            int16_t v; std::memcpy(&v, p, 2);
            return normalized ? std::max(v / 32767.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t v; std::memcpy(&v, p, 2);
            return normalized ? v / 65535.0 : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            uint32_t v; std::memcpy(&v, p, 4);
            return v;
        }
        case TINYGLTF_COMPONENT_TYPE_FLOAT:
        default: {
            float v; std::memcpy(&v, p, 4);
            return v;
        }
    }
}

}  // namespace

// The bytes of a bufferView, checked to lie within its buffer. Every sum and product in these
// checks is of numbers from the file, so each is written so that it cannot wrap around:
// `a + b > size` becomes `a > size || b > size - a`.
std::span<const uint8_t> view_bytes(const Context& ctx, int view_index, const std::string& where) {
    const auto& m = ctx.model;
    if (view_index < 0 || size_t(view_index) >= m.bufferViews.size())
        ctx.fail(where, "bufferView index out of range", "0.." + std::to_string(int(m.bufferViews.size()) - 1),
                 std::to_string(view_index));
    const tinygltf::BufferView& view = m.bufferViews[view_index];
    const std::string vpath = idx("bufferViews", view_index);
    if (view.buffer < 0 || size_t(view.buffer) >= m.buffers.size())
        ctx.fail(vpath + "/buffer", "buffer index out of range",
                 "0.." + std::to_string(int(m.buffers.size()) - 1), std::to_string(view.buffer));
    const std::vector<unsigned char>& data = m.buffers[view.buffer].data;
    if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset)
        ctx.fail(vpath, "bufferView extends past its buffer",
                 "byteOffset + byteLength <= " + std::to_string(data.size()),
                 "byteOffset " + std::to_string(view.byteOffset) + ", byteLength " + std::to_string(view.byteLength));
    return {data.data() + view.byteOffset, view.byteLength};
}

namespace {

// Locates `count` elements of `elem_size` bytes in a bufferView, checking every byte range; the
// last element's end, `offset + stride * (count - 1) + elem_size`, is checked by a division.
const unsigned char* view_data(const Context& ctx, int view_index, size_t byte_offset, size_t count,
                               size_t elem_size, size_t* stride_out, const std::string& where) {
    const std::span<const uint8_t> bytes = view_bytes(ctx, view_index, where);
    const tinygltf::BufferView& view = ctx.model.bufferViews[view_index];
    const std::string vpath = idx("bufferViews", view_index);
    const size_t stride = view.byteStride ? view.byteStride : elem_size;
    if (stride < elem_size)
        ctx.fail(vpath + "/byteStride", "byteStride smaller than the element",
                 ">= " + std::to_string(elem_size), std::to_string(stride));
    if (count > 0) {
        const size_t avail = byte_offset > view.byteLength ? 0 : view.byteLength - byte_offset;
        if (byte_offset > view.byteLength || elem_size > avail || count - 1 > (avail - elem_size) / stride)
            ctx.fail(where, "accessor reads past the end of its bufferView",
                     std::to_string(count) + " elements of " + std::to_string(elem_size) + " bytes, " +
                         std::to_string(stride) + " apart, from byteOffset " + std::to_string(byte_offset) +
                         " within bufferView " + std::to_string(view_index),
                     "bufferView byteLength " + std::to_string(view.byteLength));
    } else if (byte_offset > view.byteLength) {
        ctx.fail(where + "/byteOffset", "byteOffset past the end of its bufferView",
                 "<= " + std::to_string(view.byteLength), std::to_string(byte_offset));
    }
    *stride_out = stride;
    return bytes.data() + byte_offset;
}

// An accessor without a bufferView is all zeros (plus its sparse values): a few bytes of JSON can
// ask for any count, so its decoded size is capped. Accessors on a bufferView are capped by the
// bytes behind them.
constexpr size_t kMaxZeroAccessorBytes = size_t(256) << 20;

const char* acc_type_name(int type) {
    switch (type) {
        case TINYGLTF_TYPE_SCALAR: return "SCALAR";
        case TINYGLTF_TYPE_VEC2: return "VEC2";
        case TINYGLTF_TYPE_VEC3: return "VEC3";
        case TINYGLTF_TYPE_VEC4: return "VEC4";
        case TINYGLTF_TYPE_MAT2: return "MAT2";
        case TINYGLTF_TYPE_MAT3: return "MAT3";
        default: return "MAT4";
    }
}

}  // namespace

// Reads an accessor as doubles, `components` per element (sparse accessors applied).
std::vector<double> read_accessor(const Context& ctx, int accessor_index, int expected_components,
                                  const std::string& where) {
    const auto& m = ctx.model;
    if (accessor_index < 0 || size_t(accessor_index) >= m.accessors.size())
        ctx.fail(where, "accessor index out of range", "0.." + std::to_string(int(m.accessors.size()) - 1),
                 std::to_string(accessor_index));
    const tinygltf::Accessor& acc = m.accessors[accessor_index];
    const std::string apath = idx("accessors", accessor_index);
    const int nc = component_count(acc.type);
    const int cs = component_size(acc.componentType);
    if (nc == 0 || cs == 0) ctx.fail(apath, "unknown accessor type or componentType");
    if (expected_components && nc != expected_components)
        ctx.fail(apath + "/type", "wrong accessor type for " + where,
                 std::to_string(expected_components) + " components", std::to_string(nc));
    // Bounds first, allocation second: a forged count must not become a huge allocation.
    size_t stride = 0;
    const unsigned char* base = nullptr;
    if (acc.bufferView >= 0)
        base = view_data(ctx, acc.bufferView, acc.byteOffset, acc.count, size_t(nc) * cs, &stride, apath);
    else if (acc.count > kMaxZeroAccessorBytes / sizeof(double) / size_t(nc))
        ctx.fail(apath + "/count", "accessor without a bufferView is too large",
                 "at most " + std::to_string(kMaxZeroAccessorBytes / sizeof(double) / size_t(nc)) + " elements of type " +
                     acc_type_name(acc.type) + " (256 MiB decoded)",
                 std::to_string(acc.count));
    std::vector<double> out(acc.count * size_t(nc), 0.0);
    if (base) {
        for (size_t i = 0; i < acc.count; ++i)
            for (int c = 0; c < nc; ++c)
                out[i * nc + c] = read_component(base + i * stride + size_t(c) * cs, acc.componentType,
                                                 acc.normalized);
    }
    if (acc.sparse.isSparse) {
        const auto& sp = acc.sparse;
        size_t istride = 0, vstride = 0;
        const int ics = component_size(sp.indices.componentType);
        if (sp.indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
            sp.indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            sp.indices.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            ctx.fail(apath + "/sparse/indices/componentType", "sparse indices must be unsigned integers",
                     "5121, 5123 or 5125", std::to_string(sp.indices.componentType));
        if (sp.count < 0) ctx.fail(apath + "/sparse/count", "negative count", "a count >= 0", std::to_string(sp.count));
        const unsigned char* ib = view_data(ctx, sp.indices.bufferView, sp.indices.byteOffset,
                                            sp.count, ics, &istride, apath + "/sparse/indices");
        const unsigned char* vb = view_data(ctx, sp.values.bufferView, sp.values.byteOffset, sp.count,
                                            size_t(nc) * cs, &vstride, apath + "/sparse/values");
        for (int s = 0; s < sp.count; ++s) {
            const size_t target = size_t(read_component(ib + s * istride, sp.indices.componentType, false));
            if (target >= acc.count)
                ctx.fail(apath + "/sparse/indices", "sparse index out of range",
                         "< " + std::to_string(acc.count), std::to_string(target));
            for (int c = 0; c < nc; ++c)
                out[target * nc + c] = read_component(vb + s * vstride + size_t(c) * cs, acc.componentType,
                                                      acc.normalized);
        }
    }
    for (double v : out)
        if (!std::isfinite(v)) ctx.fail(apath, "non-finite value in accessor", "finite numbers", "NaN or Inf");
    return out;
}

}  // namespace orbitrace::gltf_detail
