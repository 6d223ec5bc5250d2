#include "cli/commands.h"
#include "core/error.h"

namespace orbitrace::cli {
void add_path_command(CLI::App& app, CommandList& commands) {
    CLI::App* sub = app.add_subcommand("path", "Print a camera path as CSV");
    commands.push_back({sub, [] () -> int { throw InputError("path: not built yet"); }});
}
}  // namespace orbitrace::cli
