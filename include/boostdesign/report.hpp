// report.json: the design's figures with stable keys (README "report.json").
#pragma once

#include <nlohmann/json.hpp>

#include "boostdesign/design.hpp"

namespace boostdesign {

struct ReportOptions {
  // Wall-clock solver times break byte-identical outputs, so they are written only on request.
  bool include_timings = false;
};

nlohmann::json design_report(const DesignResult& result, const ReportOptions& options = {});

// Human summary for the terminal (σ* range, x*, P and its margins, ᾱ, κ, θ, h, fs).
std::string design_summary(const DesignResult& result);

const char* to_string(DesignStatus s);

}  // namespace boostdesign
