// render_three_frames SCENE PATH OUTDIR: frames 0-2 of a camera path at 64x48, 8 spp, seed 0,
// written as OUTDIR/frame_####.exr through orbitrace's sequence API, exactly as
//   orbitrace render SCENE --path PATH --frames 0-2 --width 64 --height 48 --spp 8 --seed 0 --out OUTDIR/frame_####.exr
// would write them.
#include <orbitrace/core/error.h>
#include <orbitrace/sequence/sequence.h>

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
    if (argc != 4) {
        std::fprintf(stderr, "usage: %s SCENE PATH OUTDIR\n", argv[0]);
        return 2;
    }
    orbitrace::SequenceSpec spec;
    spec.scene = argv[1];
    spec.camera = orbitrace::PathFileCamera{argv[2]};
    spec.output = std::string(argv[3]) + "/frame_####.exr";
    spec.frames = "0-2";
    spec.width = 64;
    spec.height = 48;
    spec.spp = 8;
    spec.seed = 0;
    try {
        const orbitrace::SequenceJob job = orbitrace::prepare_sequence(spec);
        orbitrace::SequenceCallbacks callbacks;
        callbacks.frame_written = [](int number, const std::filesystem::path& file, const orbitrace::RenderStats& stats) {
            std::printf("frame %d: %.3f s -> %s\n", number, stats.seconds, file.c_str());
        };
        const orbitrace::SequenceResult result = orbitrace::render_sequence(job, orbitrace::ExistingFrames::overwrite, nullptr, callbacks);
        return result.rendered == 3 ? 0 : 1;
    } catch (const orbitrace::InputError& e) {
        std::fprintf(stderr, "input error: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 3;
    }
}
