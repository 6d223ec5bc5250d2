// orbitrace: path trace glTF scenes along quaternion camera paths.
#include "cli/commands.h"
#include "core/error.h"
#include "core/image_revision.h"

#include <csignal>
#include <cstdio>
#include <exception>
#include <string>

namespace orbitrace::cli {

std::string& command_line() {
    static std::string line;
    return line;
}

}  // namespace orbitrace::cli

int main(int argc, char** argv) {
    using namespace orbitrace::cli;
    for (int i = 0; i < argc; ++i) command_line() += (i ? " " : "") + shell_quoted(argv[i]);
    // A file-size limit (ulimit -f) must make a frame write fail with EFBIG, which the atomic
    // writer reports and cleans up, rather than kill the process mid-write.
    std::signal(SIGXFSZ, SIG_IGN);
    CLI::App app{"orbitrace " ORBITRACE_VERSION
                 ": a CPU path tracer that renders glTF scenes along quaternion camera paths"};
    app.set_version_flag("--version", std::string("orbitrace " ORBITRACE_VERSION " (commit ") + git_commit() + ", image revision " +
                                          std::to_string(orbitrace::kImageRevision) + ")");
    app.require_subcommand(1);
    CommandList commands;
    add_path_command(app, commands);
    add_frames_command(app, commands);
    add_info_command(app, commands);
    add_render_command(app, commands);
    add_diff_command(app, commands);
    add_preview_command(app, commands);
    add_golden_command(app, commands);
    add_denoise_command(app, commands);
    add_cache_command(app, commands);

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
    } catch (const std::bad_alloc&) {
        // Limits refuse what input makes too large before the work; what still does not fit
        // is a resource failure, like a full disk. Frames are written atomically: nothing partial.
        std::fprintf(stderr, "orbitrace: error: out of memory: this needs more memory than the process may use "
                             "(physical memory, ulimit -v, the cgroup's memory.max); no partial file was written\n");
        return kExitRenderError;
    } catch (const std::exception& e) {
        std::string command = "render";
        for (const Command& c : commands)
            if (c.app->parsed()) command = c.app->get_name();
        std::fprintf(stderr, "orbitrace: %s failed: %s\n", command.c_str(), e.what());
        return kExitRenderError;
    }
    return kExitInputError;
}
