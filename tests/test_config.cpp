#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "boostdesign/config.hpp"
#include "tolerances.hpp"

using namespace boostdesign;
using json = nlohmann::json;

namespace {

// The issue-2 shape with Table I numbers (DESIGN.md §6), written here independently of
// configs/paper.json.
json paper_json() {
  return json::parse(R"({
    "name": "paper",
    "circuit": {
      "L": 1e-3, "C": 50e-6, "Ro": 10,
      "vin":   {"nominal": 350, "min": 300, "max": 400},
      "iload": {"nominal": 0,   "min": 0,   "max": 20},
      "vo_ref": 450
    },
    "controller": {"alpha": 40, "fs": 200e3},
    "estimator":  {"model": "constant", "lambda": 4000, "gamma": 2.5, "r": 1}
  })");
}

// Only the required keys: everything else comes from the defaults.
json minimal_json() {
  json j = paper_json();
  j["estimator"] = {{"lambda", 4000}};
  return j;
}

constexpr double kPi = 3.14159265358979323846;

bool same_matrix(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && a == b;
}

std::string source_path(const std::string& relative) {
  return std::string(BOOSTDESIGN_SOURCE_DIR) + "/" + relative;
}

// Every field of two configs, exactly (the round trip must not lose a bit).
void expect_same_config(const Config& a, const Config& b) {
  EXPECT_EQ(a.name, b.name);
  const Circuit &ca = a.circuit, &cb = b.circuit;
  EXPECT_EQ(ca.L_H, cb.L_H);
  EXPECT_EQ(ca.C_F, cb.C_F);
  for (auto [ra, rb] : {std::pair{ca.Ro_ohm, cb.Ro_ohm}, std::pair{ca.vin_V, cb.vin_V},
                        std::pair{ca.iload_A, cb.iload_A}}) {
    EXPECT_EQ(ra.nominal, rb.nominal);
    EXPECT_EQ(ra.min, rb.min);
    EXPECT_EQ(ra.max, rb.max);
  }
  EXPECT_EQ(ca.vo_ref_V, cb.vo_ref_V);
  EXPECT_EQ(a.controller.alpha_per_s, b.controller.alpha_per_s);
  EXPECT_EQ(a.controller.fs_Hz, b.controller.fs_Hz);
  const EstimatorSettings &ea = a.estimator, &eb = b.estimator;
  EXPECT_EQ(ea.model, eb.model);
  EXPECT_EQ(ea.order, eb.order);
  EXPECT_TRUE(same_matrix(ea.A_p, eb.A_p)) << ea.A_p << "\nvs\n" << eb.A_p;
  EXPECT_TRUE(same_matrix(ea.C_p, eb.C_p)) << ea.C_p << "\nvs\n" << eb.C_p;
  EXPECT_EQ(ea.lambda_per_s, eb.lambda_per_s);
  EXPECT_EQ(ea.gamma, eb.gamma);
  EXPECT_EQ(ea.r, eb.r);
  EXPECT_EQ(a.lmi.objective, b.lmi.objective);
  EXPECT_EQ(a.lmi.margin_rel, b.lmi.margin_rel);
  EXPECT_EQ(a.hysteresis.grid_vin, b.hysteresis.grid_vin);
  EXPECT_EQ(a.hysteresis.grid_iload, b.hysteresis.grid_iload);
  const SimulationSettings &sa = a.simulation, &sb = b.simulation;
  EXPECT_EQ(sa.Ts_s, sb.Ts_s);
  EXPECT_EQ(sa.controller_period_s, sb.controller_period_s);
  EXPECT_EQ(sa.event_located, sb.event_located);
  EXPECT_EQ(sa.h_scheduled, sb.h_scheduled);
  EXPECT_EQ(sa.has_initial_state, sb.has_initial_state);
  EXPECT_EQ(sa.iL0_A, sb.iL0_A);
  EXPECT_EQ(sa.vo0_V, sb.vo0_V);
  EXPECT_EQ(sa.decimation, sb.decimation);
  EXPECT_EQ(sa.noise.power, sb.noise.power);
  EXPECT_EQ(sa.noise.highpass_Hz, sb.noise.highpass_Hz);
  EXPECT_EQ(sa.noise.seen_by, sb.noise.seen_by);
  EXPECT_EQ(sa.noise.seed, sb.noise.seed);
  EXPECT_EQ(a.validation.vo_tol_rel, b.validation.vo_tol_rel);
  EXPECT_EQ(a.validation.fs_tol_rel, b.validation.fs_tol_rel);
  EXPECT_EQ(a.validation.p_tol_rel, b.validation.p_tol_rel);
  EXPECT_EQ(a.firmware.f_ctrl_Hz, b.firmware.f_ctrl_Hz);
  EXPECT_EQ(a.firmware.precision, b.firmware.precision);
  EXPECT_EQ(a.extra, b.extra);
}

// ---------------------------------------------------------------------------------------
// One test per rule: an edit of the paper config, and the path, value and rule expected.

struct Edit {
  std::string pointer;  // JSON pointer into the paper config
  json value;           // discarded (json::value_t::discarded) removes the key
};
const json kRemove = json(json::value_t::discarded);

struct RuleCase {
  std::string name;
  std::vector<Edit> edits;
  std::string path;   // ConfigError::path(), exact
  std::string value;  // substring of ConfigError::value() ("" when none)
  std::string rule;   // substring of ConfigError::rule()
};

std::ostream& operator<<(std::ostream& os, const RuleCase& c) { return os << c.name; }

json apply(json j, const std::vector<Edit>& edits) {
  for (const Edit& e : edits) {
    const json::json_pointer ptr(e.pointer);
    if (e.value.is_discarded())
      j[ptr.parent_pointer()].erase(ptr.back());
    else
      j[ptr] = e.value;
  }
  return j;
}

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();
const json kGeneral2 = {
    {"model", "general"}, {"A_p", {{0, 0}, {0, 0}}}, {"C_p", {{1, 0}, {0, 1}}}, {"lambda", 4000}};

std::vector<RuleCase> rule_cases() {
  return {
      // name
      {"NameMissing", {{"/name", kRemove}}, "name", "", "required field is missing"},
      {"NameNotIdentifier", {{"/name", "1paper"}}, "name", "\"1paper\"", "must be a C identifier"},
      {"NameWithDash", {{"/name", "pa-per"}}, "name", "\"pa-per\"", "must be a C identifier"},
      {"NameTooLong", {{"/name", std::string(33, 'a')}}, "name", "aaaa", "at most 31 letters"},
      // names whose generated C symbols would be reserved identifiers (__, a leading _)
      {"NameUnderscoreOnly", {{"/name", "_"}}, "name", "\"_\"", "no reserved identifiers"},
      {"NameLeadingUnderscore", {{"/name", "_paper"}}, "name", "\"_paper\"", "no reserved identifiers"},
      {"NameDoubleUnderscore", {{"/name", "a__b"}}, "name", "\"a__b\"", "no reserved identifiers"},
      {"NameTrailingUnderscore", {{"/name", "paper_"}}, "name", "\"paper_\"", "not ending in _"},
      {"NameNotString", {{"/name", 5}}, "name", "5", "not a number"},
      // structure and types
      {"CircuitMissing", {{"/circuit", kRemove}}, "circuit", "", "required section is missing"},
      {"CircuitNotObject",
       {{"/circuit", "abc"}},
       "circuit",
       "\"abc\"",
       "must be an object, not a string"},
      {"ControllerMissing",
       {{"/controller", kRemove}},
       "controller",
       "",
       "required section is missing"},
      {"EstimatorMissing",
       {{"/estimator", kRemove}},
       "estimator",
       "",
       "required section is missing"},
      {"LmiNotObject", {{"/lmi", json::array()}}, "lmi", "[]", "must be an object, not an array"},
      {"BoolWhereNumber", {{"/circuit/C", true}}, "circuit.C", "true", "must be a number in F"},
      {"NullWhereNumber", {{"/circuit/C", nullptr}}, "circuit.C", "null", "not null"},
      {"ObjectWhereNumber", {{"/circuit/L", json::object()}}, "circuit.L", "{}", "not an object"},
      // unknown keys
      {"UnknownRootKeySuggests",
       {{"/circut", 1}},
       "circut",
       "1",
       "unknown key (did you mean circuit?)"},
      {"UnknownKeySuggests",
       {{"/circuit/Lx", 1e-3}},
       "circuit.Lx",
       "0.001",
       "did you mean circuit.L?"},
      {"UnknownKeyCaseSuggests",
       {{"/circuit/vo_Ref", 450}},
       "circuit.vo_Ref",
       "450",
       "did you mean circuit.vo_ref?"},
      {"UnknownEstimatorKey",
       {{"/estimator/lamda", 4000}},
       "estimator.lamda",
       "4000",
       "did you mean estimator.lambda?"},
      {"UnknownKeyNoSuggestion",
       {{"/simulation", {{"foo", 1}}}},
       "simulation.foo",
       "1",
       "unknown key; allowed here: Ts"},
      {"UnknownRangeKey",
       {{"/circuit/vin/nominl", 350}},
       "circuit.vin.nominl",
       "350",
       "did you mean circuit.vin.nominal?"},
      // circuit.ratings (issue 10): optional, each rating positive, vo_max above vo*
      {"RatingsNotObject", {{"/circuit/ratings", 500}}, "circuit.ratings", "500", "must be an object, not a number"},
      {"RatingsUnknownKey",
       {{"/circuit/ratings", {{"vo_mx", 500}}}},
       "circuit.ratings.vo_mx",
       "500",
       "did you mean circuit.ratings.vo_max?"},
      {"RatingVoMaxNegative", {{"/circuit/ratings", {{"vo_max", -500}}}}, "circuit.ratings.vo_max", "-500 V",
       "must be > 0"},
      {"RatingVoMaxZero", {{"/circuit/ratings", {{"vo_max", 0}}}}, "circuit.ratings.vo_max", "0 V", "must be > 0"},
      {"RatingVoMaxWrongType", {{"/circuit/ratings", {{"vo_max", true}}}}, "circuit.ratings.vo_max", "true",
       "must be a number in V"},
      {"RatingVoMaxWrongUnit", {{"/circuit/ratings", {{"vo_max", "500 A"}}}}, "circuit.ratings.vo_max",
       "\"500 A\"", "is not V"},
      {"RatingVoMaxAtVoRef",
       {{"/circuit/ratings", {{"vo_max", 450}}}},
       "circuit.ratings.vo_max",
       "450 V",
       "must be above circuit.vo_ref = 450 V"},
      {"RatingVoMaxBelowVoRef",
       {{"/circuit/ratings", {{"vo_max", "0.4 kV"}}}},
       "circuit.ratings.vo_max",
       "0.4 kV",
       "must be above circuit.vo_ref = 450 V"},
      {"RatingIlMaxNegative", {{"/circuit/ratings", {{"iL_max", -1}}}}, "circuit.ratings.iL_max", "-1 A",
       "must be > 0"},
      {"RatingIlMaxZero", {{"/circuit/ratings", {{"iL_max", 0}}}}, "circuit.ratings.iL_max", "0 A", "must be > 0"},
      {"RatingIlMaxWrongType", {{"/circuit/ratings", {{"iL_max", json::array({150})}}}}, "circuit.ratings.iL_max",
       "[150]", "must be a number in A"},
      // circuit.parasitics (issue 10, docs/plant.md): resistances and v_f ≥ 0, t_dead below a period
      {"ParasiticsNotObject", {{"/circuit/parasitics", 0.1}}, "circuit.parasitics", "0.1",
       "must be an object, not a number"},
      {"ParasiticRLNegative", {{"/circuit/parasitics", {{"r_L", -0.05}}}}, "circuit.parasitics.r_L", "-0.05 \u03a9",
       "must be \u2265 0"},
      {"ParasiticRCNegative", {{"/circuit/parasitics", {{"r_C", "-20 m\u03a9"}}}}, "circuit.parasitics.r_C",
       "-20 m\u03a9", "must be \u2265 0"},
      {"ParasiticRonNegative", {{"/circuit/parasitics", {{"r_on", -1}}}}, "circuit.parasitics.r_on", "-1 \u03a9",
       "must be \u2265 0"},
      {"ParasiticRdNegative", {{"/circuit/parasitics", {{"r_d", -0.01}}}}, "circuit.parasitics.r_d", "-0.01 \u03a9",
       "must be \u2265 0"},
      {"ParasiticVfNegative", {{"/circuit/parasitics", {{"v_f", -0.7}}}}, "circuit.parasitics.v_f", "-0.7 V",
       "must be \u2265 0"},
      {"ParasiticVfWrongUnit", {{"/circuit/parasitics", {{"v_f", "0.7 A"}}}}, "circuit.parasitics.v_f",
       "\"0.7 A\"", "is not V"},
      {"ParasiticRectifierUnknown", {{"/circuit/parasitics", {{"rectifier", "diod"}}}},
       "circuit.parasitics.rectifier", "\"diod\"", "did you mean \"diode\"?"},
      {"ParasiticUnknownKey", {{"/circuit/parasitics", {{"esr", 0.02}}}}, "circuit.parasitics.esr", "0.02",
       "unknown key"},
      {"ParasiticDeadTimeAPeriod", {{"/circuit/parasitics", {{"t_dead", "5 us"}}}}, "circuit.parasitics.t_dead",
       "5e-06 s", "must be below one switching period 1/controller.fs = 5e-06 s"},
      {"ParasiticDeadTimeNegative", {{"/circuit/parasitics", {{"t_dead", -1e-9}}}}, "circuit.parasitics.t_dead",
       "-1e-09 s", "must be \u2265 0"},
      // parasitics as ranges (docs/plant.md "Parasitics given as ranges"): Ro's form and rules, each end ≥ 0
      {"ParasiticRangeMinAboveMax",
       {{"/circuit/parasitics", {{"r_L", {{"nominal", "50 m\u03a9"}, {"min", "60 m\u03a9"}, {"max", "40 m\u03a9"}}}}}},
       "circuit.parasitics.r_L.min",
       "60 m\u03a9",
       "must be \u2264 circuit.parasitics.r_L.max = 40 m\u03a9"},
      {"ParasiticRangeNegativeMin",
       {{"/circuit/parasitics", {{"r_C", {{"nominal", 0.02}, {"min", -0.01}, {"max", 0.03}}}}}},
       "circuit.parasitics.r_C.min",
       "-0.01 \u03a9",
       "must be \u2265 0"},
      {"ParasiticRangeNominalOutside",
       {{"/circuit/parasitics", {{"v_f", {{"nominal", 0.8}, {"min", 0.3}, {"max", 0.5}}}}}},
       "circuit.parasitics.v_f.nominal",
       "0.8 V",
       "must lie within [circuit.parasitics.v_f.min, circuit.parasitics.v_f.max] = [0.3 V, 0.5 V]"},
      {"ParasiticRangeMissingNominal",
       {{"/circuit/parasitics", {{"r_on", {{"min", 0.01}, {"max", 0.03}}}}}},
       "circuit.parasitics.r_on.nominal",
       "",
       "required field is missing"},
      {"ParasiticRangeUnknownKey",
       {{"/circuit/parasitics", {{"r_d", {{"nominal", 0.02}, {"min", 0.01}, {"maximum", 0.03}}}}}},
       "circuit.parasitics.r_d.maximum",
       "0.03",
       "unknown key; allowed here: nominal, min, max"},
      {"ParasiticRangeWrongUnit",
       {{"/circuit/parasitics", {{"r_L", {{"nominal", "50 mV"}, {"min", 0.04}, {"max", 0.06}}}}}},
       "circuit.parasitics.r_L.nominal",
       "\"50 mV\"",
       "is not \u03a9"},
      {"ParasiticDeadTimeWithDiode", {{"/circuit/parasitics", {{"t_dead", "50 ns"}, {"rectifier", "diode"}}}},
       "circuit.parasitics.t_dead", "5e-08 s", "applies to the synchronous rectifier only"},
      // circuit numbers
      {"LMissing",
       {{"/circuit/L", kRemove}},
       "circuit.L",
       "",
       "required field is missing (a number in H)"},
      {"LNegative", {{"/circuit/L", -0.001}}, "circuit.L", "-0.001 H", "must be > 0"},
      {"LZero", {{"/circuit/L", 0}}, "circuit.L", "0 H", "must be > 0"},
      {"LZeroString", {{"/circuit/L", "0 mH"}}, "circuit.L", "0 mH", "must be > 0"},
      {"LWrongUnit", {{"/circuit/L", "1 mF"}}, "circuit.L", "\"1 mF\"", "unit \"mF\" is not H"},
      {"LStringWithoutUnit",
       {{"/circuit/L", "0.001"}},
       "circuit.L",
       "\"0.001\"",
       "missing unit: expected H"},
      {"LNaNString", {{"/circuit/L", "nan"}}, "circuit.L", "\"nan\"", "must be a finite number"},
      {"LInfString",
       {{"/circuit/L", "inf H"}},
       "circuit.L",
       "\"inf H\"",
       "must be a finite number"},
      {"LNaNNumber", {{"/circuit/L", kNaN}}, "circuit.L", "nan H", "must be a finite number"},
      {"LInfNumber", {{"/circuit/L", kInf}}, "circuit.L", "inf H", "must be a finite number"},
      {"CZero", {{"/circuit/C", 0.0}}, "circuit.C", "0.0 F", "must be > 0"},
      {"CWrongUnit", {{"/circuit/C", "50 uH"}}, "circuit.C", "\"50 uH\"", "is not F"},
      {"RoZero", {{"/circuit/Ro", 0}}, "circuit.Ro", "0 \u03a9", "must be > 0"},
      {"RoWrongUnit", {{"/circuit/Ro", "10 V"}}, "circuit.Ro", "\"10 V\"", "is not \u03a9"},
      {"RoRangeMinAboveMax",
       {{"/circuit/Ro", {{"nominal", 10}, {"min", 12}, {"max", 8}}}},
       "circuit.Ro.min",
       "12 \u03a9",
       "must be \u2264 circuit.Ro.max = 8 \u03a9"},
      {"RoRangeNominalOutside",
       {{"/circuit/Ro", {{"nominal", 13}, {"min", 8}, {"max", 12}}}},
       "circuit.Ro.nominal",
       "13 \u03a9",
       "must lie within [circuit.Ro.min, circuit.Ro.max] = [8 \u03a9, 12 \u03a9]"},
      {"RoRangeMinNonPositive",
       {{"/circuit/Ro", {{"nominal", 10}, {"min", -1}, {"max", 12}}}},
       "circuit.Ro.min",
       "-1 \u03a9",
       "must be > 0"},
      {"RoRangeMissingMax",
       {{"/circuit/Ro", {{"nominal", 10}, {"min", 8}}}},
       "circuit.Ro.max",
       "",
       "required field is missing"},
      {"VinMissing", {{"/circuit/vin", kRemove}}, "circuit.vin", "", "required field is missing"},
      {"VinMinAboveMax",
       {{"/circuit/vin/min", 420}, {"/circuit/vin/max", 400}},
       "circuit.vin.min",
       "420 V",
       "must be \u2264 circuit.vin.max = 400 V"},
      {"VinNominalBelowMin",
       {{"/circuit/vin/nominal", 250}},
       "circuit.vin.nominal",
       "250 V",
       "must lie within [circuit.vin.min, circuit.vin.max] = [300 V, 400 V]"},
      {"VinNominalAboveMax",
       {{"/circuit/vin/nominal", "401 V"}},
       "circuit.vin.nominal",
       "401 V",
       "must lie within"},
      {"VinMinNonPositive", {{"/circuit/vin/min", 0}}, "circuit.vin.min", "0 V", "must be > 0"},
      {"VinMaxAboveVoRef",
       {{"/circuit/vin/max", 460}},
       "circuit.vin.max",
       "460 V",
       "must be below circuit.vo_ref = 450 V"},
      {"VinMaxEqualsVoRef",
       {{"/circuit/vin/max", "450 V"}},
       "circuit.vin.max",
       "450 V",
       "must be below circuit.vo_ref = 450 V"},
      {"VinPlainAboveVoRef",
       {{"/circuit/vin", 500}},
       "circuit.vin",
       "500 V",
       "must be below circuit.vo_ref"},
      {"IloadNegative",
       {{"/circuit/iload/min", -1}},
       "circuit.iload.min",
       "-1 A",
       "must be \u2265 0"},
      {"IloadNominalAboveMax",
       {{"/circuit/iload/nominal", 25}},
       "circuit.iload.nominal",
       "25 A",
       "must lie within"},
      {"IloadWrongUnit",
       {{"/circuit/iload/max", "20 V"}},
       "circuit.iload.max",
       "\"20 V\"",
       "is not A"},
      {"VoRefZero", {{"/circuit/vo_ref", 0}}, "circuit.vo_ref", "0 V", "must be > 0"},
      {"VoRefMissing",
       {{"/circuit/vo_ref", kRemove}},
       "circuit.vo_ref",
       "",
       "required field is missing"},
      // controller
      {"AlphaMissing",
       {{"/controller/alpha", kRemove}},
       "controller.alpha",
       "",
       "required field is missing (a number in 1/s)"},
      {"AlphaNegative",
       {{"/controller/alpha", -1}},
       "controller.alpha",
       "-1 1/s",
       "must be \u2265 0"},
      {"AlphaWrongUnit",
       {{"/controller/alpha", "40 Hz"}},
       "controller.alpha",
       "\"40 Hz\"",
       "is not 1/s"},
      {"FsMissing",
       {{"/controller/fs", kRemove}},
       "controller.fs",
       "",
       "required field is missing (a number in Hz)"},
      {"FsZero", {{"/controller/fs", 0}}, "controller.fs", "0 Hz", "must be > 0"},
      {"FsWrongUnit", {{"/controller/fs", "200 kV"}}, "controller.fs", "\"200 kV\"", "is not Hz"},
      // estimator
      {"LambdaMissing",
       {{"/estimator/lambda", kRemove}},
       "estimator.lambda",
       "",
       "required field is missing"},
      {"LambdaZero", {{"/estimator/lambda", 0}}, "estimator.lambda", "0 1/s", "must be > 0"},
      {"LambdaNegative",
       {{"/estimator/lambda", "-4000 1/s"}},
       "estimator.lambda",
       "-4000 1/s",
       "must be > 0"},
      {"GammaOne", {{"/estimator/gamma", 1}}, "estimator.gamma", "1", "must be > 1"},
      {"GammaBelowOne", {{"/estimator/gamma", 0.5}}, "estimator.gamma", "0.5", "must be > 1"},
      {"GammaString",
       {{"/estimator/gamma", "2.5"}},
       "estimator.gamma",
       "\"2.5\"",
       "must be a number, not a string"},
      {"RZero", {{"/estimator/r", 0}}, "estimator.r", "0", "must be from 1 to 8"},
      {"RNegative", {{"/estimator/r", -2}}, "estimator.r", "-2", "must be from 1 to 8"},
      {"RTooLarge", {{"/estimator/r", 9}}, "estimator.r", "9", "must be from 1 to 8"},
      {"RNonInteger",
       {{"/estimator/r", 1.5}},
       "estimator.r",
       "1.5",
       "must be an integer (no fractional part)"},
      {"RString",
       {{"/estimator/r", "1"}},
       "estimator.r",
       "\"1\"",
       "must be an integer, not a string"},
      {"ModelUnknown",
       {{"/estimator/model", "kalman"}},
       "estimator.model",
       "\"kalman\"",
       "must be one of \"constant\", \"polynomial\", \"general\""},
      {"ModelTypo",
       {{"/estimator/model", "polynomal"}},
       "estimator.model",
       "\"polynomal\"",
       "did you mean \"polynomial\"?"},
      {"ModelNotString", {{"/estimator/model", 1}}, "estimator.model", "1", "must be one of"},
      {"OrderWithConstant",
       {{"/estimator/order", 1}},
       "estimator.order",
       "1",
       "only allowed with estimator.model = \"polynomial\""},
      {"OrderZero",
       {{"/estimator/model", "polynomial"}, {"/estimator/order", 0}},
       "estimator.order",
       "0",
       "must be from 1 to 4"},
      {"OrderTooLarge",
       {{"/estimator/model", "polynomial"}, {"/estimator/order", 5}},
       "estimator.order",
       "5",
       "must be from 1 to 4"},
      {"ConstantWithOtherA_p",
       {{"/estimator/A_p", {{0, 1}, {0, 0}}}},
       "estimator.A_p",
       "[[0,1],[0,0]]",
       "must equal the matrix implied by estimator.model = \"constant\""},
      {"PolynomialWithWrongC_p",
       {{"/estimator/model", "polynomial"}, {"/estimator/C_p", {{1, 0, 0, 0}, {0, 0, 0, 1}}}},
       "estimator.C_p",
       "[[1,0,0,0],[0,0,0,1]]",
       "must equal the matrix implied by estimator.model = \"polynomial\""},
      {"GeneralMissingA_p",
       {{"/estimator", {{"model", "general"}, {"lambda", 4000}}}},
       "estimator.A_p",
       "",
       "required field is missing with model \"general\""},
      {"GeneralMissingC_p",
       {{"/estimator", kGeneral2}, {"/estimator/C_p", kRemove}},
       "estimator.C_p",
       "",
       "required field is missing with model \"general\" (a 2\u00d72 array)"},
      {"GeneralA_pNotSquare",
       {{"/estimator", kGeneral2}, {"/estimator/A_p", {{0, 0, 0}, {0, 0, 0}}}},
       "estimator.A_p[0]",
       "[0,0,0]",
       "must be a row of 2 numbers (2\u00d72)"},
      {"GeneralA_pEmpty",
       {{"/estimator", kGeneral2}, {"/estimator/A_p", json::array()}},
       "estimator.A_p",
       "[]",
       "1 \u2264 m \u2264 12"},
      {"GeneralA_pTooLarge",
       {{"/estimator", kGeneral2},
        {"/estimator/A_p",
         json(std::vector<std::vector<double>>(13, std::vector<double>(13, 0.0)))}},
       "estimator.A_p",
       "[[0.0",
       "1 \u2264 m \u2264 12"},
      {"GeneralA_pEntryString",
       {{"/estimator", kGeneral2}, {"/estimator/A_p/1/0", "x"}},
       "estimator.A_p[1][0]",
       "\"x\"",
       "must be a number, not a string"},
      {"GeneralA_pEntryNaN",
       {{"/estimator", kGeneral2}, {"/estimator/A_p/0/1", kNaN}},
       "estimator.A_p[0][1]",
       "nan",
       "must be a finite number"},
      {"GeneralC_pWrongRows",
       {{"/estimator", kGeneral2}, {"/estimator/C_p", {{1, 0}}}},
       "estimator.C_p",
       "[[1,0]]",
       "must be 2\u00d72, m = 2 states as in estimator.A_p: an array of 2 rows"},
      {"GeneralC_pWrongCols",
       {{"/estimator", kGeneral2}, {"/estimator/C_p/1", {0, 1, 0}}},
       "estimator.C_p[1]",
       "[0,1,0]",
       "must be a row of 2 numbers"},
      // lmi
      {"ObjectiveUnknown",
       {{"/lmi", {{"objective", "fastest"}}}},
       "lmi.objective",
       "\"fastest\"",
       "must be one of \"analytic-center\", \"fast-sliding\""},
      {"MarginZero", {{"/lmi", {{"margin", 0}}}}, "lmi.margin", "0", "must be > 0 and < 0.5"},
      {"MarginHalf", {{"/lmi", {{"margin", 0.5}}}}, "lmi.margin", "0.5", "must be > 0 and < 0.5"},
      // hysteresis
      {"GridVinOne",
       {{"/hysteresis", {{"grid", {{"vin", 1}}}}}},
       "hysteresis.grid.vin",
       "1",
       "must be from 2 to 101"},
      {"GridVinTooLarge",
       {{"/hysteresis", {{"grid", {{"vin", 102}}}}}},
       "hysteresis.grid.vin",
       "102",
       "must be from 2 to 101"},
      {"GridIloadOneOnRange",
       {{"/hysteresis", {{"grid", {{"iload", 1}}}}}},
       "hysteresis.grid.iload",
       "1",
       "must be from 2 to 101"},
      {"GridIloadZeroOnPoint",
       {{"/circuit/iload", 0}, {"/hysteresis", {{"grid", {{"iload", 0}}}}}},
       "hysteresis.grid.iload",
       "0",
       "must be from 1 to 101"},
      {"GridNotObject",
       {{"/hysteresis", {{"grid", 9}}}},
       "hysteresis.grid",
       "9",
       "must be an object, not a number"},
      // simulation
      {"TsZero", {{"/simulation", {{"Ts", 0}}}}, "simulation.Ts", "0 s", "must be > 0"},
      {"TsAboveHalfPeriod",
       {{"/simulation", {{"Ts", "10 us"}}}},
       "simulation.Ts",
       "10 us",
       "must be \u2264 1/(2 controller.fs) = 2.5e-06 s"},
      {"ControllerPeriodBelowTs",
       {{"/simulation", {{"Ts", 5e-8}, {"controller_period", 1e-8}}}},
       "simulation.controller_period",
       "1e-08 s",
       "the control period must be \u2265 simulation.Ts = 5e-08 s"},
      {"ControllerPeriodNotAMultipleOfTs",
       {{"/simulation", {{"Ts", 2e-8}, {"controller_period", 5e-8}}}},
       "simulation.controller_period",
       "5e-08 s",
       "the control period 5e-08 s must be a whole multiple of simulation.Ts = 2e-08 s"},
      {"ControllerPeriodAndFctrlDisagree",
       {{"/simulation", {{"controller_period", "50 ns"}}}, {"/firmware", {{"f_ctrl", "10 MHz"}}}},
       "simulation.controller_period",
       "50 ns",
       "must equal 1/firmware.f_ctrl = 1e-07 s (one control rate)"},
      {"FctrlBelowTheShortestPhaseRule",
       {{"/firmware", {{"f_ctrl", "5 MHz"}}}},
       "firmware.f_ctrl",
       "5 MHz",
       "must be at least 7200000 Hz: 4 control samples in the shortest on- or off-time of the box, "
       "min(sigma*min, 1 - sigma*max)/fs = 5.55555555556e-07 s"},
      {"CalibrationUnknown",
       {{"/hysteresis", {{"calibration", "exact"}}}},
       "hysteresis.calibration",
       "\"exact\"",
       "must be one of \"implementation\", \"formula\""},
      {"EngineUnknown",
       {{"/simulation", {{"engine", "rk4"}}}},
       "simulation.engine",
       "\"rk4\"",
       "must be one of \"fixed-step\", \"event-located\", \"exact\""},
      {"EngineContradictsEventLocated",
       {{"/simulation", {{"engine", "fixed-step"}, {"event_located", true}}}},
       "simulation.event_located",
       "true",
       "contradicts simulation.engine = \"fixed-step\""},
      {"EventLocatedNumber",
       {{"/simulation", {{"event_located", 1}}}},
       "simulation.event_located",
       "1",
       "must be true or false, not a number"},
      {"HScheduledString",
       {{"/simulation", {{"h_scheduled", "yes"}}}},
       "simulation.h_scheduled",
       "\"yes\"",
       "must be true or false, not a string"},
      {"InitialStateString",
       {{"/simulation", {{"initial_state", "cold"}}}},
       "simulation.initial_state",
       "\"cold\"",
       "must be \"power-up\" or an object {\"iL\", \"vo\"}, not a string"},
      {"InitialStateMissingVo",
       {{"/simulation", {{"initial_state", {{"iL", 0}}}}}},
       "simulation.initial_state.vo",
       "",
       "required field is missing (a number in V)"},
      {"InitialStateNegativeVo",
       {{"/simulation", {{"initial_state", {{"iL", 0}, {"vo", -1}}}}}},
       "simulation.initial_state.vo",
       "-1 V",
       "must be \u2265 0"},
      {"InitialStateUnknownKey",
       {{"/simulation", {{"initial_state", {{"iL", 0}, {"vo", 1}, {"vO", 1}}}}}},
       "simulation.initial_state.vO",
       "1",
       "unknown key (did you mean simulation.initial_state.vo?)"},
      {"DecimationNegative",
       {{"/simulation", {{"decimation", -1}}}},
       "simulation.decimation",
       "-1",
       "must be from 0 to 2147483647"},
      {"NoisePowerNegative",
       {{"/simulation", {{"noise", {{"power", -1e-10}}}}}},
       "simulation.noise.power",
       "-1e-10",
       "must be \u2265 0"},
      {"NoiseHighpassZero",
       {{"/simulation", {{"noise", {{"highpass", 0}}}}}},
       "simulation.noise.highpass",
       "0 Hz",
       "must be > 0"},
      {"NoiseHighpassAboveNyquist",
       {{"/simulation", {{"noise", {{"highpass", "20 MHz"}}}}}},
       "simulation.noise.highpass",
       "20 MHz",
       "must be below the Nyquist frequency 1/(2 simulation.Ts) = 10000000 Hz"},
      {"NoiseDefaultHighpassAboveNyquist",
       {{"/controller/fs", 1000}},
       "simulation.noise.highpass",
       "100000 Hz (default)",
       "must be below the Nyquist frequency 1/(2 simulation.Ts) = 50000 Hz"},
      {"NoiseSeenByUnknown",
       {{"/simulation", {{"noise", {{"seen_by", "all"}}}}}},
       "simulation.noise.seen_by",
       "\"all\"",
       "must be one of \"both\", \"estimator\", \"controller\", \"none\""},
      {"NoiseSeedNegative",
       {{"/simulation", {{"noise", {{"seed", -1}}}}}},
       "simulation.noise.seed",
       "-1",
       "must be from 0 to 4294967295"},
      {"NoiseSeedTooLarge",
       {{"/simulation", {{"noise", {{"seed", 4294967296ULL}}}}}},
       "simulation.noise.seed",
       "4294967296",
       "must be from 0 to 4294967295"},
      {"NoiseSeedNonInteger",
       {{"/simulation", {{"noise", {{"seed", 2.5}}}}}},
       "simulation.noise.seed",
       "2.5",
       "must be an integer (no fractional part)"},
      // validation
      {"VoTolZero",
       {{"/validation", {{"vo_tol", 0}}}},
       "validation.vo_tol",
       "0",
       "must be > 0 and < 1"},
      {"FsTolOne",
       {{"/validation", {{"fs_tol", 1}}}},
       "validation.fs_tol",
       "1",
       "must be > 0 and < 1"},
      {"PTolNegative",
       {{"/validation", {{"p_tol", -0.1}}}},
       "validation.p_tol",
       "-0.1",
       "must be > 0 and < 1"},
      // firmware
      {"FctrlZero", {{"/firmware", {{"f_ctrl", 0}}}}, "firmware.f_ctrl", "0 Hz", "must be > 0"},
      {"FctrlWrongUnit",
       {{"/firmware", {{"f_ctrl", "2 MV"}}}},
       "firmware.f_ctrl",
       "\"2 MV\"",
       "is not Hz"},
      {"PrecisionUnknown",
       {{"/firmware", {{"precision", "half"}}}},
       "firmware.precision",
       "\"half\"",
       "must be one of \"float\", \"double\""},
      // multi-rate controller and cycle budget (issue 13)
      {"SlowDividerZero", {{"/firmware", {{"slow_divider", 0}}}}, "firmware.slow_divider", "0",
       "must be from 1 to 100000"},
      {"SlowDividerFraction", {{"/firmware", {{"slow_divider", 2.5}}}}, "firmware.slow_divider", "2.5",
       "must be an integer (no fractional part)"},
      {"FslowNotADivisor",
       {{"/firmware", {{"f_ctrl", "20 MHz"}, {"f_slow", "3 MHz"}}}},
       "firmware.f_slow",
       "3 MHz",
       "must be f_ctrl / N for a whole N"},
      {"FslowDisagreesWithDivider",
       {{"/firmware", {{"f_ctrl", "20 MHz"}, {"f_slow", "2 MHz"}, {"slow_divider", 4}}}},
       "firmware.f_slow",
       "2 MHz",
       "must equal f_ctrl / firmware.slow_divider"},
      {"SplitWithEventLocation",
       {{"/firmware", {{"slow_divider", 10}}}, {"/simulation", {{"event_located", true}}}},
       "firmware.slow_divider",
       "10",
       "must be 1 with simulation.event_located = true"},
      {"SplitWithDiodeRectifier",
       {{"/firmware", {{"slow_divider", 10}}}, {"/circuit/parasitics", {{"rectifier", "diode"}}}},
       "firmware.slow_divider",
       "10",
       "must be 1 with circuit.parasitics.rectifier = \"diode\""},
      {"CoreUnknown", {{"/firmware", {{"core", "cortex-m0"}}}}, "firmware.core", "\"cortex-m0\"",
       "must be one of \"cortex-m4f\", \"cortex-m7\", \"c28x\""},
      {"CoreClockZero", {{"/firmware", {{"core_clock", 0}}}}, "firmware.core_clock", "0 Hz", "must be > 0"},
      {"LoadLimitAboveOne", {{"/firmware", {{"load_limit", 1.5}}}}, "firmware.load_limit", "1.5", "must be > 0 and"},
  };
}

class ConfigRule : public ::testing::TestWithParam<RuleCase> {};

TEST_P(ConfigRule, FiresWithPathValueAndRule) {
  const RuleCase& c = GetParam();
  const json j = apply(paper_json(), c.edits);
  try {
    parse_config(j);
    FAIL() << "accepted: " << j.dump();
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.path(), c.path) << what;
    EXPECT_NE(e.value().find(c.value), std::string::npos)
        << "value '" << e.value() << "' in: " << what;
    if (c.value.empty()) {
      EXPECT_EQ(e.value(), "") << what;
    }
    EXPECT_NE(e.rule().find(c.rule), std::string::npos) << "rule in: " << what;
    // The one-line message "path = value: rule" carries all three.
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_EQ(what.rfind(c.path, 0), 0u) << what;
    EXPECT_NE(what.find(e.rule()), std::string::npos) << what;
    if (!e.value().empty()) {
      EXPECT_NE(what.find(" = " + e.value() + ": "), std::string::npos) << what;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(EveryRule, ConfigRule, ::testing::ValuesIn(rule_cases()),
                         [](const ::testing::TestParamInfo<RuleCase>& p) { return p.param.name; });

TEST(Config, MessageReadsAsInTheStyleGuide) {
  json j = paper_json();
  j["circuit"]["L"] = -0.001;
  try {
    parse_config(j);
    FAIL() << "accepted a negative L";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "circuit.L = -0.001 H: must be > 0");
  }
  j = paper_json();
  j["circuit"]["vin"]["max"] = "460 V";
  try {
    parse_config(j);
    FAIL() << "accepted vin.max above vo_ref";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "circuit.vin.max = 460 V: must be below circuit.vo_ref = 450 V");
  }
}

TEST(Config, RootMustBeAnObject) {
  try {
    parse_config(json::array());
    FAIL() << "accepted an array";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "");
    EXPECT_STREQ(e.what(), "config = []: must be a JSON object, not an array");
  }
}

// ---------------------------------------------------------------------------------------
// Defaults, against the values the spec states (not against defaults::, which they check).

TEST(Config, EveryDefaultIsFilled) {
  const Config cfg = parse_config(minimal_json());
  EXPECT_EQ(cfg.estimator.model, ExoModelKind::Constant);
  EXPECT_EQ(cfg.estimator.order, 0);
  EXPECT_TRUE(
      same_matrix(cfg.estimator.A_p, Eigen::MatrixXd::Zero(2, 2)));  // DESIGN.md §5: A_p = 0,
  EXPECT_TRUE(same_matrix(cfg.estimator.C_p, Eigen::MatrixXd::Identity(2, 2)));  // C_p = I2
  EXPECT_EQ(cfg.estimator.gamma, 2.5);
  EXPECT_EQ(cfg.estimator.r, 1);
  EXPECT_EQ(cfg.lmi.objective, LmiObjective::AnalyticCenter);
  EXPECT_EQ(cfg.lmi.margin_rel, 1e-6);
  EXPECT_EQ(cfg.hysteresis.grid_vin, 9);
  EXPECT_EQ(cfg.hysteresis.grid_iload, 5);
  // Ts = 1/(100 fs) = 50 ns at fs = 200 kHz (DESIGN.md §6).
  EXPECT_NEAR(cfg.simulation.Ts_s, 50e-9, 50e-9 * tol::kAlgebraRel);
  EXPECT_EQ(cfg.simulation.controller_period_s, cfg.simulation.Ts_s);
  EXPECT_FALSE(cfg.simulation.event_located);
  EXPECT_EQ(cfg.simulation.engine, SimEngine::FixedStep);
  EXPECT_FALSE(cfg.simulation.sampled_controller);  // no control rate given
  EXPECT_TRUE(cfg.simulation.h_scheduled);
  EXPECT_FALSE(cfg.simulation.has_initial_state);
  EXPECT_EQ(cfg.simulation.iL0_A, 0.0);    // power-up: inductor empty
  EXPECT_EQ(cfg.simulation.vo0_V, 350.0);  // and vo = vin.nominal
  EXPECT_EQ(cfg.simulation.decimation, 0);
  EXPECT_EQ(cfg.simulation.noise.power, 1e-10);
  EXPECT_EQ(cfg.simulation.noise.highpass_Hz, 100e3);
  EXPECT_EQ(cfg.simulation.noise.seen_by, NoiseSeenBy::Both);
  EXPECT_EQ(cfg.simulation.noise.seed, 1u);
  EXPECT_EQ(cfg.validation.vo_tol_rel, 0.0005);
  EXPECT_EQ(cfg.validation.fs_tol_rel, 0.02);
  EXPECT_EQ(cfg.validation.vo_tol_noisy_rel, 0.001);
  EXPECT_EQ(cfg.validation.fs_tol_noisy_rel, 0.05);
  EXPECT_EQ(cfg.hysteresis.calibration, HysteresisCalibration::Implementation);
  EXPECT_EQ(cfg.validation.p_tol_rel, 0.02);
  EXPECT_NEAR(cfg.firmware.f_ctrl_Hz, 20e6, 20e6 * tol::kAlgebraRel);  // 1/Ts
  EXPECT_EQ(cfg.firmware.precision, Precision::Float);
  EXPECT_TRUE(cfg.extra.is_object());
  EXPECT_TRUE(cfg.extra.empty());
}

TEST(Config, DefaultsFollowTheSettingsTheyDependOn) {
  json j = minimal_json();
  j["controller"]["fs"] = "100 kHz";
  j["simulation"] = {{"Ts", "20 ns"}};
  Config cfg = parse_config(j);
  EXPECT_EQ(cfg.simulation.Ts_s, 20e-9);
  EXPECT_EQ(cfg.simulation.controller_period_s, 20e-9);
  EXPECT_NEAR(cfg.firmware.f_ctrl_Hz, 50e6, 50e6 * tol::kAlgebraRel);
  j["simulation"] = json::object();
  cfg = parse_config(j);
  EXPECT_NEAR(cfg.simulation.Ts_s, 100e-9, 100e-9 * tol::kAlgebraRel);  // 1/(100 · 100 kHz)
  // "polynomial" without an order is order 1.
  j["estimator"] = {{"model", "polynomial"}, {"lambda", 4000}};
  EXPECT_EQ(parse_config(j).estimator.order, 1);
}

TEST(Config, ExplicitSettingsAreRead) {
  json j = paper_json();
  j["lmi"] = {{"objective", "fast-sliding"}, {"margin", 1e-3}};
  j["hysteresis"] = {{"grid", {{"vin", 3}, {"iload", 2}}}, {"calibration", "formula"}};
  j["simulation"] = {
      {"Ts", "25 ns"},
      {"controller_period", "100 ns"},
      {"event_located", true},
      {"h_scheduled", false},
      {"initial_state", {{"iL", "57.857 A"}, {"vo", "450 V"}}},
      {"decimation", 7},
      {"noise", {{"power", 0}, {"highpass", "50 kHz"}, {"seen_by", "estimator"}, {"seed", 42}}}};
  j["validation"] = {{"vo_tol", 0.001}, {"fs_tol", 0.05}, {"vo_tol_noisy", 0.002}, {"fs_tol_noisy", 0.08}, {"p_tol", 0.01}};
  j["firmware"] = {{"f_ctrl", "10 MHz"}, {"precision", "double"}};
  j["scenarios"] = {{"ramp", {{"t_end", 0.05}, {"vin", {{{"t", 0}, {"value", 350}}, {{"t", 0.02}, {"value", 320}, {"ramp", true}}}}}}};
  const Config cfg = parse_config(j);
  EXPECT_EQ(cfg.hysteresis.calibration, HysteresisCalibration::Formula);
  EXPECT_EQ(cfg.lmi.objective, LmiObjective::FastSliding);
  EXPECT_EQ(cfg.lmi.margin_rel, 1e-3);
  EXPECT_EQ(cfg.hysteresis.grid_vin, 3);
  EXPECT_EQ(cfg.hysteresis.grid_iload, 2);
  EXPECT_EQ(cfg.simulation.Ts_s, 25e-9);
  EXPECT_EQ(cfg.simulation.controller_period_s, 100e-9);
  EXPECT_TRUE(cfg.simulation.event_located);
  EXPECT_FALSE(cfg.simulation.h_scheduled);
  EXPECT_TRUE(cfg.simulation.has_initial_state);
  EXPECT_EQ(cfg.simulation.iL0_A, 57.857);
  EXPECT_EQ(cfg.simulation.vo0_V, 450.0);
  EXPECT_EQ(cfg.simulation.decimation, 7);
  EXPECT_EQ(cfg.simulation.noise.power, 0.0);
  EXPECT_EQ(cfg.simulation.noise.highpass_Hz, 50e3);
  EXPECT_EQ(cfg.simulation.noise.seen_by, NoiseSeenBy::Estimator);
  EXPECT_EQ(cfg.simulation.noise.seed, 42u);
  EXPECT_EQ(cfg.validation.vo_tol_rel, 0.001);
  EXPECT_EQ(cfg.validation.fs_tol_rel, 0.05);
  EXPECT_EQ(cfg.validation.vo_tol_noisy_rel, 0.002);
  EXPECT_EQ(cfg.validation.fs_tol_noisy_rel, 0.08);
  EXPECT_EQ(cfg.validation.p_tol_rel, 0.01);
  EXPECT_EQ(cfg.firmware.f_ctrl_Hz, 10e6);
  EXPECT_EQ(cfg.firmware.precision, Precision::Double);
  EXPECT_EQ(cfg.extra, json({{"scenarios", j["scenarios"]}}));
}

TEST(Config, EdgeValuesOnTheRightSideOfEachRuleAreAccepted) {
  json j = paper_json();
  j["controller"]["alpha"] = 0;                                                // α ≥ 0
  j["circuit"]["vin"] = {{"nominal", 449.9}, {"min", 449.9}, {"max", 449.9}};  // just below vo*
  j["circuit"]["iload"] = 0;                                 // a single load point
  j["hysteresis"] = {{"grid", {{"vin", 2}, {"iload", 1}}}};  // 1 allowed on a single point
  j["estimator"]["r"] = 8.0;                                 // integral float is an integer
  j["estimator"]["gamma"] = 1.0000001;
  // The control rate at its minimum, 4 samples in the on-time σ*min/fs = (1 - 449.9/450)/fs, with
  // Ts equal to the control period (the smallest whole fraction of it).
  const double f_min = 4.0 * 200e3 / (1.0 - 449.9 / 450.0);
  j["simulation"] = {
      {"Ts", 1.0 / f_min}, {"initial_state", "power-up"}, {"noise", {{"seed", 4294967295ULL}}}};
  j["firmware"] = {{"f_ctrl", f_min}};
  const Config cfg = parse_config(j);
  EXPECT_EQ(cfg.firmware.f_ctrl_Hz, f_min);
  EXPECT_EQ(cfg.controller.alpha_per_s, 0.0);
  EXPECT_EQ(cfg.circuit.iload_A.min, 0.0);
  EXPECT_EQ(cfg.circuit.iload_A.max, 0.0);
  EXPECT_EQ(cfg.hysteresis.grid_iload, 1);
  EXPECT_EQ(cfg.estimator.r, 8);
  EXPECT_EQ(cfg.simulation.Ts_s, 1.0 / f_min);
  EXPECT_FALSE(cfg.simulation.has_initial_state);
  EXPECT_EQ(cfg.simulation.vo0_V, 449.9);
  EXPECT_EQ(cfg.simulation.noise.seed, 4294967295u);
}

// ---------------------------------------------------------------------------------------
// Exo-models (DESIGN.md §5).

// simulation.engine (docs/config-reference.md): "exact" means a continuous comparator, as
// event_located = true does for "event-located"; the resolved config keeps it (and no control
// period, which would read back as a sampled controller) and hashes every other config as before.
TEST(Config, EngineIsReadAndRoundTrips) {
  json j = paper_json();
  j["simulation"] = {{"engine", "exact"}};
  const Config cfg = parse_config(j);
  EXPECT_EQ(cfg.simulation.engine, SimEngine::Exact);
  EXPECT_TRUE(cfg.simulation.event_located);
  EXPECT_FALSE(cfg.simulation.sampled_controller);
  const json resolved = resolved_config(cfg);
  EXPECT_EQ(resolved["simulation"]["engine"], "exact");
  EXPECT_FALSE(resolved["simulation"].contains("controller_period"));
  const Config back = parse_config(resolved);
  EXPECT_EQ(back.simulation.engine, SimEngine::Exact);
  EXPECT_FALSE(back.simulation.sampled_controller);
  EXPECT_EQ(resolved_config(back).dump(), resolved.dump());
  j["simulation"] = {{"engine", "event-located"}, {"event_located", true}};
  EXPECT_EQ(parse_config(j).simulation.engine, SimEngine::EventLocated);
  j["simulation"] = {{"event_located", true}};
  EXPECT_EQ(parse_config(j).simulation.engine, SimEngine::EventLocated);
  EXPECT_FALSE(resolved_config(parse_config(j))["simulation"].contains("engine"));
  j["firmware"] = {{"f_ctrl", "10 MHz"}};
  EXPECT_TRUE(parse_config(j).simulation.sampled_controller);
}

TEST(Config, PolynomialExoModelIsAnIntegratorChainPerChannel) {
  for (int k = 1; k <= 4; ++k) {
    json j = paper_json();
    j["estimator"] = {{"model", "polynomial"}, {"order", k}, {"lambda", 4000}};
    const Config cfg = parse_config(j);
    const Eigen::MatrixXd& A = cfg.estimator.A_p;
    const Eigen::MatrixXd& C = cfg.estimator.C_p;
    const int n = k + 1, m = 2 * n;
    EXPECT_EQ(cfg.estimator.order, k);
    ASSERT_EQ(A.rows(), m);
    ASSERT_EQ(A.cols(), m);
    ASSERT_EQ(C.rows(), 2);
    ASSERT_EQ(C.cols(), m);
    // Entry by entry: ones exactly on the superdiagonal inside each n×n block.
    for (int r = 0; r < m; ++r)
      for (int c = 0; c < m; ++c)
        EXPECT_EQ(A(r, c), (c == r + 1 && r / n == c / n) ? 1.0 : 0.0)
            << "k=" << k << " (" << r << "," << c << ")";
    for (int c = 0; c < m; ++c) {
      EXPECT_EQ(C(0, c), c == 0 ? 1.0 : 0.0);
      EXPECT_EQ(C(1, c), c == n ? 1.0 : 0.0);
    }
    // p(t) = C_p e^{A_p t} ζ0 is a polynomial of degree k: A_p is nilpotent of index k+1,
    // and ζ = [p, p', …] is observable from p (rank of [C; CA; …; CA^k] is m).
    Eigen::MatrixXd power = Eigen::MatrixXd::Identity(m, m);
    Eigen::MatrixXd obs(2 * n, m);
    for (int i = 0; i < n; ++i) {
      obs.middleRows(2 * i, 2) = C * power;
      power = power * A;
    }
    EXPECT_EQ(power.cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(Eigen::FullPivLU<Eigen::MatrixXd>(obs).rank(), m);
  }
}

TEST(Config, GeneralExoModelIsTakenAsGiven) {
  json j = paper_json();
  const double w = 2 * kPi * 50;  // a 50 Hz sinusoid on vin plus a constant iLoad
  j["estimator"] = {{"model", "general"},
                    {"A_p", {{0, w, 0}, {-w, 0, 0}, {0, 0, 0}}},
                    {"C_p", {{1, 0, 0}, {0, 0, 1}}},
                    {"lambda", 4000}};
  const Config cfg = parse_config(j);
  EXPECT_EQ(cfg.estimator.model, ExoModelKind::General);
  EXPECT_EQ(cfg.estimator.order, 0);
  ASSERT_EQ(cfg.estimator.A_p.rows(), 3);
  EXPECT_EQ(cfg.estimator.A_p(0, 1), w);
  EXPECT_EQ(cfg.estimator.A_p(1, 0), -w);
  EXPECT_EQ(cfg.estimator.C_p(1, 2), 1.0);
  EXPECT_EQ(cfg.estimator.C_p.cwiseAbs().sum(), 2.0);
}

// ---------------------------------------------------------------------------------------
// Units in config strings.

TEST(Config, UnitStringsGiveSiValues) {
  json j = paper_json();
  j["circuit"]["L"] = "1 mH";
  j["circuit"]["C"] = "50 \u00b5F";
  j["circuit"]["Ro"] = "10 ohm";
  j["circuit"]["vin"] = {{"nominal", "350V"}, {"min", "0.3 kV"}, {"max", "400 V"}};
  j["circuit"]["iload"] = {{"nominal", "0 A"}, {"min", "0 mA"}, {"max", "20 A"}};
  j["circuit"]["vo_ref"] = "450 V";
  j["controller"] = {{"alpha", "40 1/s"}, {"fs", "200 kHz"}};
  j["estimator"]["lambda"] = "4000 1/s";
  const Config cfg = parse_config(j);
  const double rel = tol::kUnitStringRel;
  EXPECT_NEAR(cfg.circuit.L_H, 1e-3, 1e-3 * rel);
  EXPECT_NEAR(cfg.circuit.C_F, 50e-6, 50e-6 * rel);
  EXPECT_NEAR(cfg.circuit.Ro_ohm.max, 10.0, 10.0 * rel);
  EXPECT_NEAR(cfg.circuit.vin_V.min, 300.0, 300.0 * rel);
  EXPECT_NEAR(cfg.controller.fs_Hz, 200e3, 200e3 * rel);
  // Same Config as the all-numbers paper config.
  expect_same_config(cfg, parse_config(paper_json()));
  // A range written with units, each end in its own spelling.
  j["circuit"]["Ro"] = {{"nominal", "10 \u2126"}, {"min", "8 \u03a9"}, {"max", "0.012 k\u03a9"}};
  const Range ro = parse_config(j).circuit.Ro_ohm;
  EXPECT_EQ(ro.nominal, 10.0);
  EXPECT_EQ(ro.min, 8.0);
  EXPECT_NEAR(ro.max, 12.0, 12.0 * rel);
}

// circuit.parasitics as ranges: Ro's form, in SI or unit strings, the nominal in the Parasitics
// field; resolved_config writes a range as a range and a number as a number, and reads back to the
// same bytes; a config without ranges resolves as before they existed.
TEST(Config, ParasiticRangesAreReadWithUnitsAndResolveAsGiven) {
  json j = paper_json();
  j["circuit"]["parasitics"] = {{"r_L", {{"nominal", "50 m\u03a9"}, {"min", "40 m\u03a9"}, {"max", 0.06}}},
                                {"r_C", "20 m\u03a9"}};
  const Config cfg = parse_config(j);
  const Parasitics& q = cfg.circuit.parasitics;
  const ParasiticRanges& r = cfg.circuit.parasitic_ranges;
  ASSERT_TRUE(r.r_L_ohm.has_value());
  EXPECT_NEAR(q.r_L_ohm, 0.05, 0.05 * tol::kUnitStringRel);
  EXPECT_EQ(r.r_L_ohm->nominal, q.r_L_ohm);
  EXPECT_NEAR(r.r_L_ohm->min, 0.04, 0.04 * tol::kUnitStringRel);
  EXPECT_EQ(r.r_L_ohm->max, 0.06);
  EXPECT_FALSE(r.r_C_ohm.has_value());
  EXPECT_FALSE(r.r_on_ohm.has_value() || r.v_f_V.has_value() || r.r_d_ohm.has_value());
  EXPECT_NEAR(q.r_C_ohm, 0.02, 0.02 * tol::kUnitStringRel);
  const json out = resolved_config(cfg);
  EXPECT_EQ(out["circuit"]["parasitics"]["r_L"], json({{"max", 0.06}, {"min", r.r_L_ohm->min}, {"nominal", q.r_L_ohm}}));
  EXPECT_TRUE(out["circuit"]["parasitics"]["r_C"].is_number());
  const Config again = parse_config(out);
  ASSERT_TRUE(again.circuit.parasitic_ranges.r_L_ohm.has_value());
  EXPECT_EQ(again.circuit.parasitic_ranges.r_L_ohm->min, r.r_L_ohm->min);
  EXPECT_EQ(resolved_config(again).dump(2), out.dump(2));
  // A range on the ideal converter (every nominal 0) is still written: it was given.
  j["circuit"]["parasitics"] = {{"r_on", {{"nominal", 0}, {"min", 0}, {"max", 0.01}}}};
  const Config zero = parse_config(j);
  EXPECT_TRUE(zero.circuit.parasitics.ideal());
  EXPECT_TRUE(resolved_config(zero)["circuit"]["parasitics"]["r_on"].is_object());
  EXPECT_FALSE(resolved_config(parse_config(paper_json()))["circuit"].contains("parasitics"));
}

// circuit.ratings: optional, in SI or unit strings, each rating on its own; resolved_config
// writes the section only when a rating is given (configs without it resolve as before).
TEST(Config, RatingsAreOptionalAndReadWithUnits) {
  const Config none = parse_config(paper_json());
  EXPECT_EQ(none.circuit.ratings.vo_max_V, 0.0);
  EXPECT_EQ(none.circuit.ratings.iL_max_A, 0.0);
  EXPECT_FALSE(resolved_config(none)["circuit"].contains("ratings"));

  json j = paper_json();
  j["circuit"]["ratings"] = json::object();  // an empty section: nothing rated, nothing written
  EXPECT_FALSE(resolved_config(parse_config(j))["circuit"].contains("ratings"));
  EXPECT_EQ(resolved_config(parse_config(j)).dump(), resolved_config(none).dump());

  j["circuit"]["ratings"] = {{"vo_max", "0.6 kV"}};
  const Config v = parse_config(j);
  EXPECT_NEAR(v.circuit.ratings.vo_max_V, 600.0, 600.0 * tol::kUnitStringRel);
  EXPECT_EQ(v.circuit.ratings.iL_max_A, 0.0);
  EXPECT_EQ(resolved_config(v)["circuit"]["ratings"].size(), 1u);

  j["circuit"]["ratings"] = {{"vo_max", 600}, {"iL_max", "150 A"}};
  const Config both = parse_config(j);
  EXPECT_EQ(both.circuit.ratings.vo_max_V, 600.0);
  EXPECT_EQ(both.circuit.ratings.iL_max_A, 150.0);
  const json r = resolved_config(both);
  EXPECT_EQ(r["circuit"]["ratings"], json({{"iL_max", 150.0}, {"vo_max", 600.0}}));
  // Round trip: read back, the same ratings bit for bit, the same bytes.
  const Config again = parse_config(r);
  EXPECT_EQ(again.circuit.ratings.vo_max_V, 600.0);
  EXPECT_EQ(again.circuit.ratings.iL_max_A, 150.0);
  EXPECT_EQ(resolved_config(again).dump(2), r.dump(2));
  // Just above vo* is accepted (the rule is strict).
  j["circuit"]["ratings"] = {{"vo_max", 450.001}};
  EXPECT_EQ(parse_config(j).circuit.ratings.vo_max_V, 450.001);
}

// ---------------------------------------------------------------------------------------
// Files: the shipped configs, malformed JSON, unreadable files.

TEST(Config, PaperJsonIsTableOne) {
  const Config cfg = load_config(source_path("configs/paper.json"));
  EXPECT_EQ(cfg.name, "paper");
  const Circuit& c = cfg.circuit;
  EXPECT_EQ(c.L_H, 1e-3);
  EXPECT_EQ(c.C_F, 50e-6);
  EXPECT_EQ(c.Ro_ohm.nominal, 10.0);
  EXPECT_EQ(c.Ro_ohm.min, 10.0);
  EXPECT_EQ(c.Ro_ohm.max, 10.0);
  EXPECT_EQ(c.vin_V.nominal, 350.0);
  EXPECT_EQ(c.vin_V.min, 300.0);
  EXPECT_EQ(c.vin_V.max, 400.0);
  EXPECT_EQ(c.iload_A.nominal, 0.0);
  EXPECT_EQ(c.iload_A.min, 0.0);
  EXPECT_EQ(c.iload_A.max, 20.0);
  EXPECT_EQ(c.vo_ref_V, 450.0);
  EXPECT_EQ(cfg.controller.alpha_per_s, 40.0);
  EXPECT_EQ(cfg.controller.fs_Hz, 200e3);
  EXPECT_EQ(cfg.estimator.model, ExoModelKind::Constant);
  EXPECT_TRUE(same_matrix(cfg.estimator.A_p, Eigen::MatrixXd::Zero(2, 2)));
  EXPECT_TRUE(same_matrix(cfg.estimator.C_p, Eigen::MatrixXd::Identity(2, 2)));
  EXPECT_EQ(cfg.estimator.lambda_per_s, 4000.0);
  EXPECT_EQ(cfg.estimator.gamma, 2.5);
  EXPECT_EQ(cfg.estimator.r, 1);
  EXPECT_NEAR(cfg.simulation.Ts_s, 50e-9, 50e-9 * tol::kAlgebraRel);
  EXPECT_EQ(cfg.simulation.noise.power, 1e-10);
  EXPECT_EQ(cfg.simulation.noise.highpass_Hz, 100e3);
  EXPECT_EQ(cfg.simulation.noise.seen_by, NoiseSeenBy::Both);
  // The file is exactly the issue-2 shape.
  std::ifstream in(source_path("configs/paper.json"));
  EXPECT_EQ(json::parse(in), paper_json());
}

struct ShippedConfig {
  const char* file;
  const char* name;
  double power_W;  // vo*² / Ro.nominal, the rated output power
};
// Readable test names in CTest instead of the parameter's raw bytes.
void PrintTo(const ShippedConfig& s, std::ostream* os) { *os << s.file; }

class Shipped : public ::testing::TestWithParam<ShippedConfig> {};

TEST_P(Shipped, ParsesToAPhysicallySensibleDesignInput) {
  const ShippedConfig& s = GetParam();
  const Config cfg = load_config(source_path(s.file));
  const Circuit& c = cfg.circuit;
  EXPECT_EQ(cfg.name, s.name);
  EXPECT_NEAR(c.vo_ref_V * c.vo_ref_V / c.Ro_ohm.nominal, s.power_W, s.power_W * tol::kAlgebraRel);
  // α well below the one-vertex bound 1/(2 Ro C) (DESIGN.md §3), which the common P lowers.
  EXPECT_LT(cfg.controller.alpha_per_s, 0.25 / (2.0 * c.Ro_ohm.max * c.C_F));
  // Switching well above the LC resonance, estimator between the two.
  const double w_lc = 1.0 / std::sqrt(c.L_H * c.C_F);
  EXPECT_GT(2 * kPi * cfg.controller.fs_Hz, 10 * w_lc);
  EXPECT_LT(cfg.estimator.lambda_per_s, 2 * kPi * cfg.controller.fs_Hz / 100);
  // Round trip through the resolved form.
  expect_same_config(cfg, parse_config(resolved_config(cfg)));
}

INSTANTIATE_TEST_SUITE_P(
    Configs, Shipped,
    ::testing::Values(ShippedConfig{"configs/paper.json", "paper", 450.0 * 450.0 / 10.0},
                      ShippedConfig{"configs/lv_12to24.json", "lv_12to24", 100.0},
                      ShippedConfig{"configs/ev_400to800.json", "ev_400to800", 50e3},
                      ShippedConfig{"configs/ro_range.json", "ro_range", 450.0 * 450.0 / 10.0},
                      ShippedConfig{"configs/polynomial.json", "polynomial",
                                    450.0 * 450.0 / 10.0}));

TEST(Config, ShippedVariantsDifferFromThePaperOnlyWhereIntended) {
  const Config ro = load_config(source_path("configs/ro_range.json"));
  EXPECT_EQ(ro.circuit.Ro_ohm.nominal, 10.0);
  EXPECT_EQ(ro.circuit.Ro_ohm.min, 8.0);
  EXPECT_EQ(ro.circuit.Ro_ohm.max, 12.0);
  const Config poly = load_config(source_path("configs/polynomial.json"));
  EXPECT_EQ(poly.estimator.model, ExoModelKind::Polynomial);
  EXPECT_EQ(poly.estimator.order, 1);
  EXPECT_EQ(poly.estimator.A_p.rows(), 4);
  const Config lv =
      load_config(source_path("configs/lv_12to24.json"));  // written with unit strings
  EXPECT_NEAR(lv.circuit.L_H, 47e-6, 47e-6 * tol::kUnitStringRel);
  EXPECT_NEAR(lv.circuit.C_F, 470e-6, 470e-6 * tol::kUnitStringRel);
  EXPECT_EQ(lv.circuit.vin_V.min, 10.0);
  EXPECT_EQ(lv.circuit.vin_V.max, 14.0);
  EXPECT_EQ(lv.controller.fs_Hz, 100e3);
}

std::string error_of(const std::string& text) {
  try {
    parse_config_text(text, "crafted.json");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Config, MalformedJsonReportsLineAndColumn) {
  // Line 3, the second comma is the 25th character: 2 spaces, "circuit": (10), space, {,
  // "L": (4), space, 1e-3 (4), comma, comma.
  const std::string text =
      "{\n  \"name\": \"paper\",\n  \"circuit\": {\"L\": 1e-3,, \"C\": 50e-6}\n}\n";
  const std::string msg = error_of(text);
  EXPECT_EQ(msg.rfind("crafted.json: line 3, column 25: malformed JSON: ", 0), 0u) << msg;
  EXPECT_EQ(msg.find("[json.exception"), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  // Column counted independently from the text.
  const std::size_t line3 = text.find('\n', text.find('\n') + 1) + 1;
  EXPECT_EQ(text.find(",,") + 1 - line3 + 1, 25u);

  EXPECT_NE(error_of("{\"name\": }").find("line 1, column 10:"), std::string::npos);
  EXPECT_NE(error_of("").find("line 1, column 1:"), std::string::npos);
  EXPECT_NE(error_of("{\n\"a\": 1,\n\n").find("line 4, column 1:"), std::string::npos)
      << error_of("{\n\"a\": 1,\n\n");
  EXPECT_NE(error_of("{\"name\": \"unterminated\n}").find("line 1, column 23:"), std::string::npos)
      << error_of("{\"name\": \"unterminated\n}");
}

TEST(Config, MissingAndUnreadableFilesNameThePath) {
  const std::string missing = source_path("configs/does_not_exist.json");
  try {
    load_config(missing);
    FAIL() << "loaded a missing file";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), missing);
    EXPECT_NE(std::string(e.what()).find(missing + ": cannot open config file: No such file"),
              std::string::npos)
        << e.what();
  }
  const std::string dir = source_path("configs");
  try {
    load_config(dir);
    FAIL() << "loaded a directory";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), dir + ": is a directory, not a config file");
  }
}

TEST(Config, FileErrorsAfterParsingNameTheJsonPath) {
  const std::filesystem::path tmp =
      std::filesystem::temp_directory_path() /
      ("boostdesign_test_config_bad_" + std::to_string(::getpid()) + ".json");  // private to this run
  json j = paper_json();
  j["estimator"]["gamma"] = 0.9;
  {
    std::ofstream out(tmp);
    out << j.dump(2);
  }
  try {
    load_config(tmp.string());
    FAIL() << "accepted γ < 1";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "estimator.gamma = 0.9: must be > 1");
  }
  std::filesystem::remove(tmp);
}

// ---------------------------------------------------------------------------------------
// resolved_config.

json full_json() {
  json j = paper_json();
  j["name"] = "full_Config_2";
  j["circuit"]["Ro"] = {{"nominal", "10 ohm"}, {"min", 8}, {"max", 12.5}};
  j["circuit"]["L"] = "1.1 mH";
  j["estimator"] = {{"model", "general"},
                    {"A_p", {{0, 314.159}, {-314.159, 0}}},
                    {"C_p", {{1, 0}, {0, 1}}},
                    {"lambda", "3.3e3 1/s"},
                    {"gamma", 3.0},
                    {"r", 3}};
  j["lmi"] = {{"objective", "fast-sliding"}, {"margin", 1e-4}};
  j["hysteresis"] = {{"grid", {{"vin", 11}, {"iload", 3}}}};
  j["simulation"] = {
      {"Ts", "25 ns"},
      {"controller_period", "0.1 us"},
      {"event_located", true},
      {"h_scheduled", false},
      {"initial_state", {{"iL", 1.0 / 3.0}, {"vo", 300}}},
      {"decimation", 10},
      {"noise",
       {{"power", 2e-11}, {"highpass", "30 kHz"}, {"seen_by", "controller"}, {"seed", 7}}}};
  j["validation"] = {{"vo_tol", 0.004}, {"fs_tol", 0.2}, {"p_tol", 0.03}};
  j["firmware"] = {{"f_ctrl", "10 MHz"}, {"precision", "double"}};
  j["scenarios"] = {{"my_steps", {{"t_end", 0.2}, {"vin", {{{"t", 0}, {"value", 350}}, {{"t", 0.1}, {"value", 320}}}}}}};
  return j;
}

TEST(Config, ResolvedConfigRoundTripsToAnIdenticalConfig) {
  for (const json& input : {minimal_json(), paper_json(), full_json()}) {
    const Config cfg = parse_config(input);
    const json resolved = resolved_config(cfg);
    const Config again = parse_config(resolved);
    expect_same_config(cfg, again);
    // A fixed point, byte for byte: resolving twice gives the same text.
    EXPECT_EQ(resolved_config(again).dump(2), resolved.dump(2));
    // And through text (the design.json a user would read back).
    expect_same_config(cfg, parse_config_text(resolved.dump(2), "design.json"));
  }
}

TEST(Config, ResolvedConfigIsSiNumbersWithEveryDefault) {
  const json r = resolved_config(parse_config(full_json()));
  EXPECT_TRUE(r["circuit"]["L"].is_number());
  EXPECT_EQ(r["circuit"]["L"].get<double>(), 1.1e-3);
  EXPECT_EQ(r["circuit"]["Ro"], json({{"nominal", 10.0}, {"min", 8.0}, {"max", 12.5}}));
  EXPECT_EQ(r["estimator"]["lambda"].get<double>(), 3300.0);
  EXPECT_EQ(r["simulation"]["Ts"].get<double>(), 25e-9);
  EXPECT_EQ(r["scenarios"], full_json()["scenarios"]);

  const json m = resolved_config(parse_config(minimal_json()));
  // Plain Ro written as the range object, the implied exo-model spelled out.
  EXPECT_EQ(m["circuit"]["Ro"], json({{"nominal", 10.0}, {"min", 10.0}, {"max", 10.0}}));
  EXPECT_EQ(m["estimator"]["model"], "constant");
  EXPECT_EQ(m["estimator"]["A_p"], json({{0.0, 0.0}, {0.0, 0.0}}));
  EXPECT_EQ(m["estimator"]["C_p"], json({{1.0, 0.0}, {0.0, 1.0}}));
  EXPECT_FALSE(m["estimator"].contains("order"));
  EXPECT_EQ(m["simulation"]["initial_state"], "power-up");
  EXPECT_FALSE(m.contains("scenarios"));
  // Every section of the schema is present with every key.
  const std::vector<std::pair<std::string, std::vector<std::string>>> keys = {
      {"circuit", {"C", "L", "Ro", "iload", "vin", "vo_ref"}},
      {"controller", {"alpha", "fs"}},
      {"estimator", {"A_p", "C_p", "gamma", "lambda", "model", "r"}},
      {"firmware", {"core", "f_ctrl", "load_limit", "precision", "slow_divider"}},
      {"hysteresis", {"calibration", "grid"}},
      {"lmi", {"margin", "objective"}},
      {"simulation",
       {"Ts", "controller_period", "decimation", "event_located", "h_scheduled", "initial_state",
        "noise"}},
      {"validation", {"fs_tol", "fs_tol_noisy", "p_tol", "vo_tol", "vo_tol_noisy"}}};
  for (const auto& [section, names] : keys) {
    std::vector<std::string> got;
    for (auto it = m[section].begin(); it != m[section].end(); ++it) got.push_back(it.key());
    EXPECT_EQ(got, names) << section;  // also sorted: nlohmann's std::map order
  }
  EXPECT_EQ(m["simulation"]["noise"].size(), 4u);
  EXPECT_EQ(m["hysteresis"]["grid"].size(), 2u);
  // Sorted keys in the text: "C" before "L" before "Ro" in the dump.
  const std::string text = m.dump();
  EXPECT_LT(text.find("\"circuit\""), text.find("\"controller\""));
  EXPECT_LT(text.find("\"C\""), text.find("\"L\""));
}

}  // namespace
