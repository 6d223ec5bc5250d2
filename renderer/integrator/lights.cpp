#include "integrator/lights.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <memory>

namespace orbitrace {

// ---- Environment ------------------------------------------------------------------------------

namespace {

vec2 direction_to_uv(const vec3& d) {
    const float u = 0.5f + std::atan2(d.x, -d.z) / (2.0f * kPi);
    const float v = std::acos(std::clamp(d.y, -1.0f, 1.0f)) / kPi;
    return {u, v};
}

vec3 uv_to_direction(vec2 uv, float* sin_theta) {
    const float phi = (uv.x - 0.5f) * 2.0f * kPi, theta = uv.y * kPi;
    const float st = std::sin(theta);
    *sin_theta = st;
    return {st * std::sin(phi), std::cos(theta), -st * std::cos(phi)};
}

}  // namespace

Environment Environment::constant(vec3 radiance) {
    Environment e;
    e.m_constant = glm::max(radiance, vec3(0.0f));
    e.m_average = luminance(e.m_constant);
    e.m_black = max_component(e.m_constant) <= 0.0f;
    return e;
}

Environment Environment::equirect(int width, int height, int channels, const std::vector<float>& pixels) {
    Environment e;
    e.m_width = width;
    e.m_height = height;
    e.m_texels.resize(size_t(width) * height);
    std::vector<float> row_weight(height);
    e.m_columns.resize(height);
    double sum = 0.0, solid = 0.0;
    std::vector<float> w(width);
    for (int y = 0; y < height; ++y) {
        const float sin_theta = std::sin(kPi * (y + 0.5f) / float(height));
        double row = 0.0;
        for (int x = 0; x < width; ++x) {
            vec3 c(0.0f);
            for (int k = 0; k < std::min(channels, 3); ++k) c[k] = pixels[(size_t(y) * width + x) * channels + k];
            if (channels == 1) c = vec3(c.x);
            c = glm::max(c, vec3(0.0f));
            if (!all_finite(c)) c = vec3(0.0f);
            e.m_texels[size_t(y) * width + x] = c;
            w[x] = luminance(c) * sin_theta;
            row += w[x];
            sum += double(luminance(c)) * sin_theta;
            solid += sin_theta;
        }
        e.m_columns[y].build(w);
        row_weight[y] = float(row);
    }
    e.m_rows.build(row_weight);
    e.m_average = solid > 0.0 ? float(sum / solid) : 0.0f;
    e.m_black = e.m_average <= 0.0f;
    return e;
}


Environment Environment::studio(int width, int height) {
    std::vector<float> pixels(size_t(width) * height * 3);
    // Rows in parallel (each texel is its own formula: the same map for any thread count); built
    // for every --env studio render, it was a tenth of an 8 x 8 render's start-up.
    tbb::parallel_for(0, height, [&](int y) {
        for (int x = 0; x < width; ++x) {
            float sin_theta = 0.0f;
            const vec3 d = uv_to_direction({(x + 0.5f) / float(width), (y + 0.5f) / float(height)}, &sin_theta);
            const vec3 c = studio_radiance(d);
            for (int k = 0; k < 3; ++k) pixels[(size_t(y) * width + x) * 3 + k] = c[k];
        }
    });
    return equirect(width, height, 3, pixels);
}

vec3 Environment::studio_radiance(const vec3& d) {
    static const vec3 key = glm::normalize(vec3(-0.35f, 1.0f, 0.45f));
    const float y = d.y;
    const float key_l = 6.0f * std::exp((glm::dot(d, key) - 1.0f) / 0.08f);
    const float sky = y >= 0.0f ? 0.5f * (0.35f + 0.65f * y) : 0.0f;
    const float fade = std::clamp(-y / float(std::sin(radians(2.0))), 0.0f, 1.0f);  // 0 at the horizon, 1 two degrees below
    const float ground = y < 0.0f ? 0.18f * fade + 0.175f * (1.0f - fade) : 0.0f;
    return vec3(key_l + sky + ground);
}

Environment Environment::rotated(float radians_y) const& { return Environment(*this).rotated(radians_y); }

Environment Environment::rotated(float radians_y) && {
    const float c = std::cos(radians_y), s = std::sin(radians_y);
    const float cos0 = m_cos, sin0 = m_sin;
    m_cos = cos0 * c - sin0 * s;  // angles add
    m_sin = sin0 * c + cos0 * s;
    return std::move(*this);
}

Environment Environment::scaled(float strength) const& { return Environment(*this).scaled(strength); }

Environment Environment::scaled(float strength) && {
    m_constant *= strength;
    for (vec3& t : m_texels) t *= strength;
    m_average *= strength;
    m_black = m_black || strength <= 0.0f;
    return std::move(*this);
}

vec3 Environment::eval(const vec3& world_dir) const {
    if (m_texels.empty()) return m_constant;
    const vec3 dir = to_map(world_dir);
    const vec2 uv = direction_to_uv(dir);
    const int x = std::clamp(int(uv.x * m_width), 0, m_width - 1);
    const int y = std::clamp(int(uv.y * m_height), 0, m_height - 1);
    return m_texels[size_t(y) * m_width + x];
}

vec3 Environment::sample(vec2 u, vec3& dir, float& pdf_out) const {
    if (m_texels.empty()) {
        dir = sample_uniform_sphere(u);
        pdf_out = 1.0f / (4.0f * kPi);
        return m_constant;
    }
    float uy = 0.0f, ux = 0.0f;
    const size_t y = m_rows.sample(u.y, &uy);
    const size_t x = m_columns[y].sample(u.x, &ux);
    const vec2 uv((float(x) + ux) / float(m_width), (float(y) + uy) / float(m_height));
    float sin_theta = 0.0f;
    dir = from_map(uv_to_direction(uv, &sin_theta));
    if (sin_theta <= 0.0f) { pdf_out = 0.0f; return vec3(0.0f); }
    // Density in (u,v) is p_row * p_col * W * H; d(omega) = 2 pi^2 sin(theta) du dv.
    const float pdf_uv = m_rows.probability(y) * m_columns[y].probability(x) * float(m_width) * float(m_height);
    pdf_out = pdf_uv / (2.0f * kPi * kPi * sin_theta);
    return m_texels[y * m_width + x];
}

float Environment::pdf(const vec3& world_dir) const {
    if (m_texels.empty()) return 1.0f / (4.0f * kPi);
    const vec3 dir = to_map(world_dir);
    const vec2 uv = direction_to_uv(dir);
    const int x = std::clamp(int(uv.x * m_width), 0, m_width - 1);
    const int y = std::clamp(int(uv.y * m_height), 0, m_height - 1);
    // sin(theta) straight from the direction: sin(acos(d.y)) loses precision near the poles.
    const float sin_theta = std::sqrt(std::max(0.0f, dir.x * dir.x + dir.z * dir.z));
    if (sin_theta <= 0.0f) return 0.0f;
    const float pdf_uv = m_rows.probability(y) * m_columns[y].probability(x) * float(m_width) * float(m_height);
    return pdf_uv / (2.0f * kPi * kPi * sin_theta);
}

// ---- LightSampler -----------------------------------------------------------------------------

namespace {

// Texel indices of one axis that lookups at coordinates in [lo, hi] (in texels, centres at +0.5)
// can read, bilinear or nearest, after the wrap mode: [floor(lo), floor(hi) + 1] wrapped.
std::vector<int> texels_read(float lo, float hi, int n, WrapMode mode) {
    const float limit = 16777216.0f;  // as Texture::sample clamps
    const int i0 = int(std::floor(std::fmin(std::fmax(lo, -limit), limit)));  // NaN -> -limit
    const int i1 = int(std::floor(std::fmin(std::fmax(hi, -limit), limit))) + 1;
    std::vector<int> out;
    if (int64_t(i1) - i0 + 1 >= 2 * int64_t(n)) {  // every texel, whatever the wrap mode
        for (int i = 0; i < n; ++i) out.push_back(i);
        return out;
    }
    for (int i = i0; i <= i1; ++i) out.push_back(wrap_texel(i, n, mode));
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

// Mean |RGB| of an emissive texture over the texels a lookup inside a UV triangle can read
// (the triangle's bounding box, one texel wider for the bilinear filter): zero exactly when the
// emission is zero all over the triangle, so a triangle over black texels is never chosen, and
// positive whenever it emits anywhere (selection stays unbiased). Footprints of more than
// kDirect texels are summed over 16 x 16 tiles instead (the tiles they touch, whole: still zero
// exactly when all those texels are black), so that triangles spanning a whole texture cost
// a few thousand additions, not millions.
class EmissionFootprint {
public:
    explicit EmissionFootprint(const Texture& t) : m_t(t) {}

    vec3 mean(vec2 a, vec2 b, vec2 c) {
        const float w = float(m_t.width), h = float(m_t.height);
        const std::vector<int> xs = texels_read(std::min({a.x, b.x, c.x}) * w - 0.5f, std::max({a.x, b.x, c.x}) * w - 0.5f,
                                                m_t.width, m_t.wrap_s);
        const std::vector<int> ys = texels_read(std::min({a.y, b.y, c.y}) * h - 0.5f, std::max({a.y, b.y, c.y}) * h - 0.5f,
                                                m_t.height, m_t.wrap_t);
        dvec3 sum(0.0);
        double count = 0.0;
        if (xs.size() * ys.size() <= kDirect) {
            for (int y : ys)
                for (int x : xs) sum += dvec3(glm::abs(vec3(m_t.texel(x, y))));
            count = double(xs.size() * ys.size());
        } else {
            build_tiles();
            std::vector<int> tx, ty;
            for (int x : xs) if (tx.empty() || tx.back() != x / kTile) tx.push_back(x / kTile);
            for (int y : ys) if (ty.empty() || ty.back() != y / kTile) ty.push_back(y / kTile);
            for (int y : ty)
                for (int x : tx) {
                    const size_t k = size_t(y) * size_t(m_tiles_x) + size_t(x);
                    sum += m_tile_sum[k];
                    count += m_tile_count[k];
                }
        }
        return count > 0.0 ? vec3(sum / count) : vec3(0.0f);
    }

    // Whether every texel a lookup inside the UV triangle can read is one value (then in
    // `value`): the bounding box of mean()'s texels one texel wider still on each side, for the
    // rounding of a transformed, interpolated UV; footprints of more than kDirect texels are
    // not looked at (false).
    bool uniform(vec2 a, vec2 b, vec2 c, vec4& value) const {
        const float w = float(m_t.width), h = float(m_t.height);
        const std::vector<int> xs = texels_read(std::min({a.x, b.x, c.x}) * w - 1.5f, std::max({a.x, b.x, c.x}) * w + 0.5f,
                                                m_t.width, m_t.wrap_s);
        const std::vector<int> ys = texels_read(std::min({a.y, b.y, c.y}) * h - 1.5f, std::max({a.y, b.y, c.y}) * h + 0.5f,
                                                m_t.height, m_t.wrap_t);
        if (xs.empty() || ys.empty() || xs.size() * ys.size() > kDirect) return false;
        value = m_t.texel(xs[0], ys[0]);
        for (int y : ys)
            for (int x : xs)
                if (m_t.texel(x, y) != value) return false;
        return true;
    }

private:
    static constexpr size_t kDirect = 4096;
    static constexpr int kTile = 16;

    void build_tiles() {
        if (!m_tile_sum.empty()) return;
        m_tiles_x = (m_t.width + kTile - 1) / kTile;
        const int tiles_y = (m_t.height + kTile - 1) / kTile;
        m_tile_sum.assign(size_t(m_tiles_x) * size_t(tiles_y), dvec3(0.0));
        m_tile_count.assign(m_tile_sum.size(), 0.0);
        for (int y = 0; y < m_t.height; ++y)
            for (int x = 0; x < m_t.width; ++x) {
                const size_t k = size_t(y / kTile) * size_t(m_tiles_x) + size_t(x / kTile);
                m_tile_sum[k] += dvec3(glm::abs(vec3(m_t.texel(x, y))));
                m_tile_count[k] += 1.0;
            }
    }

    const Texture& m_t;
    int m_tiles_x = 0;
    std::vector<dvec3> m_tile_sum;
    std::vector<double> m_tile_count;
};

}  // namespace


LightSampler::LightSampler(const Scene& scene, const Environment* environment)
    : m_scene(scene),
      // A constant environment is left to BSDF sampling alone: its radiance is the same in every
      // direction, so the BSDF's own density is already the best importance function, and light
      // sampling would only add variance (the limit of MIS compensation, Karlik et al. 2019).
      m_env(environment && !environment->is_black() && !environment->is_constant() ? environment : nullptr) {
    std::vector<float> power;
    std::vector<LightBounds> bounds;  // the tree's, per triangle and punctual light
    // Emitted power of each triangle integrated over its emissive texture (issue 23): the
    // texture's mean over the triangle's footprint, not over the whole image, so that of a mesh
    // whose emissive texture is mostly black only the triangles over lit texels get samples.
    std::vector<std::unique_ptr<EmissionFootprint>> footprint(scene.textures.size());
    for (uint32_t i = 0; i < scene.instances.size(); ++i) {
        const Instance& inst = scene.instances[i];
        const Mesh& mesh = scene.meshes[inst.mesh];
        for (uint32_t t = 0; t < mesh.triangle_count(); ++t) {
            const Material& m = scene.materials[scene.material_of(i, t)];
            if (!m.is_emissive()) continue;
            vec3 scale(1.0f);
            EmissionFootprint* footprint_of = nullptr;  // the emissive texture's, and the triangle's UVs in it
            vec2 footprint_uv[3];
            const uint32_t i0 = mesh.indices[3 * t], i1 = mesh.indices[3 * t + 1], i2 = mesh.indices[3 * t + 2];
            if (m.emissive_texture.valid() && !scene.textures[m.emissive_texture.texture].empty()) {
                const TextureRef& ref = m.emissive_texture;
                auto& f = footprint[size_t(ref.texture)];
                if (!f) f = std::make_unique<EmissionFootprint>(scene.textures[ref.texture]);
                const std::vector<vec2>& uvs = ref.texcoord == 0 ? mesh.uv0 : mesh.uv1;
                auto uv = [&](uint32_t v) { return ref.apply(uvs.empty() ? vec2(0.0f) : uvs[v]); };
                footprint_of = f.get();
                footprint_uv[0] = uv(i0), footprint_uv[1] = uv(i1), footprint_uv[2] = uv(i2);
                scale = f->mean(footprint_uv[0], footprint_uv[1], footprint_uv[2]);
            }
            // Unlit with COLOR_0: the vertex colour multiplies the emission; its mean over the
            // triangle is the mean of the three vertices' (interpolation is linear).
            if (m.unlit && m.vertex_color && !mesh.colors.empty())
                scale *= (glm::abs(vec3(mesh.colors[i0])) + glm::abs(vec3(mesh.colors[i1])) + glm::abs(vec3(mesh.colors[i2]))) / 3.0f;
            auto world = [&](uint32_t k) {
                const vec3 p = mesh.positions[mesh.indices[3 * t + k]];
                return inst.identity ? p : vec3(inst.world_from_object * vec4(p, 1.0f));
            };
            EmissiveTriangle tri{i, t, world(0), world(1) - world(0), world(2) - world(0), vec3(0.0f), 0.0f, m.double_sided,
                                 m.emissive_texture.valid() || (m.unlit && m.vertex_color) ? &m : nullptr, m.emissive};
            if (m.emissive_texture.valid() && !(m.unlit && m.vertex_color)) {
                tri.only_uv = true;
                const std::vector<vec2>& uvs = m.emissive_texture.texcoord == 0 ? mesh.uv0 : mesh.uv1;
                if (!uvs.empty()) tri.uv[0] = uvs[i0], tri.uv[1] = uvs[i1], tri.uv[2] = uvs[i2];
            }
            const vec3 c = glm::cross(tri.e1, tri.e2);
            tri.area = 0.5f * glm::length(c);
            if (!(tri.area > 0.0f)) continue;  // a zero-area emitter emits nothing
            tri.n = glm::normalize(inst.mirrored ? -c : c);
            const float p = luminance(glm::abs(m.emissive) * scale) * tri.area * kPi * (m.double_sided ? 2.0f : 1.0f);
            if (!(p > 0.0f)) continue;
            if (tri.only_uv && footprint_of)
                tri.uniform = footprint_of->uniform(footprint_uv[0], footprint_uv[1], footprint_uv[2], tri.texel);
            m_triangle_of[key(i, t)] = uint32_t(m_triangles.size());
            m_triangles.push_back(tri);
            power.push_back(p);
            LightBounds b;
            b.lo = glm::min(tri.p0, glm::min(tri.p0 + tri.e1, tri.p0 + tri.e2));
            b.hi = glm::max(tri.p0, glm::max(tri.p0 + tri.e1, tri.p0 + tri.e2));
            b.axis = tri.n;
            b.cos_o = 1.0f;  // one normal
            b.cos_e = 0.0f;  // Lambertian: the whole hemisphere
            b.phi = luminance(glm::abs(m.emissive) * scale) * tri.area;
            b.two_sided = m.double_sided;
            bounds.push_back(b);
        }
    }
    const float r = scene.bounds.empty() ? 1.0f : std::max(scene.bounds.radius(), 1e-3f);
    for (const PunctualLight& l : scene.lights) {
        const float lum = luminance(l.intensity);
        LightBounds b;  // a point: lo = hi
        b.lo = b.hi = l.position;
        b.phi = lum;  // intensity: phi cos / d^2 is the irradiance facing the light
        switch (l.type) {
            case PunctualLight::Type::point:
                power.push_back(4.0f * kPi * lum);
                b.cos_o = -1.0f;  // every direction
                break;
            case PunctualLight::Type::spot:
                power.push_back(2.0f * kPi * (1.0f - 0.5f * (l.cos_inner + l.cos_outer)) * lum);
                // Full intensity inside the inner cone, falling to zero at the outer one.
                b.axis = l.direction;
                b.cos_o = l.cos_inner;
                b.cos_e = std::cos(std::max(0.0f, std::acos(std::clamp(l.cos_outer, -1.0f, 1.0f)) -
                                                      std::acos(std::clamp(l.cos_inner, -1.0f, 1.0f))));
                break;
            case PunctualLight::Type::directional:
                power.push_back(kPi * r * r * lum);
                b.phi = 0.0f;  // not in the tree: with the environment
                m_infinite.push_back(uint32_t(power.size() - 1));
                break;
        }
        bounds.push_back(b);
    }
    if (m_env) {
        m_env_index = power.size();
        m_infinite.push_back(uint32_t(power.size()));
        power.push_back(4.0f * kPi * kPi * r * r * m_env->average_luminance());
    }
    if (!power.empty()) m_select.build(power);
    for (size_t i = 0; i < m_triangles.size(); ++i) m_triangles[i].pdf_scale = m_select.probability(i) / m_triangles[i].area;

    // LightSelection::tree: the infinite lights keep their power shares, the tree gets the rest.
    m_tree.build(bounds);
    double total = 0.0, infinite = 0.0;
    for (float p : power) total += std::max(0.0, double(p));
    for (uint32_t i : m_infinite) infinite += std::max(0.0, double(power[i]));
    // One share per infinite light even when nothing has power (all zero then: never chosen).
    m_tree_probability = total > 0.0 && !m_tree.empty() ? float((total - infinite) / total) : 0.0f;
    double run = 0.0;
    for (uint32_t i : m_infinite) {
        const double w = std::max(0.0, double(power[i]));
        run += w;
        m_infinite_probability.push_back(total > 0.0 ? float(w / total) : 0.0f);
        m_infinite_cdf.push_back(infinite > 0.0 ? float(run / infinite) : 1.0f);
    }
    if (!m_infinite_cdf.empty()) m_infinite_cdf.back() = 1.0f;
}

bool LightSampler::sample(LightSelection selection, const vec3& p, const vec3& n, float u_select, vec2 u, LightSample& out) const {
    if (m_select.empty()) return false;
    size_t i = 0;
    float p_select = 0.0f;
    if (selection == LightSelection::power) {
        i = m_select.sample(u_select);
        p_select = m_select.probability(i);
    } else if (u_select < m_tree_probability) {
        uint32_t emitter = 0;
        float p_tree = 0.0f;
        if (!m_tree.sample(p, n, std::min(u_select / m_tree_probability, 0x1.fffffep-1f), emitter, p_tree)) return false;
        i = emitter;
        p_select = m_tree_probability * p_tree;
    } else {
        if (m_infinite.empty()) return false;
        const float v = (u_select - m_tree_probability) / (1.0f - m_tree_probability);
        size_t k = 0;
        while (k + 1 < m_infinite.size() && !(v < m_infinite_cdf[k])) ++k;
        i = m_infinite[k];
        p_select = m_infinite_probability[k];
        if (!(p_select > 0.0f)) return false;
    }
    if (i < m_triangles.size()) {
        const EmissiveTriangle& tri = m_triangles[i];
        const vec2 b = sample_triangle(u);
        const vec3 q = tri.p0 + b.x * tri.e1 + b.y * tri.e2;
        const vec3 d = q - p;
        const float dist2 = glm::dot(d, d);
        if (!(dist2 > 0.0f)) return false;
        const float dist = std::sqrt(dist2);
        out.wi = d / dist;
        const float cos_l = -glm::dot(tri.n, out.wi);
        if (cos_l <= 0.0f && !tri.double_sided) return false;
        if (std::abs(cos_l) < 1e-7f) return false;
        out.distance = dist;
        // The power sampler's precomputed probability / area keeps its images those of before.
        const float pdf_scale = selection == LightSelection::power ? tri.pdf_scale : p_select / tri.area;
        out.pdf = pdf_scale * dist2 / std::abs(cos_l);
        if (tri.only_uv) {
            // The point's UV interpolated as make_surface_point does (the same expression, so the
            // same bits), and eval_emission's lookup of it.
            const TextureRef& ref = tri.textured->emissive_texture;
            const float b0 = 1.0f - b.x - b.y;
            const vec2 uv = b0 * tri.uv[0] + b.x * tri.uv[1] + b.y * tri.uv[2];
            if (tri.uniform) {
                // eval_emission's arithmetic with the lookup's texels known (Texture::sample_uniform).
                out.radiance = tri.textured->emissive;
                out.radiance *= vec3(m_scene.textures[ref.texture].sample_uniform(ref.apply(uv), tri.texel));
            } else {
                SurfaceHit s;
                s.uv[ref.texcoord] = uv;
                out.radiance = eval_emission(m_scene, *tri.textured, s);
            }
        } else if (tri.textured) {  // an unlit vertex-coloured emitter: the point's colour too
            const SurfaceHit s = make_surface_point(m_scene, tri.instance, tri.prim, b.x, b.y);
            out.radiance = eval_emission(m_scene, *tri.textured, s);
        } else {
            out.radiance = tri.emission;
        }
        out.delta = false;
        return out.pdf > 0.0f && std::isfinite(out.pdf);
    }
    if (i == m_env_index) {
        float pdf = 0.0f;
        out.radiance = m_env->sample(u, out.wi, pdf);
        out.distance = std::numeric_limits<float>::infinity();
        out.pdf = p_select * pdf;
        out.delta = false;
        return out.pdf > 0.0f;
    }
    const PunctualLight& l = m_scene.lights[i - m_triangles.size()];
    out.delta = true;
    out.pdf = p_select;
    if (l.type == PunctualLight::Type::directional) {
        out.wi = -l.direction;
        out.distance = std::numeric_limits<float>::infinity();
        out.radiance = l.intensity;  // irradiance on a surface facing the light
        return true;
    }
    const vec3 d = l.position - p;
    const float dist2 = glm::dot(d, d);
    if (!(dist2 > 0.0f)) return false;
    const float dist = std::sqrt(dist2);
    out.wi = d / dist;
    out.distance = dist;
    float falloff = 1.0f / dist2;
    if (l.range > 0.0f) {
        // KHR_lights_punctual's recommended window, so the light reaches exactly zero at `range`.
        const float r4 = (dist / l.range) * (dist / l.range) * (dist / l.range) * (dist / l.range);
        falloff *= std::clamp(1.0f - r4, 0.0f, 1.0f);
    }
    if (l.type == PunctualLight::Type::spot) {
        const float cd = glm::dot(-out.wi, l.direction);
        const float t = std::clamp((cd - l.cos_outer) / (l.cos_inner - l.cos_outer), 0.0f, 1.0f);
        falloff *= t * t;
    }
    out.radiance = l.intensity * falloff;
    return falloff > 0.0f;
}

float LightSampler::pdf_emissive(LightSelection selection, const Hit& hit, const vec3& from, const vec3& from_n,
                                 const SurfaceHit& s) const {
    const auto it = m_triangle_of.find(key(hit.instance, hit.prim));
    if (it == m_triangle_of.end()) return 0.0f;
    const EmissiveTriangle& tri = m_triangles[it->second];
    const vec3 d = s.p - from;
    const float dist2 = glm::dot(d, d);
    const float cos_l = std::abs(glm::dot(tri.n, d)) / std::sqrt(dist2);
    if (cos_l <= 0.0f) return 0.0f;
    if (selection == LightSelection::power) return tri.pdf_scale * dist2 / cos_l;
    const float p_select = m_tree_probability * m_tree.probability(from, from_n, it->second);
    return p_select / tri.area * dist2 / cos_l;
}

float LightSampler::pdf_environment(LightSelection selection, const vec3& dir) const {
    if (!m_env) return 0.0f;
    const float p_select = selection == LightSelection::power ? m_select.probability(m_env_index) : m_infinite_probability.back();  // the environment is the last infinite light
    return p_select * m_env->pdf(dir);
}

}  // namespace orbitrace
