// Rules of the numeric command-line options (cli_input.hpp) and of --shard (sweep.hpp).
#include "cli_input.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <system_error>

#include "boostdesign/config.hpp"
#include "boostdesign/sweep.hpp"

namespace boostdesign {

namespace {

// The value as typed, quoted so that an empty or blank one is visible.
std::string quoted(const std::string& text) { return "\"" + text + "\""; }

// A whole decimal number as std::from_chars reads it ("1e-3", "0.4"); nothing else.
double real_or_fail(const char* option, const std::string& text, const std::string& rule) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end || !std::isfinite(v))
    throw ConfigError(option, quoted(text), rule);
  return v;
}

// Decimal digits only: no sign, no fraction, no exponent, within [lo, hi].
std::uint64_t integer_or_fail(const char* option, const std::string& text, std::uint64_t lo,
                              std::uint64_t hi) {
  const std::string rule = "must be an integer from " + std::to_string(lo) + " to " + std::to_string(hi);
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || text[0] < '0' || text[0] > '9' || r.ec != std::errc() || r.ptr != end || v < lo ||
      v > hi)
    throw ConfigError(option, quoted(text), rule);
  return v;
}

// A duration in seconds: finite and > 0.
double positive_seconds(const char* option, const std::string& text) {
  const std::string rule = "must be a finite number of seconds > 0";
  const double v = real_or_fail(option, text, rule);
  if (!(v > 0.0)) throw ConfigError(option, quoted(text), rule);
  return v;
}

}  // namespace

namespace cli_input {

double t_end_s(const std::string& text) { return positive_seconds("--t-end", text); }

double output_period_s(const std::string& text) { return positive_seconds("--output-period", text); }

unsigned seed(const std::string& text) {
  return static_cast<unsigned>(
      integer_or_fail("--seed", text, 0, std::numeric_limits<std::uint32_t>::max()));
}

int decimation(const std::string& text) {
  return static_cast<int>(
      integer_or_fail("--decimation", text, 1, static_cast<std::uint64_t>(std::numeric_limits<int>::max())));
}

unsigned jobs(const std::string& text) {
  return static_cast<unsigned>(integer_or_fail("--jobs", text, 1, kMaxJobs));
}

double irradiance_time_scale(const std::string& text) {
  const std::string rule = "must be a finite number > 0 (1e-3 plays 400 s of weather in 0.4 s)";
  const double v = real_or_fail("--irradiance-time-scale", text, rule);
  if (!(v > 0.0)) throw ConfigError("--irradiance-time-scale", quoted(text), rule);
  return v;
}

SimEngine engine(const std::string& text) {
  for (const SimEngine e : {SimEngine::FixedStep, SimEngine::EventLocated, SimEngine::Exact})
    if (text == to_string(e)) return e;
  throw ConfigError("--engine", quoted(text), "must be one of \"fixed-step\", \"event-located\", \"exact\"");
}

double operating_value(const char* option, const std::string& text) {
  return real_or_fail(option, text, "must be a finite number (in the design box)");
}

}  // namespace cli_input

void parse_shard(const std::string& text, unsigned& shard_index, unsigned& shard_count) {
  const std::string rule = "must be K/N with integers 1 \u2264 K \u2264 N \u2264 " +
                           std::to_string(kMaxShards) + ", e.g. 2/4";
  const std::size_t slash = text.find('/');
  auto part = [&](const std::string& s) {
    std::uint64_t v = 0;
    const char* end = s.data() + s.size();
    const auto r = std::from_chars(s.data(), end, v);
    if (s.empty() || s[0] < '0' || s[0] > '9' || r.ec != std::errc() || r.ptr != end)
      throw ConfigError("--shard", quoted(text), rule);
    return v;
  };
  if (slash == std::string::npos) throw ConfigError("--shard", quoted(text), rule);
  const std::uint64_t k = part(text.substr(0, slash));
  const std::uint64_t n = part(text.substr(slash + 1));
  if (k < 1 || k > n || n > kMaxShards) throw ConfigError("--shard", quoted(text), rule);
  shard_index = static_cast<unsigned>(k);
  shard_count = static_cast<unsigned>(n);
}

}  // namespace boostdesign
