// Whole synth of the paper config in-process (issue 2 target: under 5 ms, ᾱ included):
// config parsing, synthesize (ᾱ, Ipopt, NLopt cross-check, sliding poles, estimator,
// hysteresis schedule), report.json and the generated C headers.
// Run: boostdesign_bench --benchmark_filter=Synth
#include <benchmark/benchmark.h>

#include "boostdesign/codegen.hpp"
#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/report.hpp"
#include "io.hpp"

namespace {

using namespace boostdesign;

const std::string& paper_text() {
  static const std::string text = read_file(BOOSTDESIGN_SOURCE_DIR "/configs/paper.json");
  return text;
}

void BM_SynthPaperDesignOnly(benchmark::State& state) {
  const Config cfg = parse_config(nlohmann::json::parse(paper_text()));
  for (auto _ : state) benchmark::DoNotOptimize(synthesize(cfg));
}
BENCHMARK(BM_SynthPaperDesignOnly)->Unit(benchmark::kMillisecond);

void BM_SynthPaperWithOutputs(benchmark::State& state) {
  for (auto _ : state) {
    const Config cfg = parse_config(nlohmann::json::parse(paper_text()));
    const DesignResult r = synthesize(cfg);
    std::string bytes = design_report(r).dump(2);
    bytes += params_header(r.design, cfg.firmware.precision);
    bytes += controller_header(r.design, cfg.firmware.precision);
    benchmark::DoNotOptimize(bytes);
  }
}
BENCHMARK(BM_SynthPaperWithOutputs)->Unit(benchmark::kMillisecond);

}  // namespace
