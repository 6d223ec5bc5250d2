// Multi-layer OpenEXR frames: a main RGBA layer plus named layers ("albedo" -> albedo.R ...) and
// typed header attributes, written atomically (temp file + fsync + rename) and read back.
// Pixels are float, row-major, top row first, channels interleaved per layer, as in Image.
#pragma once

#include "core/math.h"

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace orbitrace {

enum class ExrPixelType { half, float32 };
enum class ExrCompression { none, zip, piz, dwaa };  // dwaa is lossy for half R/G/B/Y channels

struct ExrLayer {
    std::string name;                   // "" = main layer; "albedo" -> channels "albedo.R", ...
    std::vector<std::string> channels;  // e.g. {"R", "G", "B", "A"}, {"Z"}; no dots
    std::vector<float> pixels;          // width * height * channels.size(), interleaved
    bool always_float = false;          // written as float even when the image is half (depth, position)
};

// OpenEXR's standard `chromaticities` (CIE xy of the primaries and the white point) and
// `framesPerSecond` (a rational) attributes.
struct ExrChromaticities {
    glm::vec2 red{0.64f, 0.33f}, green{0.30f, 0.60f}, blue{0.15f, 0.06f}, white{0.3127f, 0.3290f};  // Rec.709, D65
    bool operator==(const ExrChromaticities&) const = default;
};
struct ExrRational {
    int numerator = 0;
    unsigned denominator = 1;
    bool operator==(const ExrRational&) const = default;
};

// glm::mat4 is stored as an OpenEXR M44f. Imath multiplies row vectors (p' = p * M) while glm
// multiplies column vectors (p' = M * p), so the file holds the transpose of the glm matrix's
// maths: a reader using Imath gets p_camera = p_world * worldToCamera. glm::vec3 is a V3f, a
// vector of floats a `floatvector`.
using ExrAttributeValue = std::variant<int, float, double, std::string, glm::mat4, glm::vec3, std::vector<float>,
                                       ExrChromaticities, ExrRational>;

struct ExrImage {
    int width = 0;
    int height = 0;
    std::vector<ExrLayer> layers;  // read_exr: main layer first, then the others by name
    std::vector<std::pair<std::string, ExrAttributeValue>> attributes;  // e.g. "worldToCamera"

    const ExrLayer* find_layer(const std::string& name) const;
    const ExrAttributeValue* find_attribute(const std::string& name) const;
};

// Writes to a hidden temp file beside `file`, fsyncs it and renames it over `file`, so a
// half-written frame never appears under the final name. On failure the temp file is removed,
// anything already at `file` is untouched, and it throws: InputError naming the folder when it
// cannot be written to, std::runtime_error("writing <file>: ...") when writing fails (disk full).
// Malformed images (pixel counts, duplicate or reserved names) throw std::invalid_argument.
void write_exr(const std::filesystem::path& file, const ExrImage& image, ExrPixelType type,
               ExrCompression compression);

// Removes the temporary files that dead writers of `file` left beside it (write_exr's, named
// ".<name>.tmp-<host>-<pid>-<n>", each holding an exclusive flock while it is written). A file is
// abandoned when nobody holds its lock and either its writer was a process of this host that no
// longer exists, or it was last modified at least `min_age_seconds` ago. A live writer's file,
// locked, is never removed, whatever host or PID namespace it runs in. Returns what it removed.
std::vector<std::filesystem::path> remove_abandoned_temp_files(const std::filesystem::path& file,
                                                               double min_age_seconds = 600.0);

// Reads part 0 (its data window) of any scanline or tiled EXR: channels are grouped into layers
// at the last '.', and each layer's channels ordered R, G, B, A, then the rest alphabetically.
// Attributes other than the required header ones are returned if their type is one of
// ExrAttributeValue's (M44d and V3d are narrowed to float); other types are skipped.
// Throws InputError naming the file, also before any pixel is read when the header claims more
// than `max_values` channel values (width x height x channels; the default, 2^31, is 8 GiB as
// float) or a side beyond 65536: a 1 KB file must not make the reader allocate gigabytes.
inline constexpr int64_t kMaxExrValues = int64_t(1) << 31;
ExrImage read_exr(const std::filesystem::path& file, int64_t max_values = kMaxExrValues);

// The checks read_exr makes of an OpenEXR file's headers before OpenEXR reads them, for EXR bytes
// in memory that another reader decodes (OpenImageIO, for an EXR texture of a glTF): every
// attribute fits in the bytes, the data window is 1..65536 a side, the offset table fits.
// Throws InputError naming `where`.
void check_exr_headers(std::span<const uint8_t> bytes, const std::string& where);

// "none", "zip", "piz" or "dwaa"; InputError otherwise.
ExrCompression parse_exr_compression(const std::string& name);
const char* to_string(ExrCompression compression);

}  // namespace orbitrace
