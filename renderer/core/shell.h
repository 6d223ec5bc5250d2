// Quoting for commands orbitrace prints for a user to paste (a failed golden case's reproduce
// line, the command line recorded in an EXR header).
#pragma once

#include <string>

namespace orbitrace {

// `arg` as one POSIX shell word: unchanged when it holds only characters no shell treats
// specially, else in single quotes (a quote inside written '\'').
inline std::string shell_quoted(const std::string& arg) {
    if (!arg.empty() && arg.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=/.,:@%") == std::string::npos)
        return arg;
    std::string out = "'";
    for (char c : arg) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

}  // namespace orbitrace
