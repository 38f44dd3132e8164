// The generated C checked as its users will build it (STYLE.md item 9): a separate consumer
// compiled with the host C and C++ compilers under strict warnings, both scalar types, linked
// from two translation units and run; the Cortex-M4F cross-compiler with the size of the step
// function and a check that the float build calls no library routine; cppcheck and its MISRA
// add-on.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <regex>
#include <set>
#include <tuple>

#include "codegen/support.hpp"
#include "cycle_model.hpp"

using namespace boostdesign;
using namespace boostdesign::testing;

namespace {

const char* const kArmFlags = "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2";

// A tool that the test needs: missing fails the test unless the named variable allows a skip.
bool require_tool(const std::string& tool, const char* allow_env) {
  if (on_path(tool)) return true;
  if (std::getenv(allow_env) != nullptr) return false;
  ADD_FAILURE() << tool << " is not on PATH (the setup script installs it); set " << allow_env
                << "=1 to skip this test deliberately";
  return false;
}

struct Size {
  long text = -1, data = -1, bss = -1;
};
// Parses the Berkeley-format output of `size`: "text data bss dec hex filename".
Size parse_size(const std::string& out) {
  std::istringstream in(out);
  std::string line;
  std::getline(in, line);  // header
  Size s;
  in >> s.text >> s.data >> s.bss;
  return s;
}

}  // namespace

TEST(CodegenCompile, HostConsumerAsCAndCxxWithStrictWarnings) {
  struct Lang {
    const char* compiler;
    const char* lang;
    const char* std;
    bool c;
  };
  const Lang all[] = {{BOOSTDESIGN_C_COMPILER, "c", "c99", true},
                      {BOOSTDESIGN_C_COMPILER, "c", "c11", true},
                      {BOOSTDESIGN_CXX_COMPILER, "c++", "c++11", false},
                      {BOOSTDESIGN_CXX_COMPILER, "c++", "c++14", false},
                      {BOOSTDESIGN_CXX_COMPILER, "c++", "c++17", false}};
  const std::vector<std::string> configs = variant_configs();
  for (size_t v = 0; v < configs.size(); ++v) {
    const Design& d = design_from_json(configs[v]);
    // The paper design gets the full matrix; the other variants (which change the emitted code,
    // not the language features it uses) C99, C++11 and C++17 with the header's default type.
    const bool full = v == 0;
    for (const Precision header : {Precision::Float, Precision::Double}) {
      TempDir dir("host");
      write_consumer(d, header, dir.path());
      std::vector<std::string> type_settings = {""};
      if (full) type_settings.push_back(precision_override(header == Precision::Float ? Precision::Double : Precision::Float));
      for (const std::string& type_flags : type_settings) {
        for (const Lang& l : all) {
          const std::string std_name = l.std;
          if (!full && std_name != "c99" && std_name != "c++11" && std_name != "c++17") continue;
          const std::string base = std::string("'") + l.compiler + "' -x " + l.lang + " -std=" + l.std + " " +
                                   strict_flags(l.c) + " -O2 " + type_flags + " -I'" + dir.path() + "' ";
          const std::string what = d.config.name + " header " + precision_name(header) + " " + type_flags + " " + l.std;
          const CommandResult build = run_command(base + "'" + dir.file("consumer_main.c") + "' '" +
                                                      dir.file("consumer_second.c") + "' -o '" + dir.file("consumer") + "'",
                                                  dir.path());
          ASSERT_EQ(build.exit_code, 0) << what << "\n" << build.output;
          EXPECT_EQ(build.output, "") << what;  // not even a note
          const CommandResult run = run_command("'" + dir.file("consumer") + "'", dir.path());
          EXPECT_EQ(run.exit_code, 0) << what << "\n" << run.output;
          const CommandResult example =
              run_command(base + "-c '" + dir.file(kExampleMainName) + "' -o '" + dir.file("example.o") + "'", dir.path());
          ASSERT_EQ(example.exit_code, 0) << what << "\n" << example.output;
          EXPECT_EQ(example.output, "") << what;
        }
      }
    }
  }
}

TEST(CodegenCompile, RefusesFastMathAndAHalfSpecifiedScalarType) {
  const Design& d = design_from_config("paper.json");
  TempDir dir("refuse");
  write_consumer(d, Precision::Float, dir.path());
  const std::string cc = std::string("'") + BOOSTDESIGN_C_COMPILER + "' -std=c99 -I'" + dir.path() + "' -c '" +
                         dir.file("consumer_second.c") + "' -o '" + dir.file("x.o") + "' ";
  // Compensated summation needs IEEE arithmetic.
  const CommandResult fast = run_command(cc + "-O2 -ffast-math", dir.path());
  EXPECT_NE(fast.exit_code, 0);
  EXPECT_NE(fast.output.find("do not compile with -ffast-math"), std::string::npos) << fast.output;
  // BD_REAL without BD_REAL_IS_FLOAT would give the literals the wrong suffix.
  const CommandResult half = run_command(cc + "-DBD_REAL=double", dir.path());
  EXPECT_NE(half.exit_code, 0);
  EXPECT_NE(half.output.find("define BD_REAL_IS_FLOAT"), std::string::npos) << half.output;
  const CommandResult other_half = run_command(cc + "-DBD_REAL_IS_FLOAT=0", dir.path());
  EXPECT_NE(other_half.exit_code, 0);
  EXPECT_NE(other_half.output.find("define BD_REAL (float or double)"), std::string::npos) << other_half.output;
  // The control: the same command without either is clean.
  EXPECT_EQ(run_command(cc + "-O2", dir.path()).exit_code, 0);
}

TEST(CodegenCompile, CortexM4FCrossCompileSizeAndNoLibraryCalls) {
  if (!require_tool("arm-none-eabi-gcc", "BOOSTDESIGN_ALLOW_NO_ARM")) GTEST_SKIP() << "arm-none-eabi-gcc absent";
  ASSERT_TRUE(on_path("arm-none-eabi-size") && on_path("arm-none-eabi-nm") && on_path("arm-none-eabi-objdump"));
  for (const char* config : {"paper.json", "polynomial.json"}) {
    const Design& d = design_from_config(config);
    for (const Precision header : {Precision::Float, Precision::Double}) {
      TempDir dir("arm");
      write_consumer(d, header, dir.path());
      const std::string cc = std::string("arm-none-eabi-gcc ") + kArmFlags + " -std=c99 " + strict_flags(true) +
                             " -I'" + dir.path() + "' -c ";
      const std::string what = d.config.name + " " + precision_name(header);
      for (const char* src : {"step_only.c", "example_main.c", "consumer_second.c"}) {
        const CommandResult r = run_command(cc + "'" + dir.file(src) + "' -o '" + dir.file(std::string(src) + ".o") + "'",
                                            dir.path());
        ASSERT_EQ(r.exit_code, 0) << what << " " << src << "\n" << r.output;
        EXPECT_EQ(r.output, "") << what << " " << src;
      }
      const std::string obj = dir.file("step_only.c.o");
      const CommandResult size = run_command("arm-none-eabi-size '" + obj + "'", dir.path());
      ASSERT_EQ(size.exit_code, 0) << size.output;
      const Size s = parse_size(size.output);
      const CommandResult undefined = run_command("arm-none-eabi-nm -u '" + obj + "'", dir.path());
      const CommandResult disasm = run_command("arm-none-eabi-objdump -d '" + obj + "'", dir.path());
      ASSERT_EQ(undefined.exit_code, 0);
      ASSERT_EQ(disasm.exit_code, 0);
      std::cout << "[ size     ] " << what << ": step function object text " << s.text << " B, data " << s.data
                << " B, bss " << s.bss << " B\n";
      RecordProperty(d.config.name + "_" + precision_name(header) + "_text_bytes", static_cast<int>(s.text));
      ASSERT_GT(s.text, 0);
      EXPECT_EQ(s.data, 0) << what;  // tables are const (.rodata is counted in text)
      EXPECT_EQ(s.bss, 0) << what;   // no hidden state: everything lives in the caller's struct
      if (header == Precision::Float) {
        // Single-precision FPU only: no soft-float or libm call, no division instruction.
        EXPECT_EQ(undefined.output, "") << what << ": calls " << undefined.output;
        EXPECT_EQ(disasm.output.find("vdiv"), std::string::npos) << what;
        EXPECT_EQ(disasm.output.find("\tbl\t"), std::string::npos) << what;
        EXPECT_EQ(disasm.output.find(".f64"), std::string::npos) << what;
        // Code + tables, measured 1.8-2.2 kB (docs/firmware.md): the sampled estimator keeps two
        // weight tables per mode and completes each update in two compensated halves.
        EXPECT_LT(s.text, 2560) << what;
      } else {
        // No double FPU on the M4F: double builds use the EABI soft-float routines (and only those).
        std::istringstream in(undefined.output);
        std::string line;
        while (std::getline(in, line)) EXPECT_NE(line.find("__aeabi_"), std::string::npos) << what << ": " << line;
      }
    }
  }
}

TEST(CodegenCompile, CppcheckCleanAndMisraAddonFindingsAreTheDocumentedOnes) {
  if (!require_tool("cppcheck", "BOOSTDESIGN_ALLOW_NO_CPPCHECK")) GTEST_SKIP() << "cppcheck absent";
  // MISRA C:2012 advisory rules the generated code deviates from on purpose (docs/firmware.md):
  //   8.9  tables at file scope although one function reads them (flat static const data);
  //   20.10 the ## operator in BD_<NAME>_LIT (f-suffixed literals in float builds).
  const std::set<std::string> documented = {"8.9", "20.10"};
  for (const std::string& json : variant_configs()) {
    const Design& d = design_from_json(json);
    TempDir dir("cppcheck");
    write_consumer(d, Precision::Float, dir.path());
    const std::string base = "cppcheck --quiet --std=c99 --language=c -I'" + dir.path() + "' ";
    const CommandResult plain = run_command(
        base + "--enable=warning,style,performance,portability --error-exitcode=1 '" + dir.file(kExampleMainName) + "'",
        dir.path());
    EXPECT_EQ(plain.exit_code, 0) << d.config.name << "\n" << plain.output;
    EXPECT_EQ(plain.output, "") << d.config.name;

    const CommandResult misra = run_command(base + "--addon=misra '" + dir.file(kExampleMainName) + "'", dir.path());
    ASSERT_EQ(misra.exit_code, 0) << misra.output;
    std::set<std::string> rules;
    const std::regex rule("\\[misra-c2012-([0-9.]+)\\]");
    for (auto it = std::sregex_iterator(misra.output.begin(), misra.output.end(), rule); it != std::sregex_iterator();
         ++it)
      rules.insert((*it)[1]);
    // The add-on really ran: the deliberate ## deviation is always reported.
    EXPECT_EQ(rules.count("20.10"), 1u) << "MISRA add-on did not run:\n" << misra.output;
    for (const std::string& r : rules)
      EXPECT_EQ(documented.count(r), 1u) << d.config.name << ": undocumented MISRA C:2012 rule " << r << "\n"
                                         << misra.output;
  }
}

namespace {

// Instructions of each function in `objdump -d` output (literal-pool words excluded), and the
// local functions each one calls.
struct Disassembly {
  std::map<std::string, int> count;
  std::map<std::string, std::set<std::string>> calls;
  // Per function, its instructions in order: (address, mnemonic, operands).
  std::map<std::string, std::vector<std::tuple<unsigned long, std::string, std::string>>> code;
};

// The instructions executed along the fall-through path from the entry to the first return:
// conditional branches not taken, unconditional ones followed. GCC lays out the fast path's
// common case (no switch, no block end) as this path; the test prints it beside the static count.
int fall_through_path(const Disassembly& d, const std::string& fn) {
  const auto& code = d.code.at(fn);
  std::map<unsigned long, size_t> at;
  for (size_t i = 0; i < code.size(); ++i) at[std::get<0>(code[i])] = i;
  const std::regex cond_branch(R"(^(b(eq|ne|cs|cc|hs|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le)(\.[nw])?|cbz|cbnz)$)");
  const std::regex jump(R"(^b(\.[nw])?$)");
  int n = 0;
  for (size_t i = 0; i < code.size() && n < 10000;) {
    const auto& [addr, op, args] = code[i];
    ++n;
    if ((op == "pop" && args.find("pc") != std::string::npos) || (op == "bx" && args.find("lr") != std::string::npos)) break;
    if (std::regex_match(op, jump)) {
      const unsigned long target = std::stoul(args, nullptr, 16);
      if (!at.count(target)) break;
      i = at[target];
      continue;
    }
    (void)addr;
    ++i;
  }
  return n;
}
Disassembly parse_disassembly(const std::string& text) {
  Disassembly d;
  std::istringstream in(text);
  std::string line, fn;
  const std::regex head(R"(^[0-9a-f]+ <([A-Za-z0-9_.]+)>:$)");
  const std::regex insn(R"(^\s+[0-9a-f]+:\t[0-9a-f ]+\t(\S+)\s*(.*)$)");
  const std::regex target(R"(<([A-Za-z0-9_.]+)>)");
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_match(line, m, head)) {
      fn = m[1];
      d.count[fn] = 0;
      continue;
    }
    if (fn.empty() || !std::regex_match(line, m, insn)) continue;
    const std::string op = m[1];
    if (op.rfind(".word", 0) == 0 || op.rfind(".short", 0) == 0) continue;
    ++d.count[fn];
    d.code[fn].emplace_back(std::stoul(line, nullptr, 16), op, m[2]);
    std::smatch t;
    const std::string rest = m[2];
    if (op == "bl" && std::regex_search(rest, t, target)) d.calls[fn].insert(t[1]);
  }
  return d;
}

}  // namespace

// The cycle model against the Cortex-M4F disassembly (issue 13): the instructions of step_fast
// (common path: the function itself, its rare parts being out of line), of each rare part, and of
// step_slow (with the local functions it calls) within kCycleModelMargin of the model's
// instruction counts; the paper's fast path at most 40 instructions; the float build calls no
// library routine (no undefined symbol, every bl a local function) and has no division.
TEST(CodegenCompile, CycleModelAgainstTheCortexM4FDisassembly) {
  if (!require_tool("arm-none-eabi-gcc", "BOOSTDESIGN_ALLOW_NO_ARM")) GTEST_SKIP() << "arm-none-eabi-gcc absent";
  constexpr double kCycleModelMargin = 0.25;
  for (const char* config : {"configs/paper.json", "tests/codegen/configs/paper_n10.json", "configs/polynomial.json",
                             "tests/codegen/configs/led_n100.json"}) {
    const Design& d = design_from_json(slurp(source_path(config)));
    const std::string what = d.config.name;
    TempDir dir("cycles");
    write_consumer(d, Precision::Float, dir.path());
    const std::string obj = dir.file("split_only.o");
    const CommandResult cc = run_command(std::string("arm-none-eabi-gcc ") + kArmFlags + " -std=c99 " + strict_flags(true) +
                                             " -I'" + dir.path() + "' -c '" + dir.file("split_only.c") + "' -o '" + obj + "'",
                                         dir.path());
    ASSERT_EQ(cc.exit_code, 0) << what << "\n" << cc.output;
    const CommandResult undefined = run_command("arm-none-eabi-nm -u '" + obj + "'", dir.path());
    const CommandResult disasm = run_command("arm-none-eabi-objdump -d '" + obj + "'", dir.path());
    ASSERT_EQ(disasm.exit_code, 0);
    EXPECT_EQ(undefined.output, "") << what << ": calls " << undefined.output;
    EXPECT_EQ(disasm.output.find("vdiv"), std::string::npos) << what;
    EXPECT_EQ(disasm.output.find(".f64"), std::string::npos) << what;
    const Disassembly dis = parse_disassembly(disasm.output);
    for (const auto& [fn, callees] : dis.calls)
      for (const std::string& c : callees) EXPECT_TRUE(dis.count.count(c)) << what << ": " << fn << " calls " << c;
    const std::string p = "bd_" + c_identifier(d.config.name);
    auto count = [&](const std::string& fn) {
      const auto it = dis.count.find(fn);
      return it == dis.count.end() ? -1 : it->second;
    };
    // step_slow with the local functions it calls (publish, the lookup, if not inlined).
    int slow = count("dut_step_slow_extern");
    if (dis.calls.count("dut_step_slow_extern"))
      for (const std::string& c : dis.calls.at("dut_step_slow_extern")) slow += count(c);
    const CycleBudget b = cycle_budget(d);
    const struct {
      const char* path;
      int measured;
      double model;
    } paths[] = {{"fast (common path)", fall_through_path(dis, "dut_step_fast_extern"), b.fast.instructions()},
                 {"on_switch", count(p + "_on_switch"), b.fast_switch.instructions()},
                 {"block_end", count(p + "_block_end"), b.fast_block.instructions()},
                 {"slow", slow, b.slow.instructions()}};
    for (const auto& x : paths) {
      std::printf("[ cycles   ] %s %s: %d instructions in the Cortex-M4F object, model %.0f (%+.1f %%)\n", what.c_str(),
                  x.path, x.measured, x.model, 100.0 * (x.measured / x.model - 1.0));
      ASSERT_GT(x.measured, 0) << what << " " << x.path;
      EXPECT_LE(std::fabs(x.measured - x.model), kCycleModelMargin * x.model) << what << " " << x.path;
    }
    const CoreTiming& m4 = core_timing(Core::CortexM4F);
    std::printf("[ cycles   ] %s: Cortex-M4F fast %.1f, slow %.1f cycles; Cortex-M7 fast %.1f, slow %.1f; C28x fast %.1f, slow %.1f\n",
                what.c_str(), b.fast_cycles(m4, d.fs_target_Hz), b.slow_cycles(m4),
                b.fast_cycles(core_timing(Core::CortexM7), d.fs_target_Hz), b.slow_cycles(core_timing(Core::CortexM7)),
                b.fast_cycles(core_timing(Core::C28x), d.fs_target_Hz), b.slow_cycles(core_timing(Core::C28x)));
    std::printf("[ cycles   ] %s fast: %d instructions in the function (with the call sequences of its rare parts)\n",
                what.c_str(), count("dut_step_fast_extern"));
    if (d.config.name == "paper") {
      EXPECT_LE(fall_through_path(dis, "dut_step_fast_extern"), 40) << "the issue's bound";
    }
  }
}
