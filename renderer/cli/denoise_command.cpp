// `orbitrace denoise 'in/frame_####.exr' --out 'den/frame_####.exr'`: a second pass over a rendered
// sequence (so shards and --resume of the render keep working), frame by frame, each written
// through the same atomic temp-file writer as a render's frames.
#include "camera/frame_range.h"
#include "cli/commands.h"
#include "core/error.h"
#include "output/frame_output.h"
#include "imageio/exr.h"
#include "imageio/sequence.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

namespace orbitrace::cli {
namespace {

namespace fs = std::filesystem;

struct DenoiseArgs {
    std::string pattern;  // input frames, rendered with --aov albedo,normal,position,halves
    std::string out;      // output pattern
    std::string frames;   // "A-B[:STEP]" items of the input's frame numbers; default: every frame found
    int temporal = 0;     // also frames f-R ... f+R, reprojected
    int threads = 0;
    bool use_float = false;
    bool overwrite = false;
    bool quiet = false;
};

int run_denoise(const DenoiseArgs& a) {
    if (a.threads < 0 || a.threads > 1024)
        throw input_error("--threads", "out of range", "0 (all cores) or a count up to 1024", std::to_string(a.threads));
    std::vector<SequenceFrame> frames;
    if (has_frame_field(a.pattern)) {
        frames = find_sequence_frames(a.pattern);
    } else {  // one file
        std::error_code ec;
        if (!fs::is_regular_file(a.pattern, ec)) throw input_error(a.pattern, "file not found", "an EXR frame or a pattern such as in/frame_####.exr");
        frames.push_back({0, a.pattern});
    }
    if (frames.empty()) throw input_error(a.pattern, "no frames found", "files named like " + frame_filename(a.pattern, 1));
    if (!a.frames.empty() && !has_frame_field(a.pattern)) throw input_error("--frames", "needs a frame pattern", "an input such as in/frame_####.exr");
    if (!a.frames.empty()) {
        const int lowest = frames.front().frame, count = frames.back().frame - lowest + 1;
        const std::vector<int> wanted = parse_frame_list(a.frames, count, lowest);
        std::vector<SequenceFrame> kept;
        for (int f : wanted) {
            auto it = std::find_if(frames.begin(), frames.end(), [f](const SequenceFrame& s) { return s.frame == f; });
            if (it == frames.end()) throw input_error("--frames", "frame " + std::to_string(f) + " is not there", "frames of " + a.pattern);
            kept.push_back(*it);
        }
        frames = kept;
    }
    if (frames.size() > 1 && !has_frame_field(a.out))
        throw input_error("--out " + a.out, "several frames need a frame number in the file name", "a pattern such as den/frame_####.exr");
    // Every check before any work: no output may be an input, none may exist unless --overwrite.
    for (const SequenceFrame& f : frames) {
        const fs::path out = has_frame_field(a.out) ? fs::path(frame_filename(a.out, f.frame)) : fs::path(a.out);
        std::error_code ec;
        if (fs::exists(out, ec) && fs::equivalent(out, f.file, ec))
            throw input_error("--out " + a.out, "would overwrite its input " + f.file.string(), "an output pattern in another folder or name");
        if (fs::exists(out, ec) && !a.overwrite) throw input_error(out.string(), "frame already exists", "--overwrite to replace it");
    }
    DenoiseSettings settings;
    settings.threads = a.threads;
    if (a.temporal < 0 || a.temporal > 16) throw input_error("--temporal", "out of range", "0 to 16 frames", std::to_string(a.temporal));
    // Neighbours come from every frame of the pattern on disk, selected or not.
    const std::vector<SequenceFrame> all = a.temporal && has_frame_field(a.pattern) ? find_sequence_frames(a.pattern) : frames;
    std::map<int, ExrImage> cache;  // the frames of the window, read once
    std::map<int, std::vector<vec3>> guide;  // and their spatially denoised radiance, made once (--temporal)
    auto load = [&](const SequenceFrame& g, bool with_guide) {
        if (!cache.count(g.frame)) cache.emplace(g.frame, read_exr(g.file));
        if (with_guide && !guide.count(g.frame)) guide.emplace(g.frame, temporal_guide(cache.at(g.frame), g.file.string(), settings));
    };
    for (const SequenceFrame& f : frames) {
        const fs::path out = has_frame_field(a.out) ? fs::path(frame_filename(a.out, f.frame)) : fs::path(a.out);
        if (!out.parent_path().empty()) fs::create_directories(out.parent_path());
        std::erase_if(cache, [&](const auto& e) { return e.first < f.frame - a.temporal; });
        std::erase_if(guide, [&](const auto& e) { return e.first < f.frame - a.temporal; });
        std::vector<const ExrImage*> neighbours;
        TemporalGuides guides;
        for (const SequenceFrame& g : all) {
            if (g.frame < f.frame - a.temporal || g.frame > f.frame + a.temporal || g.frame == f.frame) continue;
            load(g, true);
            neighbours.push_back(&cache.at(g.frame));
            guides.neighbours.push_back(&guide.at(g.frame));
        }
        load(f, !neighbours.empty());
        if (!neighbours.empty()) guides.own = &guide.at(f.frame);
        const ExrImage clean = denoise_frame_exr(cache.at(f.frame), f.file.string(), settings, neighbours, neighbours.empty() ? nullptr : &guides);
        write_exr(out, clean, a.use_float ? ExrPixelType::float32 : ExrPixelType::half, ExrCompression::zip);
        if (!a.quiet) std::fprintf(stderr, "frame %d: %s -> %s\n", f.frame, f.file.c_str(), out.c_str());
    }
    return kExitOk;
}

}  // namespace

void add_denoise_command(CLI::App& app, CommandList& commands) {
    auto args = std::make_shared<DenoiseArgs>();
    CLI::App* sub = app.add_subcommand("denoise", "Denoise rendered frames (rendered with --aov albedo,normal,position,halves)");
    sub->add_option("frames", args->pattern, "Input frames, e.g. 'in/frame_####.exr'")->required();
    sub->add_option("--out", args->out, "Output frames, e.g. 'den/frame_####.exr'")->required();
    sub->add_option("--frames", args->frames, "Frame numbers to denoise: K, A-B, A-B:STEP or a comma-separated list (default: all found)");
    sub->add_option("--temporal", args->temporal, "Also use frames f-R ... f+R, reprojected through worldToNDC and the position AOV, where their spatially denoised light agrees with the frame's (about twice the work; default 0)");
    sub->add_option("--threads", args->threads, "Worker threads (default 0 = all cores)");
    sub->add_flag("--float", args->use_float, "Write 32-bit float channels (default half; geometry layers are always float)");
    sub->add_flag("--overwrite", args->overwrite, "Replace output frames that exist");
    sub->add_flag("--quiet,-q", args->quiet, "Print nothing but errors");
    commands.push_back({sub, [args] { return run_denoise(*args); }});
}

}  // namespace orbitrace::cli
