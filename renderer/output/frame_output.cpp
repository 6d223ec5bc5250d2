#include "output/frame_output.h"

#include "camera/camera.h"
#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace orbitrace {

mat4 exr_world_to_camera(const CameraPose& pose) {
    dmat4 flip(1.0);
    flip[2][2] = -1.0;
    return mat4(flip * camera_from_world(pose));
}

mat4 exr_world_to_ndc(const CameraPose& pose, const PinholeProjection& projection) {
    // From OpenEXR camera space (z forward): ndc_x = 1/2 + x / (2 z tan * aspect),
    // ndc_y = 1/2 - y / (2 z tan); w = z, and z' = 1 so that z/w = 1/depth.
    const double t = std::tan(0.5 * projection.yfov_rad);
    const double a = projection.aspect();
    dmat4 ndc(0.0);  // glm: ndc[column][row]
    if (projection.orthographic()) {  // ndc_x = 1/2 + x / (2 xmag), ndc_y = 1/2 - y / (2 ymag), w = 1
        const double ym = projection.ortho_ymag;
        ndc[0][0] = 1.0 / (2.0 * ym * a);
        ndc[1][1] = -1.0 / (2.0 * ym);
        ndc[3][0] = 0.5;
        ndc[3][1] = 0.5;
        ndc[2][2] = 1.0;  // z' = z (depth along the view direction)
        ndc[3][3] = 1.0;
        return mat4(ndc * dmat4(exr_world_to_camera(pose)));
    }
    ndc[0][0] = 1.0 / (2.0 * t * a);
    ndc[1][1] = -1.0 / (2.0 * t);
    ndc[2][0] = 0.5;
    ndc[2][1] = 0.5;
    ndc[2][3] = 1.0;  // w = z
    ndc[3][2] = 1.0;  // z' = 1
    return mat4(ndc * dmat4(exr_world_to_camera(pose)));
}

const std::vector<std::string>& known_aovs() {
    static const std::vector<std::string> names = {"albedo", "normal", "depth", "position", "halves"};
    return names;
}

namespace {

ExrLayer vec3_layer(const std::string& name, const std::vector<vec3>& v, const char* a, const char* b, const char* c) {
    ExrLayer l{name, {a, b, c}, {}};
    l.pixels.reserve(v.size() * 3);
    for (const vec3& p : v) l.pixels.insert(l.pixels.end(), {p.x, p.y, p.z});
    return l;
}

}  // namespace

ExrRational exr_rational(double fps) {
    // Exact where the rate is a whole number or an NTSC-style n/1001; else to 1/1000.
    for (const unsigned den : {1u, 1001u, 1000u}) {
        const double num = fps * den;
        if (std::abs(num - std::round(num)) < 1e-6 * den && num < 2e9) return {int(std::lround(num)), den};
    }
    return {int(std::lround(fps * 1000.0)), 1000u};
}

std::string utc_capture_date() {
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    gmtime_r(&now, &utc);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y:%m:%d %H:%M:%S", &utc);  // OpenEXR's capDate format
    return buf;
}

ExrImage make_frame_exr(const RenderOutput& out, const FrameInfo& info, const std::vector<std::string>& aovs) {
    ExrImage img;
    img.width = out.width;
    img.height = out.height;
    ExrLayer main{"", {"R", "G", "B", "A"}, {}};
    main.pixels.reserve(out.rgba.size() * 4);
    for (const vec4& p : out.rgba) main.pixels.insert(main.pixels.end(), {p.r, p.g, p.b, p.a});
    img.layers.push_back(std::move(main));
    if (!out.noisy.empty()) img.layers.push_back(vec3_layer("noisy", out.noisy, "R", "G", "B"));
    if (!out.spp.empty()) {  // adaptive sampling: the samples each pixel took
        img.layers.push_back({"spp", {"Y"}, out.spp});
        img.layers.back().always_float = true;  // counts beyond 2048 are not exact in half
    }
    for (const std::string& a : aovs) {
        if (a == "albedo") img.layers.push_back(vec3_layer("albedo", out.albedo, "R", "G", "B"));
        else if (a == "normal") img.layers.push_back(vec3_layer("normal", out.normal, "X", "Y", "Z"));
        else if (a == "position") img.layers.push_back(vec3_layer("position", out.position, "X", "Y", "Z"));
        else if (a == "depth") img.layers.push_back({"depth", {"Z"}, out.depth});
        else if (a == "halves") {  // the two half-buffers, for `orbitrace denoise` later
            img.layers.push_back(vec3_layer("half0", out.half[0], "R", "G", "B"));
            img.layers.push_back(vec3_layer("half1", out.half[1], "R", "G", "B"));
            img.layers.push_back(vec3_layer("emitted", out.emitted, "R", "G", "B"));
            // The denoiser's albedo and normal where they differ from the AOVs' (RenderOutput::feature_albedo).
            if (!out.feature_albedo.empty()) {
                img.layers.push_back(vec3_layer("featureAlbedo", out.feature_albedo, "R", "G", "B"));
                img.layers.push_back(vec3_layer("featureNormal", out.feature_normal, "X", "Y", "Z"));
                img.layers.back().always_float = true;
            }
            // The surface split of pixels straddling a crease or a depth edge (RenderOutput::split).
            if (!out.split.empty()) {
                img.layers.push_back({"split", {"Y"}, out.split});
                img.layers.back().always_float = true;
                for (int g = 0; g < 2; ++g) {
                    const std::string k = std::to_string(g);
                    img.layers.push_back(vec3_layer("albedo" + k, out.split_albedo[size_t(g)], "R", "G", "B"));
                    img.layers.push_back(vec3_layer("normal" + k, out.split_normal[size_t(g)], "X", "Y", "Z"));
                    img.layers.back().always_float = true;
                    img.layers.push_back(vec3_layer("position" + k, out.split_position[size_t(g)], "X", "Y", "Z"));
                    img.layers.back().always_float = true;
                    img.layers.push_back(vec3_layer("reflected" + k, out.split_reflected[size_t(g)], "R", "G", "B"));
                }
            }
        }
        // Geometry stays 32-bit when the beauty is half, as Cycles writes it: half has 11 bits of
        // precision, too few for positions and depths of a large scene.
        if (a == "normal" || a == "position" || a == "depth") img.layers.back().always_float = true;
    }
    auto& at = img.attributes;
    at.emplace_back("worldToCamera", exr_world_to_camera(info.pose));
    at.emplace_back("worldToNDC", exr_world_to_ndc(info.pose, info.projection));
    at.emplace_back("orbitrace:frame", info.frame);
    at.emplace_back("orbitrace:fps", info.fps);
    at.emplace_back("orbitrace:spp", info.spp);
    at.emplace_back("orbitrace:sppMean", out.stats.spp_mean > 0.0 ? out.stats.spp_mean : double(info.spp));
    at.emplace_back("orbitrace:seed", int(info.seed));
    at.emplace_back("orbitrace:maxDepth", info.max_depth);
    at.emplace_back("orbitrace:shutter", info.shutter);
    at.emplace_back("orbitrace:renderSeconds", info.render_seconds);
    at.emplace_back("orbitrace:cameraPosition", vec3(info.pose.position));
    const dquat& q = info.pose.orientation;
    at.emplace_back("orbitrace:cameraQuatWXYZ", std::vector<float>{float(q.w), float(q.x), float(q.y), float(q.z)});
    at.emplace_back("orbitrace:yfovDeg", degrees(info.projection.yfov_rad));
    at.emplace_back("orbitrace:scene", info.scene_file);
    at.emplace_back("orbitrace:version", std::string(ORBITRACE_VERSION));
    for (const auto& [key, value] : info.string_attributes) at.emplace_back("orbitrace:" + key, value);
    // OpenEXR's standard attributes that compositors and viewers read: the working colour space
    // (linear Rec.709 / sRGB primaries, D65 white), the frame rate, when it was made and by what.
    at.emplace_back("chromaticities", ExrChromaticities{});
    at.emplace_back("framesPerSecond", exr_rational(info.fps));
    at.emplace_back("software", std::string("orbitrace " ORBITRACE_VERSION));
    if (!info.capture_date.empty()) {
        at.emplace_back("capDate", info.capture_date);
        at.emplace_back("utcOffset", 0.0f);  // capDate is UTC
    }
    return img;
}

namespace {

std::vector<vec3> vec3_pixels(const ExrImage& frame, const std::string& name, const std::string& file, const char* how) {
    const size_t n = size_t(frame.width) * size_t(frame.height);
    const ExrLayer* l = frame.find_layer(name);
    if (!l || l->channels.size() != 3 || l->pixels.size() != n * 3)
        throw input_error(file, "no " + (name.empty() ? std::string("main") : name) + " layer of 3 channels",
                          std::string("a frame rendered with ") + how);
    std::vector<vec3> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = vec3(l->pixels[i * 3], l->pixels[i * 3 + 1], l->pixels[i * 3 + 2]);
    return v;
}

template <class T>
const T* attribute(const ExrImage& image, const char* name) {
    const ExrAttributeValue* v = image.find_attribute(name);
    return v && std::holds_alternative<T>(*v) ? &std::get<T>(*v) : nullptr;
}

// What a frame's guide may differ by from noise alone, per pixel: the standard deviation of its
// raw mean, the reflected light's from its two halves (E[(h0 - h1)^2] = 4 var(mean)) and the
// emitted light's from the share of samples that saw an emitter (binomial: e (E - e) / spp, E the
// brightest emitted light within 1 px, the emitter's own: a lamp's anti-aliased edge), the
// brighter channel's, averaged over the pixel's 3 x 3 neighbourhood (one pixel's (h0 - h1)^2 is a
// chi-square of one degree of freedom).
std::vector<float> guide_noise(const ExrImage& frame, const DenoiseSettings& settings, const std::vector<vec3>& h0,
                               const std::vector<vec3>& h1, const std::vector<vec3>& emitted) {
    const int w = frame.width, h = frame.height;
    const double* spp_attr = attribute<double>(frame, "orbitrace:sppMean");
    const float spp = spp_attr && *spp_attr >= 1.0 ? float(*spp_attr) : 1.0f;
    const size_t n = h0.size();
    std::vector<float> var(n), out(n);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * size_t(w) + size_t(x);
            const vec3 d = h0[i] - h1[i];
            vec3 brightest(0.0f);
            for (int qy = std::max(0, y - 1); qy <= std::min(h - 1, y + 1); ++qy)
                for (int qx = std::max(0, x - 1); qx <= std::min(w - 1, x + 1); ++qx)
                    brightest = glm::max(brightest, emitted[size_t(qy) * size_t(w) + size_t(qx)]);
            const vec3 e = glm::max(emitted[i], vec3(0.0f));
            const float kr = settings.temporal_reflected_noise, ke = settings.temporal_emitted_noise;
            var[i] = max_component((kr * kr * 0.25f) * d * d + (ke * ke / spp) * e * glm::max(brightest - e, vec3(0.0f)));
            if (!std::isfinite(var[i])) var[i] = 0.0f;  // a non-finite half or emission is not noise to tolerate
        }
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float s = 0.0f;
            int count = 0;
            for (int qy = std::max(0, y - 1); qy <= std::min(h - 1, y + 1); ++qy)
                for (int qx = std::max(0, x - 1); qx <= std::min(w - 1, x + 1); ++qx) {
                    s += var[size_t(qy) * size_t(w) + size_t(qx)];
                    ++count;
                }
            out[size_t(y) * size_t(w) + size_t(x)] = std::sqrt(s / float(count));
        }
    return out;
}

}  // namespace

namespace {

// The denoised radiance of `frame` (and, in `noisy`, its raw beauty): denoise_frame_exr without
// the output image, which temporal_guide does not need.
std::vector<vec3> denoised_radiance(const ExrImage& frame, const std::string& file, const DenoiseSettings& settings,
                                    const std::vector<const ExrImage*>& neighbours, const TemporalGuides* guides,
                                    std::vector<vec3>* noisy_out) {
    const size_t n = size_t(frame.width) * size_t(frame.height);
    auto layer = [&](const std::string& name, const char* how) { return vec3_pixels(frame, name, file, how); };
    const char* how = "--aov albedo,normal,position,halves";
    const std::vector<vec3> albedo = layer("albedo", how), normal = layer("normal", how), position = layer("position", how);
    // The denoiser's own albedo and normal (behind sharp first bounces), where the frame has them
    // (frames of earlier releases do not: the AOVs'). The AOV normal still tells reprojection's
    // disocclusions, being the surface's.
    const bool features = frame.find_layer("featureAlbedo") && frame.find_layer("featureNormal");
    const std::vector<vec3> feature_albedo = features ? layer("featureAlbedo", how) : albedo;
    const std::vector<vec3> feature_normal = features ? layer("featureNormal", how) : normal;
    std::vector<vec3> emitted = layer("emitted", how);
    std::vector<vec3> half0 = layer("half0", how), half1 = layer("half1", how);
    const ExrLayer* main = frame.find_layer("");
    if (!main || main->channels != std::vector<std::string>{"R", "G", "B", "A"} || main->pixels.size() != n * 4)
        throw input_error(file, "no main R, G, B, A layer", "an orbitrace frame");
    std::vector<float> coverage(n);
    std::vector<vec3> noisy(n);
    for (size_t i = 0; i < n; ++i) {
        noisy[i] = vec3(main->pixels[i * 4], main->pixels[i * 4 + 1], main->pixels[i * 4 + 2]);
        coverage[i] = main->pixels[i * 4 + 3];
    }
    if (!neighbours.empty()) {
        const vec3* eye = attribute<vec3>(frame, "orbitrace:cameraPosition");
        if (!eye) throw input_error(file, "no orbitrace:cameraPosition attribute", "an orbitrace frame (for --temporal)");
        std::vector<vec3> sum[3] = {half0, half1, emitted};
        // The coverage is averaged with the halves: the reflected light they sum is each frame's
        // coverage times its surface's, and the denoiser divides a partly covered pixel's by its
        // coverage (the output's A stays the frame's own).
        std::vector<float> coverage_sum = coverage;
        std::vector<float> count(n, 1.0f);
        // Each frame's spatially denoised radiance says where a neighbour's light differs from the
        // frame's own (a highlight that moved with the camera): the caller's, or made here.
        std::vector<vec3> own_made;
        std::vector<std::vector<vec3>> made;
        const bool given = guides != nullptr;
        if (given) {
            const bool whole = guides->own && guides->own->size() == n && guides->neighbours.size() == neighbours.size() &&
                               std::all_of(guides->neighbours.begin(), guides->neighbours.end(), [&](const auto* g) { return g && g->size() == n; });
            if (!whole) throw std::invalid_argument("denoise_frame_exr: the guides do not match the frame and its neighbours");
        } else {
            own_made = temporal_guide(frame, file, settings);
            for (const ExrImage* g : neighbours) made.push_back(temporal_guide(*g, file, settings));
        }
        const std::vector<vec3>& own_guide = given ? *guides->own : own_made;
        const std::vector<float> own_sigma = guide_noise(frame, settings, half0, half1, emitted);
        const mat4* own_ndc = attribute<mat4>(frame, "worldToNDC");
        // A neighbour's weight falls with its distance in frames, exp(-d^2 / (2 R^2)), R the
        // farthest neighbour's (on an orbit the farther frames' view differs more; a still
        // camera's frames lose little: docs/denoising.md). Frames without numbers weigh 1.
        std::vector<float> frame_weight(neighbours.size(), 1.0f);
        {
            const int* own_number = attribute<int>(frame, "orbitrace:frame");
            std::vector<float> distance(neighbours.size(), 0.0f);
            float farthest = 0.0f;
            for (size_t k = 0; k < neighbours.size(); ++k) {
                const int* number = attribute<int>(*neighbours[k], "orbitrace:frame");
                if (own_number && number) distance[k] = std::abs(float(*number) - float(*own_number));
                farthest = std::max(farthest, distance[k]);
            }
            if (farthest > 0.0f)
                for (size_t k = 0; k < neighbours.size(); ++k)
                    frame_weight[k] = std::exp(-distance[k] * distance[k] / (2.0f * farthest * farthest));
        }
        for (size_t k = 0; k < neighbours.size(); ++k) {
            const ExrImage* g = neighbours[k];
            const std::vector<vec3>& g_guide = given ? *guides->neighbours[k] : made[k];
            const mat4* ndc = attribute<mat4>(*g, "worldToNDC");
            if (!ndc || g->width != frame.width || g->height != frame.height)
                throw input_error(file, "a neighbouring frame has another size or no worldToNDC", "frames of one sequence");
            const std::vector<vec3> gp = vec3_pixels(*g, "position", file, how), gn = vec3_pixels(*g, "normal", file, how),
                                    g0 = vec3_pixels(*g, "half0", file, how), g1 = vec3_pixels(*g, "half1", file, how),
                                    ge = vec3_pixels(*g, "emitted", file, how);
            const ExrLayer* gmain = g->find_layer("");
            if (!gmain || gmain->channels != std::vector<std::string>{"R", "G", "B", "A"} || gmain->pixels.size() != n * 4)
                throw input_error(file, "a neighbouring frame has no main R, G, B, A layer", "frames of one sequence");
            const std::vector<float> g_sigma = guide_noise(*g, settings, g0, g1, ge);
            for (int y = 0; y < frame.height; ++y)
                for (int x = 0; x < frame.width; ++x) {
                    const size_t i = size_t(y) * frame.width + x;
                    if (!(coverage[i] > 0.0f)) continue;  // the sky is emission only
                    const vec4 c = *ndc * vec4(position[i], 1.0f);
                    if (!(c.w > 0.0f)) continue;
                    // The point's place in the neighbour's image, in pixels (centres at + 0.5).
                    float fx = c.x / c.w * float(frame.width) - 0.5f, fy = c.y / c.w * float(frame.height) - 0.5f;
                    // Less the pixel's own offset from its centre in its own frame (the mean of its
                    // samples' hits is not its centre): a still camera reads each pixel's own place.
                    if (own_ndc) {
                        const vec4 o = *own_ndc * vec4(position[i], 1.0f);
                        if (o.w > 0.0f) {
                            fx -= o.x / o.w * float(frame.width) - 0.5f - float(x);
                            fy -= o.y / o.w * float(frame.height) - 0.5f - float(y);
                        }
                    }
                    if (!(std::abs(fx) < 1e6f && std::abs(fy) < 1e6f)) continue;
                    const float tolerance = 0.01f * glm::length(position[i] - *eye);
                    // Guides agree within this, relative to the pixel's own: the frame being denoised
                    // is the reference (the brighter of the two guides measured worse on ToyCar's
                    // turntable, the darker on the metal spheres').
                    const float agree = settings.temporal_tolerance * (max_component(own_guide[i]) + settings.temporal_floor);
                    // Read bilinearly between the four pixel centres around it (the nearest pixel
                    // alone was up to half a pixel off: a blur of every gradient), each kept only
                    // where it saw the same point (position within 1 % of the distance to the camera,
                    // normal within cos 0.9: disocclusions) and its guide agrees with the pixel's.
                    const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
                    const float tx = fx - float(x0), ty = fy - float(y0);
                    float wsum = 0.0f;
                    vec3 a0(0.0f), a1(0.0f), ae(0.0f);
                    float ac = 0.0f;
                    for (int t = 0; t < 4; ++t) {
                        const int qx = x0 + (t & 1), qy = y0 + (t >> 1);
                        const float w = ((t & 1) ? tx : 1.0f - tx) * ((t >> 1) ? ty : 1.0f - ty);
                        if (!(w > 0.0f) || qx < 0 || qy < 0 || qx >= frame.width || qy >= frame.height) continue;
                        const size_t j = size_t(qy) * frame.width + qx;
                        const float alpha = gmain->pixels[j * 4 + 3];
                        if (!(alpha > 0.0f && alpha <= 1.0f)) continue;
                        // Written so that a NaN fails them; a neighbour's non-finite value is not taken.
                        if (!(glm::length(gp[j] - position[i]) <= tolerance) || !(glm::dot(gn[j], normal[i]) >= 0.9f)) continue;
                        if (!all_finite(g0[j]) || !all_finite(g1[j]) || !all_finite(ge[j])) continue;
                        const float noise = std::sqrt(own_sigma[i] * own_sigma[i] + g_sigma[j] * g_sigma[j]);
                        if (!(max_component(glm::abs(g_guide[j] - own_guide[i])) <= agree + noise)) continue;
                        a0 += w * g0[j];
                        a1 += w * g1[j];
                        ae += w * ge[j];  // a lamp's anti-aliased edge flickers too
                        ac += w * gmain->pixels[j * 4 + 3];
                        wsum += w;
                    }
                    if (!(wsum >= 0.5f)) continue;  // most of the point's neighbourhood there is another surface's
                    const float tw = frame_weight[k];
                    sum[0][i] += tw * a0 / wsum;
                    sum[1][i] += tw * a1 / wsum;
                    sum[2][i] += tw * ae / wsum;
                    coverage_sum[i] += tw * ac / wsum;
                    count[i] += tw;
                }
        }
        for (size_t i = 0; i < n; ++i) {
            half0[i] = sum[0][i] / count[i];
            half1[i] = sum[1][i] / count[i];
            emitted[i] = sum[2][i] / count[i];
            coverage[i] = coverage_sum[i] / count[i];
        }
    }
    if (const ExrLayer* raw = frame.find_layer("noisy"); raw && raw->pixels.size() == n * 3)
        for (size_t i = 0; i < n; ++i) noisy[i] = vec3(raw->pixels[i * 3], raw->pixels[i * 3 + 1], raw->pixels[i * 3 + 2]);
    DenoiseInput in;
    in.width = frame.width;
    in.height = frame.height;
    in.half[0] = half0;
    in.half[1] = half1;
    in.albedo = feature_albedo;
    in.normal = feature_normal;
    in.position = position;
    in.coverage = coverage;
    in.emitted = emitted;
    // The coverage's noise, for its re-estimate along outlines (with --temporal the frames' mean:
    // less noisy than one frame's spp says, so its fits are kept a little more readily).
    if (const double* spp = attribute<double>(frame, "orbitrace:sppMean")) in.samples = float(*spp);
    // The surface split, where the frame has it (frames of earlier releases do not: no split).
    // With --temporal it stays the frame's own: it says how this frame's pixel divides.
    std::vector<float> split;
    std::vector<vec3> split_albedo[2], split_normal[2], split_position[2], split_reflected[2];
    if (const ExrLayer* l = frame.find_layer("split"); l && l->channels.size() == 1 && l->pixels.size() == n) {
        split = l->pixels;
        in.split = split;
        for (int g = 0; g < 2; ++g) {
            const std::string k = std::to_string(g);
            split_albedo[g] = layer("albedo" + k, how);
            split_normal[g] = layer("normal" + k, how);
            split_position[g] = layer("position" + k, how);
            in.split_albedo[g] = split_albedo[g];
            in.split_normal[g] = split_normal[g];
            in.split_position[g] = split_position[g];
            split_reflected[g] = layer("reflected" + k, how);
            in.split_reflected[g] = split_reflected[g];
        }
    }
    if (noisy_out) *noisy_out = std::move(noisy);
    return denoise(in, settings);
}

}  // namespace

std::vector<vec3> temporal_guide(const ExrImage& frame, const std::string& file, const DenoiseSettings& settings) {
    return denoised_radiance(frame, file, settings, {}, nullptr, nullptr);
}

ExrImage denoise_frame_exr(const ExrImage& frame, const std::string& file, const DenoiseSettings& settings,
                           const std::vector<const ExrImage*>& neighbours, const TemporalGuides* guides) {
    const size_t n = size_t(frame.width) * size_t(frame.height);
    std::vector<vec3> noisy;
    const std::vector<vec3> clean = denoised_radiance(frame, file, settings, neighbours, guides, &noisy);
    ExrImage out = frame;
    std::erase_if(out.layers, [](const ExrLayer& l) { return l.name == "noisy"; });
    for (ExrLayer& l : out.layers) {
        if (l.name.empty())
            for (size_t i = 0; i < n; ++i)
                for (int c = 0; c < 3; ++c) l.pixels[i * 4 + size_t(c)] = clean[i][c];
        // read_exr does not say which layers were float in a half file: geometry stays float.
        if (l.name == "normal" || l.name == "position" || l.name == "depth" || l.name == "split" || l.name == "normal0" ||
            l.name == "normal1" || l.name == "position0" || l.name == "position1" || l.name == "featureNormal")
            l.always_float = true;
    }
    out.layers.push_back(vec3_layer("noisy", noisy, "R", "G", "B"));
    out.attributes.emplace_back("orbitrace:denoised", std::string("nfor8") + (neighbours.empty() ? "" : " temporal=" + std::to_string(neighbours.size()) + " guided"));
    return out;
}

}  // namespace orbitrace
