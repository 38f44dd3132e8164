// The command line's numbers, read and checked in the input layer like the config's: each
// option has one rule, and a bad value throws ConfigError("--option", value, rule), which the
// CLI reports as invalid input (exit 2). main.cpp only calls these.
#pragma once

#include <string>

#include "boostdesign/config.hpp"

namespace boostdesign::cli_input {

// Most sweep worker processes -j may ask for (each is a fork of the whole process).
inline constexpr unsigned kMaxJobs = 1024;

double t_end_s(const std::string& text);                // --t-end: finite, > 0 (s)
unsigned seed(const std::string& text);                 // --seed: integer 0 … 2^32 - 1
int decimation(const std::string& text);                // --decimation: integer 1 … 2^31 - 1
double output_period_s(const std::string& text);        // --output-period: finite, > 0 (s)
unsigned jobs(const std::string& text);                 // -j: integer 1 … kMaxJobs
double irradiance_time_scale(const std::string& text);  // --irradiance-time-scale: finite, > 0
SimEngine engine(const std::string& text);              // --engine: fixed-step, event-located or exact
// --vin, --iload of export spice: a finite number (the design box is checked by export_spice).
double operating_value(const char* option, const std::string& text);

}  // namespace boostdesign::cli_input
