// The one JSON reader of every input file (config, sweep file, shard manifest and rows,
// irradiance CSV bytes): the limits, the strict syntax rules and the "path = value: rule"
// helpers that the config, sweep and scenario readers share (issue 11). Private: not a
// library user's header.
#pragma once

#include <cstddef>
#include <initializer_list>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "boostdesign/config.hpp"

namespace boostdesign::input {

// One size limit for every input file, and for each line of a streamed one (results.jsonl):
// the largest shipped input is a few KB, so 16 MiB is a typo or a device, never a config.
inline constexpr std::size_t kMaxInputBytes = std::size_t{16} << 20;
// One nesting limit for every JSON value (a config is 4 levels deep; a custom scenario 5).
// Checked while parsing, before any recursive code (copy, dump, compare) sees the value.
inline constexpr int kMaxJsonDepth = 64;

[[noreturn]] void fail(const std::string& path, const std::string& value, const std::string& rule);

// "a.b" from "a" and "b"; the root path is "".
std::string join(const std::string& path, std::string_view key);

// Reads a whole input file. `kind` names it in messages ("config file", "sweep file").
// Regular files and pipes (`<(...)`) are read up to kMaxInputBytes; directories, devices
// and sockets are refused unread. Throws ConfigError(path, "", rule).
std::string read_input_file(const std::string& path, const std::string& kind);

// One line of a streamed input (no '\n'; a trailing '\r' is kept). False at end of input.
// A line longer than kMaxInputBytes throws ConfigError(source, "", rule).
bool read_line(std::istream& in, std::string& line, const std::string& source);

// Strict JSON: one value, nothing after it but whitespace (no NUL), no duplicate key in an
// object, every number within the double range, nesting at most kMaxJsonDepth, text at
// most kMaxInputBytes. Syntax errors throw ConfigError(source, "", "line L, column C:
// malformed JSON: ..."); the others name the JSON path of the offending value.
nlohmann::json parse_json(const std::string& text, const std::string& source);
nlohmann::ordered_json parse_ordered_json(const std::string& text, const std::string& source);

// "a number", "an object", ... for messages.
const char* type_name(nlohmann::json::value_t type);

// The closest of `candidates` when it is plausibly a typo of `word`.
std::string closest(std::string_view word, const std::vector<std::string_view>& candidates);

// Every key of `obj` must be one of `keys`; else "path.key = value: unknown key (did you
// mean ...?); allowed here: ...".
template <class Json>
void check_known_keys(const Json& obj, const std::string& path,
                      std::initializer_list<std::string_view> keys) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool known = false;
    for (std::string_view k : keys) known = known || k == it.key();
    if (known) continue;
    std::string rule = "unknown key";
    const std::string guess = closest(it.key(), keys);
    if (!guess.empty()) rule += " (did you mean " + join(path, guess) + "?)";
    rule += "; allowed here: ";
    for (std::string_view k : keys) rule += (k == *keys.begin() ? "" : ", ") + std::string(k);
    fail(join(path, it.key()), json_excerpt(it.value()), rule);
  }
}

}  // namespace boostdesign::input
