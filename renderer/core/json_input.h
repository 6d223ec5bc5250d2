// Strict JSON input for user files (camera paths, golden manifests): every value is read through
// a Node that knows its JSON pointer, so each error names file:/pointer, what was expected and
// what was found; malformed JSON gives file:line:column; repeated keys and unknown keys are errors.
#pragma once

#include "core/error.h"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <initializer_list>
#include <string>
#include <string_view>

namespace orbitrace::json_input {

using nlohmann::json;

std::string pointer_token(const std::string& key);  // RFC 6901 escaping
std::string describe(const json& v);                 // the value as in the file, shortened
std::string join(std::initializer_list<const char*> names);

// A JSON value together with where it sits, for error messages.
struct Node {
    const json& value;
    std::string pointer;  // RFC 6901, "" for the root
    const std::string& file;

    std::string where() const { return pointer.empty() ? file : file + ":" + pointer; }
    std::string where(const std::string& key) const {
        return file + ":" + pointer + "/" + pointer_token(key);
    }
    Node child(const std::string& key) const {
        return {value.at(key), pointer + "/" + pointer_token(key), file};
    }
    Node element(size_t i) const { return {value.at(i), pointer + "/" + std::to_string(i), file}; }
    bool has(const char* key) const { return value.contains(key); }
    InputError error(const std::string& what, const std::string& expected) const {
        return input_error(where(), what, expected, describe(value));
    }
};

// JSON parsers and the code that walks their trees (nlohmann's dump, tinygltf's extras) recurse
// once per level, so a file of 100,000 '[' overflows the stack. Files we read nest a dozen levels.
inline constexpr size_t kMaxJsonDepth = 512;

// A scan of the raw text (strings skipped) before any parser sees it: InputError
// "file:line:column: JSON nested deeper than 512 levels; ..., found more at byte N" at the first
// bracket past the limit. `byte_base` is where the text starts in its file (a GLB's JSON chunk).
void check_json_depth(std::string_view text, const std::string& file, size_t byte_base = 0);

// Parses with duplicate-key detection; InputError "file:line:column: malformed JSON: ...".
// Checks the nesting depth first.
json parse_json(const std::string& text, const std::string& file);

void require_object(const Node& n, const std::string& expected);
// Any key of the object not in `allowed` is an error naming it and listing the allowed ones.
void check_keys(const Node& n, std::initializer_list<const char*> allowed);
Node required(const Node& n, const char* key, const std::string& expected);
double read_number(const Node& n, const std::string& expected = "a finite number");

}  // namespace orbitrace::json_input
