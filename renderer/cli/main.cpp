// orbitrace: path trace glTF scenes along quaternion camera paths.
#include "cli/commands.h"
#include "core/error.h"

#include <csignal>
#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
    using namespace orbitrace::cli;
    // A file-size limit (ulimit -f) must make a frame write fail with EFBIG, which the atomic
    // writer reports and cleans up, rather than kill the process mid-write.
    std::signal(SIGXFSZ, SIG_IGN);
    CLI::App app{"orbitrace " ORBITRACE_VERSION
                 ": a CPU path tracer that renders glTF scenes along quaternion camera paths"};
    app.set_version_flag("--version", "orbitrace " ORBITRACE_VERSION);
    app.require_subcommand(1);
    CommandList commands;
    add_path_command(app, commands);
    add_frames_command(app, commands);
    add_render_command(app, commands);
    add_diff_command(app, commands);
    add_preview_command(app, commands);
    add_golden_command(app, commands);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? kExitOk : kExitInputError;
    }
    try {
        for (const Command& c : commands)
            if (c.app->parsed()) return c.run();
    } catch (const orbitrace::InputError& e) {
        std::fprintf(stderr, "orbitrace: error: %s\n", e.what());
        return kExitInputError;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "orbitrace: render failed: %s\n", e.what());
        return kExitRenderError;
    }
    return kExitInputError;
}
