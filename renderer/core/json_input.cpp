#include "core/json_input.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <vector>

namespace orbitrace::json_input {

namespace {
// nlohmann keeps the last of repeated keys silently; a repeated "axis" is almost always an
// editing mistake, so the parse callback tracks where it is and rejects duplicates.
class DuplicateKeyCheck {
public:
    explicit DuplicateKeyCheck(const std::string& file) : m_file(file) {}

    bool operator()(int, json::parse_event_t event, json& parsed) {
        switch (event) {
        case json::parse_event_t::object_start: m_levels.push_back({false, 0, {}, {}}); break;
        case json::parse_event_t::array_start: m_levels.push_back({true, 0, {}, {}}); break;
        case json::parse_event_t::key: {
            Level& top = m_levels.back();
            top.key = parsed.get<std::string>();
            if (!top.keys.insert(top.key).second)
                throw input_error(m_file + ":" + pointer(), "duplicate key", "each key once",
                                  json(top.key).dump() + " twice");
            break;
        }
        case json::parse_event_t::object_end:
        case json::parse_event_t::array_end:
            m_levels.pop_back();
            [[fallthrough]];
        case json::parse_event_t::value:
            if (!m_levels.empty() && m_levels.back().is_array) ++m_levels.back().index;
            break;
        }
        return true;
    }

private:
    struct Level {
        bool is_array;
        size_t index;
        std::set<std::string> keys;
        std::string key;
    };
    std::string pointer() const {
        std::string p;
        for (const Level& l : m_levels)
            p += "/" + (l.is_array ? std::to_string(l.index) : pointer_token(l.key));
        return p;
    }
    const std::string& m_file;
    std::vector<Level> m_levels;
};

}  // namespace

std::string pointer_token(const std::string& key) {
    // RFC 6901 escaping, so a key containing '/' cannot fake a deeper location.
    std::string out;
    for (char c : key) {
        if (c == '~')
            out += "~0";
        else if (c == '/')
            out += "~1";
        else
            out += c;
    }
    return out;
}

std::string describe(const json& v) {
    std::string s = v.dump();
    if (s.size() > 40) s = s.substr(0, 37) + "...";
    return s;
}

std::string join(std::initializer_list<const char*> names) {
    std::string out;
    for (const char* n : names) out += (out.empty() ? "" : ", ") + std::string(n);
    return out;
}

void require_object(const Node& n, const std::string& expected) {
    if (!n.value.is_object()) throw n.error("wrong type", expected);
}

void check_keys(const Node& n, std::initializer_list<const char*> allowed) {
    for (const auto& [key, value] : n.value.items()) {
        bool known = false;
        for (const char* a : allowed) known = known || key == a;
        if (!known)
            throw input_error(n.where(key), "unknown key", "one of " + join(allowed),
                              json(key).dump());
    }
}

Node required(const Node& n, const char* key, const std::string& expected) {
    if (!n.has(key))
        throw input_error(n.where(), "missing key \"" + std::string(key) + "\"", expected);
    return n.child(key);
}

double read_number(const Node& n, const std::string& expected) {
    // JSON cannot spell inf or NaN, and overflowing literals are rejected by the parser, but
    // other writers produce them as strings or nulls, which land in the wrong-type branch.
    if (!n.value.is_number()) throw n.error("wrong type", expected);
    const double x = n.value.get<double>();
    if (!std::isfinite(x)) throw n.error("non-finite number", expected);
    return x;
}

void check_json_depth(std::string_view text, const std::string& file, size_t byte_base) {
    size_t depth = 0, line = 1, line_start = 0;
    bool in_string = false, escaped = false;
    for (size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (c == '\n') {
            ++line;
            line_start = i + 1;
        }
        if (in_string) {
            if (escaped)
                escaped = false;
            else if (c == '\\')
                escaped = true;
            else if (c == '"')
                in_string = false;
        } else if (c == '"') {
            in_string = true;
        } else if (c == ']' || c == '}') {
            depth -= depth > 0;  // unbalanced brackets are the parser's to report
        } else if ((c == '[' || c == '{') && ++depth > kMaxJsonDepth) {
            const std::string limit = std::to_string(kMaxJsonDepth);
            throw input_error(
                file + ":" + std::to_string(line) + ":" + std::to_string(i - line_start + 1),
                "JSON nested deeper than " + limit + " levels",
                "at most " + limit + " nested arrays and objects",
                "more at byte " + std::to_string(byte_base + i));
        }
    }
}

json parse_json(const std::string& text, const std::string& file) {
    check_json_depth(text, file);
    try {
        return json::parse(text, DuplicateKeyCheck(file));
    } catch (const json::parse_error& e) {
        // what() reads "[json.exception.parse_error.101] parse error at line L, column C: detail".
        const std::string msg = e.what();
        int line = 0, column = 0;
        const size_t at = msg.find("at line ");
        if (at != std::string::npos)
            std::sscanf(msg.c_str() + at, "at line %d, column %d", &line, &column);
        const size_t colon = msg.find(": ", at == std::string::npos ? 0 : at);
        const std::string detail = colon == std::string::npos ? msg : msg.substr(colon + 2);
        throw input_error(file + ":" + std::to_string(line) + ":" + std::to_string(column),
                          "malformed JSON: " + detail);
    } catch (const json::out_of_range& e) {
        // Number overflow ("1e999") carries no position: find the literal to give one.
        const std::string msg = e.what();
        const size_t open = msg.find('\''), close = msg.rfind('\'');
        std::string where = file;
        std::string literal;
        if (open != std::string::npos && close > open) {
            literal = msg.substr(open + 1, close - open - 1);
            const size_t pos = text.find(literal);
            if (pos != std::string::npos) {
                const size_t line_start = text.rfind('\n', pos);
                const size_t line =
                    1 + size_t(std::count(text.begin(), text.begin() + long(pos), '\n'));
                const size_t column =
                    pos - (line_start == std::string::npos ? 0 : line_start + 1) + 1;
                where += ":" + std::to_string(line) + ":" + std::to_string(column);
            }
        }
        throw input_error(where, "number out of range", "a finite number", literal);
    }
}

}  // namespace orbitrace::json_input
