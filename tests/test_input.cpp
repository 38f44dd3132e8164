// The input layer (issue 11): the strict JSON reader's limits and rules, applied to configs,
// sweep files and shard rows; the L/C ranges, the scenario rules at load, irradiance CSVs and
// the CLI's numbers. Each case asserts the path, the value and the rule of its one message.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/sweep.hpp"
#include "cli_input.hpp"
#include "cli_runner.hpp"
#include "controller.hpp"
#include "json_reader.hpp"

namespace bd = boostdesign;
using nlohmann::json;
using nlohmann::ordered_json;

namespace {

std::string paper_text() { return bd::testing::slurp(bd::testing::source_dir() + "/configs/paper.json"); }
json paper_json() { return json::parse(paper_text()); }

// The ConfigError's what() of parsing `text` as a config, or "(no error)".
std::string config_error(const std::string& text) {
  try {
    bd::parse_config_text(text, "in.json");
  } catch (const bd::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string deep(int levels, char open, char close) {
  return std::string(static_cast<std::size_t>(levels), open) + std::string(static_cast<std::size_t>(levels), close);
}

// The paper config with one more root key, its value given as raw JSON text.
std::string paper_with_raw(const std::string& key, const std::string& raw) {
  std::string text = paper_text();
  const std::size_t brace = text.find('{');
  return text.insert(brace + 1, "\"" + key + "\": " + raw + ",");
}

}  // namespace

// ---- the JSON reader ------------------------------------------------------------------------

TEST(JsonReader, DeepNestingIsRefusedWithoutRecursion) {
  // 1e5 levels would overflow the stack in any recursive walk; the reader stops at level 65.
  for (const bool arrays : {true, false}) {
    std::string value;
    if (arrays) {
      value = deep(100000, '[', ']');
    } else {
      for (int i = 0; i < 100000; ++i) value += "{\"a\":";
      value += "1" + std::string(100000, '}');
    }
    const std::string msg = config_error("{\"name\": \"x\", \"scenarios\": {\"s\": " + value + "}}");
    EXPECT_NE(msg.find(": nested deeper than 64 levels of arrays and objects"), std::string::npos) << msg.substr(0, 300);
    EXPECT_EQ(msg.rfind("scenarios.s", 0), 0u) << msg.substr(0, 300);
    EXPECT_EQ(msg.find('\n'), std::string::npos);
  }
  // 64 levels are within the limit (the value is then judged by its own rules).
  const std::string at_limit = config_error(paper_with_raw("scenarios", "{\"s\": " + deep(62, '[', ']') + "}"));
  EXPECT_EQ(at_limit.find("nested deeper"), std::string::npos) << at_limit;
  EXPECT_EQ(at_limit.rfind("scenarios.s = [[[[", 0), 0u) << at_limit;
}

TEST(JsonReader, NumbersBeyondTheDoubleRangeNameTheirPath) {
  std::string text = paper_text();
  text.replace(text.find("1e-3"), 4, "1e309");
  EXPECT_EQ(config_error(text),
            "circuit.L = 1e309: must be a finite number (beyond the double range, |x| < 1.8e308)");
  json j = paper_json();
  j["estimator"] = {{"model", "general"}, {"lambda", 4000}, {"A_p", {{0, 0}, {0, 0}}}, {"C_p", {{1, 0}, {0, 1}}}};
  std::string general = j.dump();
  general.replace(general.find("[[0,0],[0,0]]"), 13, "[[0,0],[0,-2e400]]");
  EXPECT_EQ(config_error(general),
            "estimator.A_p[1][1] = -2e400: must be a finite number (beyond the double range, |x| < 1.8e308)");
}

TEST(JsonReader, DuplicateKeysAreRefused) {
  std::string text = paper_text();
  text.replace(text.find("\"C\": 50e-6"), 10, "\"C\": 50e-6, \"C\": 1");
  EXPECT_EQ(config_error(text), "circuit.C: duplicate key: each key may appear once in an object");
  EXPECT_EQ(config_error("{\"name\": \"a\", \"scenarios\": {\"s\": [{\"t\": 0, \"t\": 1}]}}"),
            "scenarios.s[0].t: duplicate key: each key may appear once in an object");
}

TEST(JsonReader, TrailingBytesAndNulAreRefused) {
  const std::string text = paper_text();
  EXPECT_NE(config_error(text + "x").find("in.json: line 12, column 1: malformed JSON: syntax error"),
            std::string::npos)
      << config_error(text + "x");
  EXPECT_NE(config_error(text + "{}").find("malformed JSON: syntax error"), std::string::npos);
  std::string nul = text;
  nul.push_back('\0');
  nul += "junk";
  EXPECT_EQ(config_error(nul), "in.json: line 12, column 1: malformed JSON: a NUL byte (JSON text has none)");
  // A NUL inside the value too (nlohmann would read it as the end of input).
  EXPECT_NE(config_error(std::string("{\"name\": \"a\"\0}", 14)).find("a NUL byte"), std::string::npos);
  EXPECT_EQ(config_error(text + " \n\t\r\n").find("malformed"), std::string::npos);  // whitespace is fine
}

TEST(JsonReader, FilesAreReadWithTheSizeLimitAndDevicesRefused) {
  const std::string dir = bd::testing::fresh_dir("input_files");
  try {
    bd::load_config("/dev/zero");
    FAIL() << "read /dev/zero";
  } catch (const bd::ConfigError& e) {
    EXPECT_STREQ(e.what(), "/dev/zero: is a character device, not a config file");
  }
  const std::string big = dir + "/big.json";
  {
    std::ofstream f(big, std::ios::binary);
    f << paper_text() << std::string((16u << 20) + 1, ' ');
  }
  try {
    bd::load_config(big);
    FAIL() << "read a file above 16 MiB";
  } catch (const bd::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), big + ": is larger than 16 MiB, the limit for an input file");
  }
  // A pipe (as from `<(...)`) is read with the same limit: a small config loads, an endless one stops.
  const std::string fifo = dir + "/fifo.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::thread writer([&] { std::ofstream(fifo, std::ios::binary) << paper_text(); });
  EXPECT_EQ(bd::load_config(fifo).name, "paper");
  writer.join();
  // The reader closes the pipe after 16 MiB: the writer then gets EPIPE instead of SIGPIPE.
  const auto previous = std::signal(SIGPIPE, SIG_IGN);
  std::thread endless([&] {
    std::ofstream f(fifo, std::ios::binary);
    const std::string chunk(1 << 16, ' ');
    for (int i = 0; i < 300 && f; ++i) f << chunk;  // 18.75 MiB, more than the reader takes
  });
  try {
    bd::load_config(fifo);
    ADD_FAILURE() << "read a pipe without limit";
  } catch (const bd::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), fifo + ": is larger than 16 MiB, the limit for an input file");
  }
  endless.join();
  std::signal(SIGPIPE, previous);
}

TEST(JsonReader, ReadLineIsBounded) {
  std::istringstream in("a\r\nb\n\nlast");
  std::string line;
  ASSERT_TRUE(bd::input::read_line(in, line, "s"));
  EXPECT_EQ(line, "a\r");
  ASSERT_TRUE(bd::input::read_line(in, line, "s"));
  EXPECT_EQ(line, "b");
  ASSERT_TRUE(bd::input::read_line(in, line, "s"));
  EXPECT_EQ(line, "");
  ASSERT_TRUE(bd::input::read_line(in, line, "s"));
  EXPECT_EQ(line, "last");
  EXPECT_FALSE(bd::input::read_line(in, line, "s"));
  std::istringstream huge(std::string((16u << 20) + 2, 'x'));
  try {
    bd::input::read_line(huge, line, "rows.jsonl");
    FAIL() << "read a line above 16 MiB";
  } catch (const bd::ConfigError& e) {
    EXPECT_STREQ(e.what(), "rows.jsonl: has a line longer than 16 MiB, the limit for an input line");
  }
}

// ---- config rules added by issue 11 ---------------------------------------------------------

TEST(ConfigRanges, InductanceAndCapacitanceOutsideThePhysicalRangeNameTheField) {
  const auto with = [](const char* key, const json& v) {
    json j = paper_json();
    j["circuit"][key] = v;
    return config_error(j.dump());
  };
  EXPECT_EQ(with("L", 1e-12), "circuit.L = 1e-12 H: must be from 1 nH to 1 H (the physical range of a boost inductor)");
  EXPECT_EQ(with("L", 2.0), "circuit.L = 2.0 H: must be from 1 nH to 1 H (the physical range of a boost inductor)");
  EXPECT_EQ(with("L", "5 pH"), "circuit.L = 5 pH: must be from 1 nH to 1 H (the physical range of a boost inductor)");
  EXPECT_EQ(with("C", 1e-12), "circuit.C = 1e-12 F: must be from 1 nF to 10 F (the physical range of an output capacitor)");
  EXPECT_EQ(with("C", 100), "circuit.C = 100 F: must be from 1 nF to 10 F (the physical range of an output capacitor)");
  EXPECT_EQ(with("L", 1e-9), "(no error)");
  EXPECT_EQ(with("L", 1.0), "(no error)");
  EXPECT_EQ(with("C", 1e-9), "(no error)");
  EXPECT_EQ(with("C", 10), "(no error)");
}

TEST(ConfigScenarios, CheckedAtLoadAndBuiltInNamesRefusedInAnyCase) {
  const auto with = [](const json& scenarios) {
    json j = paper_json();
    j["scenarios"] = scenarios;
    return config_error(j.dump());
  };
  EXPECT_EQ(with({{"x", {{"t_end", -1}}}}), "scenarios.x.t_end = -1: must be a positive number (s)");
  EXPECT_EQ(with({{"x", {{"t_end", 0.1}, {"vin", {{{"t", 0}, {"value", -5}}}}}}}),
            "scenarios.x.vin[0].value = -5: must be a positive voltage (V)");
  for (const char* name : {"S2", "s2", "s1", "S3"})
    EXPECT_EQ(with({{name, {{"t_end", 0.1}}}}),
              "scenarios." + std::string(name) + " = \"" + name +
                  "\": a scenario name must be 1 to 32 letters, digits, '_' or '-', and not a built-in "
                  "name (S1, S2, S3 in any case)");
  EXPECT_EQ(with({{"S22", {{"t_end", 0.1}}}}), "(no error)");
  EXPECT_EQ(with("steps"),
            "scenarios = \"steps\": must be an object NAME -> {t_end, estimator, vin, iload}");
}

// The loader's grid limit is the controller's: the largest accepted grid builds a controller.
TEST(ConfigGrid, LargestAcceptedScheduleGridBuildsTheController) {
  static_assert(bd::SwitchingController::kMaxGrid == bd::limits::kMaxGridPoints);
  json j = paper_json();
  // The formula's widths: calibrating 10201 nodes is beyond the calibration's work bound.
  j["hysteresis"] = {{"grid", {{"vin", bd::limits::kMaxGridPoints}, {"iload", bd::limits::kMaxGridPoints}}},
                     {"calibration", "formula"}};
  const bd::DesignResult r = bd::synthesize(bd::parse_config(j));
  ASSERT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  EXPECT_NO_THROW(bd::SwitchingController(r.design, bd::EstimatorForm::Filtered));
  j["hysteresis"]["grid"]["vin"] = bd::limits::kMaxGridPoints + 1;
  EXPECT_EQ(config_error(j.dump()), "hysteresis.grid.vin = 102: must be from 2 to 101");
}

// ---- irradiance CSV -------------------------------------------------------------------------

namespace {
std::string irradiance_error(const std::string& text) {
  const std::string path = bd::testing::fresh_dir("input_irradiance") + "/g.csv";
  std::ofstream(path, std::ios::binary) << text;
  try {
    bd::load_irradiance_csv(path);
  } catch (const bd::ConfigError& e) {
    std::string msg = e.what();
    const std::size_t at = msg.find(path);
    return at == std::string::npos ? msg : msg.replace(at, path.size(), "g.csv");
  }
  return "(no error)";
}
const std::string kBadLine =
    "each line must be 'time in s,irradiance in W/m²' (two numbers); only the first line may be a "
    "header, two names starting with a letter";
}  // namespace

TEST(IrradianceCsv, AMalformedFirstLineIsNotTakenForAHeader) {
  EXPECT_EQ(irradiance_error("0,9OO\n1,900\n"), "irradiance = g.csv line 1: '0,9OO': " + kBadLine);
  EXPECT_EQ(irradiance_error("# c\n\n1O,900\n"), "irradiance = g.csv line 3: '1O,900': " + kBadLine);
  EXPECT_EQ(irradiance_error("t,900\n1,900\n"), "irradiance = g.csv line 1: 't,900': " + kBadLine);
  EXPECT_EQ(irradiance_error("time_s,G_W_m2\n0,900\n"), "(no error)");
  EXPECT_EQ(irradiance_error(" \"t\" , \"G\" \n0,900\n"), "(no error)");
}

TEST(IrradianceCsv, AFileOfOnlyBadLinesNamesTheFirstOne) {
  EXPECT_EQ(irradiance_error("abc\ndef\n"), "irradiance = g.csv line 1: 'abc': " + kBadLine);
  EXPECT_EQ(irradiance_error("t,G\nx,y\n"), "irradiance = g.csv line 2: 'x,y': " + kBadLine);
  EXPECT_EQ(irradiance_error("t,G\n# none\n\n"),
            "irradiance = g.csv (3 lines): holds no data line 'time,irradiance': every line is blank, a "
            "comment or the header");
  try {
    bd::load_irradiance_csv("/dev/zero");
    FAIL() << "read /dev/zero";
  } catch (const bd::ConfigError& e) {
    EXPECT_STREQ(e.what(), "/dev/zero: is a character device, not an irradiance file");
  }
}

// ---- sweep files -----------------------------------------------------------------------------

namespace {
std::string sweep_error(const std::string& text) {
  try {
    bd::parse_sweep(bd::input::parse_ordered_json(text, "s.json"), "", "s.json", "s");
  } catch (const bd::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}
std::string sweep_with(const std::string& rest) { return "{\"base\": " + paper_text() + rest + "}"; }
}  // namespace

TEST(SweepInput, TheReaderRulesApplyToSweepFiles) {
  EXPECT_EQ(sweep_error(sweep_with(", \"grid\": {\"controller.alpha\": [1e309]}")),
            "grid.controller.alpha[0] = 1e309: must be a finite number (beyond the double range, |x| < 1.8e308)");
  EXPECT_EQ(sweep_error(sweep_with(", \"grid\": {}, \"grid\": {}")),
            "grid: duplicate key: each key may appear once in an object");
  EXPECT_NE(sweep_error(sweep_with(", \"grid\": {\"controller.alpha\": " + deep(100000, '[', ']') + "}"))
                .find("grid.controller.alpha[0][0]"),
            std::string::npos);
  EXPECT_NE(sweep_error(sweep_with("") + std::string(1, '\0')).find("a NUL byte"), std::string::npos);
  // A linspace is materialised at load: its count is bounded.
  EXPECT_EQ(sweep_error(sweep_with(", \"grid\": {\"controller.alpha\": {\"linspace\": [1, 2, 1000001]}}")),
            "grid.controller.alpha.linspace[2] = 1000001: must be \u2264 1000000 (values of one axis)");
  // κ's rows come from the estimator-shaping axes only: a huge other axis costs nothing.
  EXPECT_EQ(sweep_error(sweep_with(", \"grid\": {\"estimator.lambda\": {\"linspace\": [1000, 5000, 100000]}, "
                                   "\"controller.alpha\": {\"linspace\": [1, 40, 100000]}}")),
            "(no error)");
}

TEST(SweepInput, ShardRule) {
  unsigned k = 0, n = 0;
  bd::parse_shard("100000/100000", k, n);
  EXPECT_EQ(n, 100000u);
  for (const char* bad : {"", "1/4294967296", "1/100001", "+1/2", " 1/2", "1/2 ", "0x1/2"}) {
    try {
      bd::parse_shard(bad, k, n);
      ADD_FAILURE() << "accepted --shard " << bad;
    } catch (const bd::ConfigError& e) {
      EXPECT_EQ(std::string(e.what()), "--shard = \"" + std::string(bad) +
                                           "\": must be K/N with integers 1 \u2264 K \u2264 N \u2264 100000, e.g. 2/4");
    }
  }
}

// ---- CLI numbers -----------------------------------------------------------------------------

TEST(CliNumbers, EachRuleNamesTheOptionAndTheValue) {
  namespace ci = bd::cli_input;
  const auto error = [](auto f, const std::string& text) {
    try {
      f(text);
    } catch (const bd::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const auto t_end = [](const std::string& s) { return ci::t_end_s(s); };
  for (const char* bad : {"-1", "0", "nan", "inf", "-inf", "1e400", "", "0.1s", "1,5"})
    EXPECT_EQ(error(t_end, bad), "--t-end = \"" + std::string(bad) + "\": must be a finite number of seconds > 0");
  EXPECT_EQ(ci::t_end_s("0.05"), 0.05);
  const auto decimation = [](const std::string& s) { return ci::decimation(s); };
  for (const char* bad : {"-5", "0", "2.5", "1e3", "2147483648", ""})
    EXPECT_EQ(error(decimation, bad), "--decimation = \"" + std::string(bad) + "\": must be an integer from 1 to 2147483647");
  EXPECT_EQ(ci::decimation("2147483647"), 2147483647);
  const auto seed = [](const std::string& s) { return ci::seed(s); };
  for (const char* bad : {"-1", "4294967296", "x"})
    EXPECT_EQ(error(seed, bad), "--seed = \"" + std::string(bad) + "\": must be an integer from 0 to 4294967295");
  EXPECT_EQ(ci::seed("4294967295"), 4294967295u);
  const auto jobs = [](const std::string& s) { return ci::jobs(s); };
  for (const char* bad : {"0", "-2", "1025"})
    EXPECT_EQ(error(jobs, bad), "--jobs = \"" + std::string(bad) + "\": must be an integer from 1 to 1024");
  const auto scale = [](const std::string& s) { return ci::irradiance_time_scale(s); };
  for (const char* bad : {"0", "-1e-3", "nan", "inf"})
    EXPECT_EQ(error(scale, bad), "--irradiance-time-scale = \"" + std::string(bad) +
                                     "\": must be a finite number > 0 (1e-3 plays 400 s of weather in 0.4 s)");
  EXPECT_EQ(ci::irradiance_time_scale("1e-3"), 1e-3);
}
