#include "film/film.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace orbitrace {

Film::Film(const FilmOptions& options) : m_options(options) {
    m_out.width = options.width;
    m_out.height = options.height;
    const size_t n = size_t(options.width) * size_t(options.height);
    m_out.rgba.assign(n, vec4(0.0f));
    if (options.aovs) {
        m_out.albedo.assign(n, vec3(0.0f));
        m_out.normal.assign(n, vec3(0.0f));
        m_out.position.assign(n, vec3(0.0f));
        m_out.depth.assign(n, std::numeric_limits<float>::infinity());
    }
    if (options.half_buffers) {
        for (auto& h : m_out.half) h.assign(n, vec3(0.0f));
        m_out.emitted.assign(n, vec3(0.0f));
        m_out.feature_albedo.assign(n, vec3(0.0f));
        m_out.feature_normal.assign(n, vec3(0.0f));
        m_out.split.assign(n, 0.0f);
        for (int g = 0; g < 2; ++g) {
            m_out.split_albedo[g].assign(n, vec3(0.0f));
            m_out.split_normal[g].assign(n, vec3(0.0f));
            m_out.split_position[g].assign(n, vec3(0.0f));
            m_out.split_reflected[g].assign(n, vec3(0.0f));
        }
    }
    if (options.adaptive) m_sums.resize(n);
    if (options.adaptive && options.half_buffers) m_split_sums.resize(n);
}

FilmTile Film::make_tile(int x0, int y0, int x1, int y1) const {
    x0 = std::clamp(x0, 0, width());
    y0 = std::clamp(y0, 0, height());
    x1 = std::clamp(x1, x0, width());
    y1 = std::clamp(y1, y0, height());
    FilmTile tile(x0, y0, x1, y1, m_options.half_buffers, m_options.adaptive);
    if (m_options.adaptive)
        for (int y = y0; y < y1; ++y)
        {
            std::copy_n(m_sums.begin() + ptrdiff_t(size_t(y) * width() + x0), x1 - x0,
                        tile.m_pixels.begin() + ptrdiff_t(tile.index(x0, y)));
            if (!m_split_sums.empty())
                std::copy_n(m_split_sums.begin() + ptrdiff_t(size_t(y) * width() + x0), x1 - x0,
                            tile.m_split.begin() + ptrdiff_t(tile.index(x0, y)));
        }
    return tile;
}

void Film::merge(const FilmTile& tile) {
    uint64_t samples = 0;
    for (int y = tile.m_y0; y < tile.m_y1; ++y)
        for (int x = tile.m_x0; x < tile.m_x1; ++x) {
            const size_t i = size_t(y) * width() + x;
            const PixelAccum& p = tile.m_pixels[tile.index(x, y)];
            if (m_options.adaptive) {
                samples += uint64_t(p.samples - m_sums[i].samples);
                m_sums[i] = p;
                if (!m_split_sums.empty()) m_split_sums[i] = tile.m_split[tile.index(x, y)];
            } else {
                samples += uint64_t(p.samples);
            }
            develop_pixel(i, p, tile.m_split.empty() ? nullptr : &tile.m_split[tile.index(x, y)]);
        }
    m_samples += samples;
    if (tile.m_nonfinite == 0) return;
    m_nonfinite += tile.m_nonfinite;
    std::lock_guard lock(m_report_mutex);
    RenderStats& s = m_out.stats;
    const bool earlier = s.first_nonfinite_y < 0 || tile.m_first_bad_y < s.first_nonfinite_y ||
                         (tile.m_first_bad_y == s.first_nonfinite_y && tile.m_first_bad_x < s.first_nonfinite_x);
    if (earlier) {
        s.first_nonfinite_x = tile.m_first_bad_x;
        s.first_nonfinite_y = tile.m_first_bad_y;
        s.first_nonfinite_sample = tile.m_first_bad_sample;
    }
}

void Film::develop_pixel(size_t i, const PixelAccum& p, const SplitAccum* split) {
    RenderOutput& out = m_out;
    const vec3 mean = p.valid ? vec3(p.sum / double(p.valid)) : vec3(0.0f);
    out.rgba[i] = vec4(mean, p.valid ? float(p.hits) / float(p.valid) : 0.0f);
    if (m_options.half_buffers && p.valid) {
        out.emitted[i] = vec3(p.emitted_sum / double(p.valid));
        for (int h = 0; h < 2; ++h) {  // one sample per pixel: both halves are that sample
            const int k = p.half_valid[h] ? h : 1 - h;
            out.half[h][i] = vec3(p.half_sum[k] / double(p.half_valid[k]));
        }
    }
    if (m_options.aovs && p.hits) {
        out.albedo[i] = vec3(p.albedo / double(p.hits));
        out.normal[i] = glm::length2(p.normal) > 0.0 ? vec3(glm::normalize(p.normal)) : vec3(0.0f);
        out.position[i] = vec3(p.position / double(p.hits));
        out.depth[i] = float(p.depth / double(p.hits));
    }
    if (m_options.half_buffers && p.hits) {
        out.feature_albedo[i] = vec3(p.feature_albedo / double(p.hits));
        out.feature_normal[i] = glm::length2(p.feature_normal) > 0.0 ? vec3(glm::normalize(p.feature_normal)) : vec3(0.0f);
    }
    if (split && p.hits) {  // the surface split: the first surface's sums are the rest
        const SplitAccum& q = *split;
        const int hits[2] = {p.hits - q.hits1, q.hits1};
        const dvec3 albedo1(q.albedo1), normal1(q.normal1), position1(q.position1), reflected1(q.reflected1);
        const dvec3 albedo[2] = {p.feature_albedo - albedo1, albedo1}, normal[2] = {p.feature_normal - normal1, normal1},
                    position[2] = {p.position - position1, position1},
                    reflected[2] = {dvec3(q.reflected_hits) - reflected1, reflected1};
        out.split[i] = float(q.hits1) / float(p.hits);
        for (int g = 0; g < 2; ++g) {
            if (!hits[g]) continue;
            out.split_albedo[g][i] = vec3(albedo[g] / double(hits[g]));
            out.split_normal[g][i] = glm::length2(normal[g]) > 0.0 ? vec3(glm::normalize(normal[g])) : vec3(0.0f);
            out.split_position[g][i] = vec3(position[g] / double(hits[g]));
            out.split_reflected[g][i] = vec3(reflected[g] / double(hits[g]));
        }
    }
}

std::vector<uint8_t> Film::pixels_above_noise(double threshold) const {
    const int w = width(), h = height();
    const std::vector<PixelAccum>& acc = m_sums;
    std::vector<float> err(acc.size(), 0.0f);
    std::vector<uint8_t> active(acc.size(), 0);
    for (size_t i = 0; i < acc.size(); ++i) {
        const PixelAccum& p = acc[i];
        if (p.valid < 2 || p.even < 1) {
            err[i] = p.samples > 0 && p.valid < p.samples ? 1e30f : 0.0f;  // non-finite samples: keep sampling
            continue;
        }
        const double n = double(p.valid);
        const double mean = double(luminance(vec3(p.sum / n)));
        const double half = p.lum_even / double(p.even);
        err[i] = float(std::abs(mean - half) / std::sqrt(mean * mean + 0.01));
    }
    if (acc.empty()) return active;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double sum = 0.0;
            int count = 0;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
                    sum += err[size_t(yy) * w + xx];
                    ++count;
                }
            active[size_t(y) * w + x] = sum / count > threshold;
        }
    return active;
}

RenderOutput Film::develop() {
    const size_t n = size_t(width()) * size_t(height());
    if (m_options.adaptive) {
        m_out.spp.resize(n);
        for (size_t i = 0; i < n; ++i) m_out.spp[i] = float(m_sums[i].samples);
    }
    RenderStats& s = m_out.stats;
    s.camera_rays = m_samples;
    s.spp_mean = n ? double(s.camera_rays) / double(n) : 0.0;
    s.nonfinite_samples = m_nonfinite;
    RenderOutput out = std::move(m_out);
    m_out = RenderOutput{};
    m_sums.clear();
    m_split_sums.clear();
    return out;
}

}  // namespace orbitrace
