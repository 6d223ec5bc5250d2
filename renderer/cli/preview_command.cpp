// `orbitrace preview PATTERN`: a contact sheet PNG and/or an animated GIF of a rendered sequence
// (frame_####.exr or frame_%04d.exr), tone-mapped linear -> sRGB with an exposure in stops.
#include "cli/commands.h"
#include "core/error.h"
#include "imageio/preview.h"
#include "imageio/sequence.h"

#include <algorithm>
#include <filesystem>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

namespace orbitrace::cli {
namespace {

struct PreviewArgs {
    std::string pattern;        // frame files, e.g. out/frame_####.exr
    std::string contact_sheet;  // PNG of thumbnails in a grid
    std::string gif;            // animated GIF
    int columns = 0;            // contact sheet columns; 0: about square
    double exposure_ev = 0.0;   // stops added before clamping and sRGB encoding
    int thumb_width = 0;        // contact sheet thumbnail width; 0: min(frame width, 256)
    int gif_width = 0;          // GIF width; 0: the frame width
    double fps = 24.0;          // GIF frame rate (rounded to 1/100 s delays)
    bool no_labels = false;     // leave frame numbers off the contact sheet
};

int run_preview(const PreviewArgs& args) {
    if (args.contact_sheet.empty() && args.gif.empty())
        throw input_error("preview", "nothing to write", "--contact-sheet FILE.png and/or --gif FILE.gif");
    if (args.thumb_width > 4096)
        throw input_error("--thumb-width", "too wide", "at most 4096 pixels", std::to_string(args.thumb_width));
    if (args.gif_width > 4096)
        throw input_error("--gif-width", "too wide", "at most 4096 pixels", std::to_string(args.gif_width));
    const std::vector<SequenceFrame> frames = find_sequence_frames(args.pattern);
    // Never write over an input frame.
    for (const std::string& out : {args.contact_sheet, args.gif}) {
        if (out.empty()) continue;
        std::error_code ec;
        for (const SequenceFrame& f : frames)
            if (std::filesystem::equivalent(out, f.file, ec))
                throw input_error(out, "is one of the input frames", "an output file that is not a frame of " + args.pattern);
    }
    if (frames.empty())
        throw input_error(args.pattern, "no frames found", "files named like " +
                                                               frame_filename(args.pattern, 1));

    std::vector<ContactSheetCell> cells;
    std::optional<GifWriter> gif;
    int width = 0, height = 0;
    for (const SequenceFrame& f : frames) {
        const Image linear = read_preview_frame(f.file);
        if (width == 0) {
            width = linear.width;
            height = linear.height;
        } else if (linear.width != width || linear.height != height) {
            throw input_error(f.file.string(), "frame size differs from the first frame",
                              std::to_string(width) + "x" + std::to_string(height),
                              std::to_string(linear.width) + "x" + std::to_string(linear.height));
        }
        if (!args.contact_sheet.empty()) {
            const int thumb = args.thumb_width > 0 ? args.thumb_width : std::min(width, 256);
            cells.push_back({f.frame, tonemap_srgb(resize_to_width(linear, thumb), args.exposure_ev)});
        }
        if (!args.gif.empty()) {
            const Image scaled = args.gif_width > 0 ? resize_to_width(linear, args.gif_width) : linear;
            if (!gif) gif.emplace(args.gif, scaled.width, scaled.height, int(frames.size()), args.fps);
            gif->add_frame(tonemap_srgb(scaled, args.exposure_ev));
        }
    }

    std::printf("frames         %zu (%d to %d) from %s\n", frames.size(), frames.front().frame,
                frames.back().frame, args.pattern.c_str());
    if (!args.contact_sheet.empty()) {
        const Image sheet =
            make_contact_sheet(cells, {.columns = args.columns, .labels = !args.no_labels});
        write_png(args.contact_sheet, sheet);
        std::printf("contact sheet  %s (%dx%d)\n", args.contact_sheet.c_str(), sheet.width, sheet.height);
    }
    if (gif) {
        gif->close();
        std::printf("gif            %s (%zu frames at %g fps)\n", args.gif.c_str(), frames.size(), args.fps);
    }
    std::fflush(stdout);
    return kExitOk;
}

}  // namespace

void add_preview_command(CLI::App& app, CommandList& commands) {
    CLI::App* sub = app.add_subcommand(
        "preview", "Contact sheet PNG and/or animated GIF of a frame sequence, linear -> sRGB");
    auto args = std::make_shared<PreviewArgs>();
    sub->add_option("pattern", args->pattern,
                    "Frame files with one frame field: out/frame_####.exr or out/frame_%04d.exr")
        ->required();
    sub->add_option("--contact-sheet", args->contact_sheet, "Write thumbnails in a grid to this PNG");
    sub->add_option("--gif", args->gif, "Write an animated GIF");
    sub->add_option("--columns", args->columns, "Contact sheet columns (0: about square)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    sub->add_option("--exposure", args->exposure_ev,
                    "Exposure in stops: values are multiplied by 2^EV, clamped, sRGB-encoded")
        ->capture_default_str();
    sub->add_option("--thumb-width", args->thumb_width,
                    "Contact sheet thumbnail width in pixels (0: frame width, at most 256)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    sub->add_option("--gif-width", args->gif_width, "GIF width in pixels (0: frame width)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    sub->add_option("--fps", args->fps, "GIF frame rate")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    sub->add_flag("--no-labels", args->no_labels, "No frame numbers on the contact sheet");
    commands.push_back({sub, [args]() { return run_preview(*args); }});
}

}  // namespace orbitrace::cli
