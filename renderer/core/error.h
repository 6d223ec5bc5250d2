// InputError: the one exception type for anything a user gave us (scene files, path files,
// CLI flags, output paths). Its message reads "where: what is wrong; expected X, found Y".
#pragma once

#include <stdexcept>
#include <string>

namespace orbitrace {

class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Builds the canonical message: "<where>: <what>; expected <expected>, found <found>".
// `where` is a file name plus a JSON pointer or line, e.g. "path.json:/moves/0/axis".
inline InputError input_error(const std::string& where, const std::string& what,
                              const std::string& expected = {}, const std::string& found = {}) {
    std::string msg = where.empty() ? what : where + ": " + what;
    if (!expected.empty()) msg += "; expected " + expected;
    if (!found.empty()) msg += (expected.empty() ? "; found " : ", found ") + found;
    return InputError(msg);
}

}  // namespace orbitrace
