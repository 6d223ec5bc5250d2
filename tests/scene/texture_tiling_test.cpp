// make_tiled_rgba8 puts every texel where tiled_texel_index (the lookup's address) says, for sizes
// that fill whole 4 x 4 blocks and ones whose last block column and row are partial (zero padded).
#include "scene/texture.h"

#include <gtest/gtest.h>

#include <memory>

namespace orbitrace {
namespace {

TEST(TextureTiling, EveryTexelAtItsBlockAddressPaddingZero) {
    for (const auto& [w, h] : {std::pair{1, 1}, {4, 4}, {8, 12}, {7, 5}, {13, 4}, {4, 9}, {130, 67}}) {
        SCOPED_TRACE(std::to_string(w) + " x " + std::to_string(h));
        std::unique_ptr<uint8_t[]> rows(new uint8_t[size_t(w) * h * 4]);
        for (size_t i = 0; i < size_t(w) * h * 4; ++i) rows[i] = uint8_t(1 + (i * 131 + i / 7) % 255);  // never 0
        const std::shared_ptr<uint8_t[]> tiled = make_tiled_rgba8(rows.get(), w, h);
        const size_t blocks = size_t((w + 3) / 4) * size_t((h + 3) / 4);
        std::vector<bool> used(blocks * 16, false);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const size_t t = tiled_texel_index(x, y, w);
                ASSERT_LT(t, blocks * 16);
                used[t] = true;
                for (int c = 0; c < 4; ++c)
                    ASSERT_EQ(tiled[t * 4 + c], rows[(size_t(y) * w + x) * 4 + c]) << x << "," << y << " channel " << c;
            }
        for (size_t t = 0; t < blocks * 16; ++t) {
            if (used[t]) continue;
            for (int c = 0; c < 4; ++c) ASSERT_EQ(tiled[t * 4 + c], 0) << "padding texel " << t;
        }
    }
}

}  // namespace
}  // namespace orbitrace
