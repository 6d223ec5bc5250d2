// Subcommands of the orbitrace executable. Each add_*_command registers a CLI11 subcommand and
// the function that runs it; main() parses once, runs the chosen one and maps errors to exit codes.
#pragma once

#include "core/shell.h"

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace orbitrace::cli {

// Exit codes, documented in the README.
enum ExitCode : int {
    kExitOk = 0,
    kExitCheckFailed = 1,  // diff / golden check found a difference
    kExitInputError = 2,   // bad file, flag, path or output location
    kExitRenderError = 3,  // failure while rendering or writing (disk full, Embree error)
    kExitInterrupted = 130,  // SIGINT / SIGTERM
};

struct Command {
    CLI::App* app = nullptr;
    std::function<int()> run;
};
using CommandList = std::vector<Command>;

// The processed-scene cache folder (decoded textures, scene/texture_cache.h; processed meshes,
// scene/mesh_cache.h) for render and golden: `flag` (the
// --cache-dir value) if given, else $ORBITRACE_CACHE_DIR, else none; "none" turns it off. Opt-in,
// so that a render writes nowhere but its outputs unless asked to.
std::string texture_cache_dir(const std::string& flag);

// The command line this process was started with, each argument shell-quoted where needed
// (main sets it; frames record it as orbitrace:commandLine).
std::string& command_line();
using orbitrace::shell_quoted;  // core/shell.h

void add_path_command(CLI::App& app, CommandList& commands);
void add_frames_command(CLI::App& app, CommandList& commands);
void add_info_command(CLI::App& app, CommandList& commands);
void add_render_command(CLI::App& app, CommandList& commands);
void add_diff_command(CLI::App& app, CommandList& commands);
void add_preview_command(CLI::App& app, CommandList& commands);
void add_golden_command(CLI::App& app, CommandList& commands);
void add_denoise_command(CLI::App& app, CommandList& commands);
void add_cache_command(CLI::App& app, CommandList& commands);

// `git describe` of the checkout this executable was built from ("unknown" outside git), defined
// in a file cmake/git_commit.cmake writes at build time.
const char* git_commit();

}  // namespace orbitrace::cli
