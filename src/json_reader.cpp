// The input reader's limits and strict JSON (json_reader.hpp). The DOM is built by a SAX
// handler rather than json::parse so that every rule is checked while parsing, with the JSON
// path at hand: nlohmann's parser is iterative, and refusing depth > kMaxJsonDepth here keeps
// every recursive function that later walks the value (copy, dump, ==) bounded.
#include "json_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <vector>

namespace boostdesign::input {

void fail(const std::string& path, const std::string& value, const std::string& rule) {
  throw ConfigError(path, value, rule);
}

std::string join(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

namespace {

const std::string kSizeRule = "is larger than 16 MiB, the limit for an input file";

const char* file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

// Closes the descriptor on every exit path.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::string read_input_file(const std::string& path, const std::string& kind) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    fail(path, "", "cannot open " + kind + ": " + std::strerror(errno));
  // A device is refused before it is opened (opening some has side effects); a pipe is read.
  if (!S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode))
    fail(path, "", std::string("is ") + file_kind(st.st_mode) + ", not " +
                       (kind.find_first_of("aeiou") == 0 ? "an " : "a ") + kind);
  if (S_ISREG(st.st_mode) && static_cast<std::uintmax_t>(st.st_size) > kMaxInputBytes)
    fail(path, "", kSizeRule);
  const Fd f{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (f.fd < 0) fail(path, "", "cannot open " + kind + ": " + std::strerror(errno));
  std::string text;
  std::vector<char> buf(1 << 16);
  while (true) {
    const ssize_t n = ::read(f.fd, buf.data(), buf.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail(path, "", "cannot read " + kind + ": " + std::strerror(errno));
    if (n == 0) break;
    text.append(buf.data(), static_cast<std::size_t>(n));
    if (text.size() > kMaxInputBytes) fail(path, "", kSizeRule);  // a file that grew, or a pipe
  }
  return text;
}

bool read_line(std::istream& in, std::string& line, const std::string& source) {
  line.clear();
  std::istream::sentry ok(in, true);
  if (!ok) return false;
  std::streambuf* sb = in.rdbuf();
  while (true) {
    const auto c = sb->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      if (line.empty()) in.setstate(std::ios::failbit);
      return !line.empty();
    }
    if (c == '\n') return true;
    line.push_back(static_cast<char>(c));
    if (line.size() > kMaxInputBytes)
      fail(source, "", "has a line longer than 16 MiB, the limit for an input line");
  }
}

namespace {

// "line L, column C" of the byte before `byte` (1-based, as nlohmann's parse_error counts).
std::string position_text(const std::string& text, std::size_t byte) {
  const std::size_t offset = std::min<std::size_t>(byte > 0 ? byte - 1 : 0, text.size());
  const std::string_view before(text.data(), offset);
  const auto line = 1 + std::count(before.begin(), before.end(), '\n');
  const std::size_t newline = before.rfind('\n');
  const std::size_t column = offset - (newline == std::string_view::npos ? 0 : newline + 1) + 1;
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// nlohmann's message without its "[json.exception...] parse error at ...:" prefix.
std::string parse_error_detail(const std::string& what) {
  const std::size_t at = what.find("parse error");
  const std::size_t colon = what.find(": ", at == std::string::npos ? 0 : at);
  return colon == std::string::npos ? what : what.substr(colon + 2);
}

template <class Json>
class StrictSax final : public nlohmann::json_sax<Json> {
 public:
  using number_integer_t = typename Json::number_integer_t;
  using number_unsigned_t = typename Json::number_unsigned_t;
  using number_float_t = typename Json::number_float_t;
  using string_t = typename Json::string_t;
  using binary_t = typename Json::binary_t;

  StrictSax(Json& root, const std::string& text, const std::string& source)
      : root_(root), text_(text), source_(source) {}

  bool null() override { return value(Json(nullptr)); }
  bool boolean(bool v) override { return value(Json(v)); }
  bool number_integer(number_integer_t v) override { return value(Json(v)); }
  bool number_unsigned(number_unsigned_t v) override { return value(Json(v)); }
  bool number_float(number_float_t v, const string_t&) override { return value(Json(v)); }
  bool string(string_t& v) override { return value(Json(std::move(v))); }
  bool binary(binary_t&) override { return value(Json(nullptr)); }  // not produced by text JSON

  bool start_object(std::size_t) override { return open(Json::object()); }
  bool start_array(std::size_t) override { return open(Json::array()); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }

  bool key(string_t& k) override {
    Level& top = levels_.back();
    if (top.node->contains(k))
      fail(join(path(), k), "", "duplicate key: each key may appear once in an object");
    top.key = k;
    top.slot = &(*top.node)[k];
    return true;
  }

  bool parse_error(std::size_t position, const std::string& token,
                   const nlohmann::detail::exception& e) override {
    if (e.id == 406)  // a number beyond the double range: the value being read names it
      fail(child_path(), token, "must be a finite number (beyond the double range, |x| < 1.8e308)");
    fail(source_, "", position_text(text_, position) + ": malformed JSON: " + parse_error_detail(e.what()));
  }

 private:
  struct Level {
    Json* node;
    std::string key;       // objects: the key being read
    Json* slot = nullptr;  // objects: where its value goes
  };

  // Path of the container at depth `n` (levels_[0 .. n-1] entered).
  std::string path_to(std::size_t n) const {
    std::string p;
    for (std::size_t i = 0; i < n; ++i) {
      const Level& l = levels_[i];
      if (l.node->is_object()) {
        p = join(p, l.key);
      } else {
        // The open child is the last element; a value not yet stored is at size().
        const std::size_t index = l.node->size() - (i + 1 < levels_.size() ? 1 : 0);
        p += "[" + std::to_string(index) + "]";
      }
    }
    return p;
  }
  // The innermost open container.
  std::string path() const { return path_to(levels_.size() - 1); }
  // The value about to be read.
  std::string child_path() const { return levels_.empty() ? "" : path_to(levels_.size()); }

  Json* store(Json&& v) {
    if (levels_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Level& top = levels_.back();
    if (top.node->is_array()) {
      top.node->push_back(std::move(v));
      return &top.node->back();
    }
    *top.slot = std::move(v);
    return top.slot;
  }

  bool value(Json&& v) {
    store(std::move(v));
    return true;
  }

  bool open(Json&& container) {
    if (levels_.size() >= static_cast<std::size_t>(kMaxJsonDepth))
      fail(child_path(), "",
           "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels of arrays and objects");
    Json* node = store(std::move(container));
    levels_.push_back({node, {}, nullptr});
    return true;
  }

  bool close() {
    levels_.pop_back();
    return true;
  }

  Json& root_;
  const std::string& text_;
  const std::string& source_;
  std::vector<Level> levels_;
};

template <class Json>
Json parse_strict(const std::string& text, const std::string& source) {
  if (text.size() > kMaxInputBytes) fail(source, "", kSizeRule);
  // nlohmann reads a NUL as the end of input, so "{} \0junk" would pass: refuse any NUL.
  const std::size_t nul = text.find('\0');
  if (nul != std::string::npos)
    fail(source, "", position_text(text, nul + 1) + ": malformed JSON: a NUL byte (JSON text has none)");
  Json root;
  StrictSax<Json> sax(root, text, source);
  Json::sax_parse(text, &sax, nlohmann::json::input_format_t::json, true);
  return root;
}

}  // namespace

nlohmann::json parse_json(const std::string& text, const std::string& source) {
  return parse_strict<nlohmann::json>(text, source);
}

nlohmann::ordered_json parse_ordered_json(const std::string& text, const std::string& source) {
  return parse_strict<nlohmann::ordered_json>(text, source);
}

const char* type_name(nlohmann::json::value_t type) {
  using T = nlohmann::json::value_t;
  switch (type) {
    case T::null: return "null";
    case T::object: return "an object";
    case T::array: return "an array";
    case T::string: return "a string";
    case T::boolean: return "a boolean";
    case T::binary: return "binary data";
    case T::discarded: return "a discarded value";
    default: return "a number";
  }
}

namespace {

// Case-insensitive Levenshtein distance, for "did you mean".
std::size_t edit_distance(std::string_view a, std::string_view b) {
  auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; };
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const std::size_t substitution = diagonal + (lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1);
      row[j] = std::min({above + 1, row[j - 1] + 1, substitution});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string closest(std::string_view word, const std::vector<std::string_view>& candidates) {
  // At most 2 edits and at most half the length; a long word is no typo of a key.
  if (word.size() > 64) return {};
  std::string best;
  std::size_t best_distance = 3;
  for (std::string_view c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_distance && 2 * d <= std::max(word.size(), c.size())) {
      best_distance = d;
      best = std::string(c);
    }
  }
  return best;
}

}  // namespace boostdesign::input
