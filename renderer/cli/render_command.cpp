#include "cli/commands.h"
#include "core/error.h"

namespace orbitrace::cli {
void add_render_command(CLI::App& app, CommandList& commands) {
    CLI::App* sub = app.add_subcommand("render", "Path trace a glTF scene to OpenEXR");
    commands.push_back({sub, [] () -> int { throw InputError("render: not built yet"); }});
}
}  // namespace orbitrace::cli
