// Code generation, library side: literals that read back exactly, the estimator realization
// and its exact discretisation against independent computations, hashes, determinism, golden
// files, and the control-rate rule.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>
#include <regex>

#include <unsupported/Eigen/MatrixFunctions>

#include "boostdesign/codegen.hpp"
#include "boostdesign/model.hpp"
#include "codegen/support.hpp"
#include "controller.hpp"
#include "io.hpp"
#include "tolerances.hpp"

using namespace boostdesign;
using namespace boostdesign::testing;

namespace {

bool float_literal_ok(const std::string& text, double v) {
  return std::strtod(text.c_str(), nullptr) == v && std::strtof(text.c_str(), nullptr) == static_cast<float>(v) &&
         text.find_first_of(".eE") != std::string::npos;
}

// The independent references for the estimator's discretisation:
// (1) e^{FT} - I and Ψ = ∫_0^T e^{Fτ} dτ in long double (64-bit mantissa) by their own Taylor
//     series on Ft (‖Ft‖∞ ≤ 1/100, 30 terms), E(t) = Σ_{k≥1} (Ft)^k/k!, Ψ(t) = t Σ_{k≥0}
//     (Ft)^k/(k+1)!, doubled by E(2t) = E² + 2E, Ψ(2t) = Ψ + (I + E)Ψ: the arbiter, entry by entry;
// (2) Eigen's Padé exponential of [[F, B], [0, 0]] T in double (Van Loan), a different algorithm.
using MatrixLd = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
void long_double_zoh(const Eigen::MatrixXd& F_d, double T, MatrixLd& E, MatrixLd& Psi) {
  const MatrixLd F = F_d.cast<long double>();
  const Eigen::Index n = F.rows();
  int squarings = 0;
  long double t = T;
  while ((F * t).cwiseAbs().rowwise().sum().maxCoeff() > 0.01L) {
    t *= 0.5L;
    ++squarings;
  }
  const MatrixLd I = MatrixLd::Identity(n, n);
  E = MatrixLd::Zero(n, n);
  Psi = MatrixLd::Zero(n, n);
  MatrixLd term = I;  // (Ft)^k / k!
  for (int k = 0; k < 30; ++k) {
    Psi += term * (t / (k + 1));
    term = term * F * (t / (k + 1));
    E += term;
  }
  for (int s = 0; s < squarings; ++s) {
    Psi = Psi + (I + E) * Psi;
    E = E * E + 2.0L * E;
  }
}

// Every literal of a generated header: table name → values in emission order.
std::map<std::string, std::vector<std::string>> parse_tables(const std::string& header, const std::string& prefix) {
  std::map<std::string, std::vector<std::string>> out;
  const std::regex decl("static const BD_REAL " + prefix + "_(\\w+)[^=]*= ([^;]*);");
  const std::regex literal("(-?)BD_\\w+_LIT\\(([^)]*)\\)");
  for (auto it = std::sregex_iterator(header.begin(), header.end(), decl); it != std::sregex_iterator(); ++it) {
    const std::string body = (*it)[2];
    auto& values = out[(*it)[1]];
    for (auto jt = std::sregex_iterator(body.begin(), body.end(), literal); jt != std::sregex_iterator(); ++jt)
      values.push_back(std::string((*jt)[1]) + std::string((*jt)[2]));
  }
  return out;
}

std::vector<double> row_major(const Eigen::MatrixXd& M) {
  std::vector<double> v;
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index j = 0; j < M.cols(); ++j) v.push_back(M(i, j));
  return v;
}

}  // namespace

TEST(CodegenLiteral, ShortestRoundTripForTrickyValues) {
  const double values[] = {0.0, 1.0, -1.0, 0.1, 1.0 / 3.0, M_PI, 450.0, 57.857142857142854, 1e-300, 5e-324,
                           2.2250738585072014e-308, 1.7976931348623157e308, 1e21, 123456789012345678.0,
                           4.999166729164581e-08, 3.4028234663852886e38, 1.1754943508222875e-38,
                           1.401298464324817e-45};
  for (const double v : values) {
    const std::string t = c_real_literal(v);
    EXPECT_TRUE(float_literal_ok(t, v)) << t;
  }
  EXPECT_EQ(c_real_literal(450.0), "450.0");
  EXPECT_EQ(c_real_literal(0.1), "0.1");
  EXPECT_EQ(c_real_literal(-2.5e-7), "-2.5e-07");
  EXPECT_THROW(c_real_literal(std::nan("")), std::invalid_argument);
  EXPECT_THROW(c_real_literal(HUGE_VAL), std::invalid_argument);
}

TEST(CodegenLiteral, FloatRoundingMidpointsGetEnoughDigits) {
  // 1 + 2^-24 lies exactly half-way between the floats 1 and 1 + 2^-23: its shortest double
  // text "1.0000000596046448" is above the midpoint and would round up as a float literal,
  // while (float)v rounds to even (1). The generator must print more digits.
  const double mid = 1.0 + std::ldexp(1.0, -24);
  ASSERT_EQ(static_cast<float>(mid), 1.0f);
  ASSERT_NE(std::strtof("1.0000000596046448", nullptr), 1.0f);
  const std::string text = c_real_literal(mid);
  EXPECT_TRUE(float_literal_ok(text, mid)) << text;
  EXPECT_GT(text.size(), std::string("1.0000000596046448").size());

  // Random midpoints and random doubles over the float range: every literal is exact.
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> mant(1.0, 2.0);
  std::uniform_int_distribution<int> expo(-120, 120);
  int midpoints_fixed = 0;
  for (int i = 0; i < 20000; ++i) {
    const float f = static_cast<float>(std::ldexp(mant(rng), expo(rng)));
    const double m = static_cast<double>(f) + std::ldexp(1.0, std::ilogb(f) - 24);  // midpoint above f
    const double r = std::ldexp(mant(rng), expo(rng) * 8);
    for (const double v : {m, -m, r}) {
      const std::string t = c_real_literal(v);
      ASSERT_TRUE(float_literal_ok(t, v)) << t << " for " << v;
    }
    char shortest[64];
    const auto res = std::to_chars(shortest, shortest + sizeof shortest, m);
    *res.ptr = '\0';
    if (std::strtof(shortest, nullptr) != static_cast<float>(m)) ++midpoints_fixed;
  }
  EXPECT_GT(midpoints_fixed, 0);  // the fallback path is exercised
}

TEST(CodegenNames, IdentifierHashAndFileNames) {
  EXPECT_EQ(c_identifier("paper"), "paper");
  // Capitals keep their positions as a digit-led prefix: names equal ignoring case stay distinct.
  EXPECT_EQ(c_identifier("EV_400to800"), "3_ev_400to800");
  EXPECT_EQ(c_identifier("Paper"), "1_paper");
  EXPECT_EQ(c_identifier("PAPER"), "31_paper");
  EXPECT_EQ(c_identifier("paPer"), "4_paper");
  // FNV-1a 64 reference vectors (Fowler/Noll/Vo test suite).
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ULL);

  const Design& d = design_from_config("paper.json");
  EXPECT_EQ(params_header_name(d), "paper_params.h");
  EXPECT_EQ(controller_header_name(d), "paper_controller.h");
  const std::string h = config_hash(d);
  char expected[40];
  std::snprintf(expected, sizeof expected, "fnv1a64:%016llx", fnv1a64(resolved_config(d.config).dump()));
  EXPECT_EQ(h, expected);
  // A different config gives a different hash, and the hash is in both banners.
  EXPECT_NE(config_hash(design_from_config("polynomial.json")), h);
  EXPECT_NE(params_header(d, Precision::Float).find(h), std::string::npos);
  EXPECT_NE(controller_header(d, Precision::Float).find(h), std::string::npos);
  EXPECT_NE(params_header(d, Precision::Float).find(std::string("boostdesign ") + BOOSTDESIGN_VERSION),
            std::string::npos);
}

TEST(CodegenRate, ControlRateRule) {
  const Design& d = design_from_config("paper.json");
  // Default f_ctrl = the simulation rate 1/Ts = 100 fs (DESIGN.md §6).
  EXPECT_DOUBLE_EQ(control_rate_Hz(d), 100 * 200e3);
  // 4 samples in the shortest phase of the box: σ*min = 1 - 400/450 = 1/9 of a 5 µs period.
  EXPECT_NEAR(min_control_rate_Hz(d.config.circuit, 200e3), 4.0 * 200e3 * 9.0, 1e-6);
  const Design& v = design_from_json(variant_configs()[3]);
  EXPECT_DOUBLE_EQ(control_rate_Hz(v), 8e6);
  // The floor of p̂1 in x*(p̂): 1 % of vin.min = 300 V (EquilibriumCoefficients, design_detail.hpp),
  // in the generated C and in the reference controller alike.
  EXPECT_DOUBLE_EQ(p1_floor_V(d), 3.0);
  EXPECT_DOUBLE_EQ(SwitchingController(d, EstimatorForm::Filtered).p1_floor_V(), 3.0);
}

TEST(CodegenEstimator, RealizationIsTheFilteredEstimatorOfDesignSection5) {
  // Identity of DESIGN.md §5: with the plant x' = A_σ x + G C_p ζ and p̂ = C_p ζ̂,
  // z_1 = η + θx obeys z_1' = θ (G C_p (ζ - ζ̂) - z_1) for every state. Checked on random
  // states for both modes, the constant, polynomial and r = 3 estimators.
  for (const std::string& json : variant_configs()) {
    const Design& d = design_from_json(json);
    const Circuit& c = d.config.circuit;
    const EstimatorRealization& e = d.realization.estimator;
    const int m = e.m, r = e.r, n = m + 2 * r;
    ASSERT_EQ(e.F.rows(), n);
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0.0, 100.0);
    for (int trial = 0; trial < 5; ++trial)
      for (int sigma = 0; sigma <= 1; ++sigma) {
        Eigen::VectorXd xi(n), zeta(m);
        Eigen::Vector2d x;
        for (int i = 0; i < n; ++i) xi(i) = g(rng);
        for (int i = 0; i < m; ++i) zeta(i) = g(rng);
        x << g(rng), g(rng);
        const Eigen::MatrixXd& B = sigma ? e.B1 : e.B0;
        const Eigen::VectorXd xi_dot = e.F * xi + B * x;
        const Eigen::Vector2d x_dot = mode_matrix(c, sigma, c.Ro_ohm.nominal) * x + input_matrix(c) * d.exo.C_p * zeta;
        const Eigen::Vector2d z1 = xi.segment(m, 2) + d.theta * x;
        const Eigen::Vector2d z1_dot = xi_dot.segment(m, 2) + d.theta * x_dot;
        const Eigen::Vector2d expected = d.theta * (input_matrix(c) * d.exo.C_p * (zeta - xi.head(m)) - z1);
        EXPECT_LE((z1_dot - expected).norm(), tol::kAlgebraRel * 1e2 * expected.norm() + 1e-6) << d.config.name;
        // ζ̂' = A_p ζ̂ + κ z_r; z_i' = θ (z_{i-1} - z_i).
        const Eigen::Vector2d z_r = r == 1 ? z1 : Eigen::Vector2d(xi.segment(m + 2 * (r - 1), 2));
        const Eigen::VectorXd zeta_dot = d.exo.A_p * xi.head(m) + d.kappa * z_r;
        EXPECT_LE((xi_dot.head(m) - zeta_dot).norm(), 1e-9 * (zeta_dot.norm() + 1.0));
        for (int i = 2; i <= r; ++i) {
          const Eigen::Vector2d prev = i == 2 ? z1 : Eigen::Vector2d(xi.segment(m + 2 * (i - 2), 2));
          const Eigen::Vector2d zi_dot = d.theta * (prev - xi.segment(m + 2 * (i - 1), 2));
          EXPECT_LE((xi_dot.segment(m + 2 * (i - 1), 2) - zi_dot).norm(), 1e-9 * (zi_dot.norm() + 1.0));
        }
      }
    // p̂ = C_p ζ̂; the first-sample state has ζ̂ = C_p⁺ p̂0 (C_p ζ̂ = p̂0) and z_1 = 0.
    Eigen::Vector2d p0(333.0, 7.0), x0(12.0, 345.0);
    const Eigen::VectorXd xi0 = e.init_p * p0 + e.init_x * x0;
    EXPECT_LE((e.H * xi0 + e.J * x0 - p0).norm(), 1e-12 * p0.norm());
    EXPECT_LE((xi0.segment(m, 2) + d.theta * x0).norm(), 1e-12 * (d.theta * x0).norm());
  }
}

TEST(CodegenEstimator, ExactDiscretisationAgreesWithIndependentComputations) {
  for (const std::string& json : variant_configs()) {
    const Design& d = design_from_json(json);
    const Circuit& c = d.config.circuit;
    const EstimatorRealization& e = d.realization.estimator;
    const Eigen::Index n = e.F.rows();
    // The firmware period and the longest one the rate rule allows.
    for (const double T : {1.0 / control_rate_Hz(d), 1.0 / min_control_rate_Hz(c, d.fs_target_Hz)}) {
      const SampledEstimator z = sample_estimator(c, e, T);
      MatrixLd E, Psi;
      long_double_zoh(e.F, T, E, Psi);
      // (1) Fd - I entry by entry against the long-double series: relative, with a floor far below
      // anything a double entry of that matrix can resolve.
      const long double floor = 1e-16L * E.cwiseAbs().maxCoeff();
      for (Eigen::Index i = 0; i < n; ++i)
        for (Eigen::Index j = 0; j < n; ++j)
          EXPECT_LE(fabsl(z.Phi_minus_I(i, j) - E(i, j)), tol::kDiscretisationRel * fabsl(E(i, j)) + floor)
              << d.config.name << " Phi - I(" << i << "," << j << ") T = " << T;
      // (2) the intersample weights against Eigen's Padé exponential of the joint plant-estimator
      // system with p as a held input, M = [[A_σ, 0, G], [B_σ, F, 0], [0, 0, 0]] T: a different
      // algorithm. For a plant step x1 = Φ x0 + Γ p, ξ1 = Fd ξ0 + Ψ x0 + Λ p must equal
      // ξ0 + (Fd - I) ξ0 + E_prev x0 + E_curr x1 for every x0, p, i.e. E_curr Γ = Λ and
      // E_prev + E_curr Φ = Ψ.
      for (const int sigma : {0, 1}) {
        Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 4, n + 4);
        M.topLeftCorner(2, 2) = mode_matrix(c, sigma, c.Ro_ohm.nominal) * T;
        M.block(0, n + 2, 2, 2) = input_matrix(c) * T;
        M.block(2, 0, n, 2) = (sigma ? e.B1 : e.B0) * T;
        M.block(2, 2, n, n) = e.F * T;
        const Eigen::MatrixXd X = M.exp();
        const Eigen::MatrixXd Phi = X.topLeftCorner(2, 2), Gam = X.block(0, n + 2, 2, 2);
        const Eigen::MatrixXd Psi_x = X.block(2, 0, n, 2), Lam = X.block(2, n + 2, n, 2);
        const Eigen::MatrixXd lam = z.E_curr[sigma] * Gam, psi = z.E_prev[sigma] + z.E_curr[sigma] * Phi;
        EXPECT_LE((lam - Lam).cwiseAbs().maxCoeff(), tol::kPadeAgreement * Lam.cwiseAbs().maxCoeff()) << d.config.name;
        EXPECT_LE((psi - Psi_x).cwiseAbs().maxCoeff(), tol::kPadeAgreement * Psi_x.cwiseAbs().maxCoeff())
            << d.config.name;
      }
    }
  }
}

TEST(CodegenHeader, EveryLiteralReadsBackBitExactly) {
  for (const std::string& json : variant_configs()) {
    const Design& d = design_from_json(json);
    const Circuit& c = d.config.circuit;
    const ControllerRealization& rz = d.realization;
    const EstimatorRealization& e = rz.estimator;
    const SampledEstimator& z = rz.sampled;
    const size_t nv = d.schedule.vin_V.size(), ni = d.schedule.iload_A.size();
    const std::map<std::string, std::vector<double>> expected = {
        {"f_ctrl_Hz", {control_rate_Hz(d)}},
        {"T_ctrl_s", {1.0 / control_rate_Hz(d)}},
        {"fs_target_Hz", {d.fs_target_Hz}},
        {"vo_ref_V", {c.vo_ref_V}},
        {"vin_nominal_V", {c.vin_V.nominal}},
        {"iload_nominal_A", {c.iload_A.nominal}},
        {"vin_min_V", {c.vin_V.min}},
        {"vin_max_V", {c.vin_V.max}},
        {"iload_min_A", {c.iload_A.min}},
        {"iload_max_A", {c.iload_A.max}},
        {"P", row_major(d.P)},
        {"PD", row_major(d.P * switch_difference(c))},
        {"inv_Ro", {1.0 / c.Ro_ohm.nominal}},
        {"dither_rel", {rz.dither_rel}},
        {"p1_floor_V", {0.01 * c.vin_V.min}},
        {"h_nominal", {d.h_nominal}},
        {"vo_offset_nominal_V", {d.vo_offset_nominal_V}},
        {"h_table", d.schedule.h},
        {"vo_offset_table", d.schedule.vo_offset},
        {"h_vin0_V", {d.schedule.vin_V.front()}},
        {"h_inv_dvin_per_V", {nv > 1 ? (nv - 1) / (d.schedule.vin_V.back() - d.schedule.vin_V.front()) : 0.0}},
        {"h_iload0_A", {d.schedule.iload_A.front()}},
        {"h_inv_diload_per_A",
         {ni > 1 ? (ni - 1) / (d.schedule.iload_A.back() - d.schedule.iload_A.front()) : 0.0}},
        {"exo_A_p", row_major(d.exo.A_p)},
        {"exo_C_p", row_major(d.exo.C_p)},
        {"kappa", row_major(d.kappa)},
        {"theta", row_major(d.theta)},
        {"est_Phi_minus_I", row_major(z.Phi_minus_I)},
        {"est_E_prev0", row_major(z.E_prev[0])},
        {"est_E_curr0", row_major(z.E_curr[0])},
        {"est_E_prev1", row_major(z.E_prev[1])},
        {"est_E_curr1", row_major(z.E_curr[1])},
        {"est_H", row_major(e.H)},
        {"est_init_p", row_major(e.init_p)},
        {"est_init_x", row_major(e.init_x)},
        {"f_slow_Hz", {control_rate_Hz(d) / rz.slow.divider}},
        {"est_slow_PhiN_minus_I", row_major(rz.slow.PhiN_minus_I)},
        {"est_slow_W_all", row_major(rz.slow.W_all)},
        {"est_slow_W_ends", row_major(rz.slow.W_ends)},
        {"est_slow_W_prev1", row_major(rz.slow.W_prev1)},
        {"est_slow_W_curr1", row_major(rz.slow.W_curr1)},
    };
    for (const Precision prec : {Precision::Float, Precision::Double}) {
      const auto tables = parse_tables(params_header(d, prec), "bd_" + c_identifier(d.config.name));
      ASSERT_EQ(tables.size(), expected.size()) << d.config.name;  // nothing emitted unchecked
      for (const auto& [name, values] : expected) {
        ASSERT_EQ(tables.count(name), 1u) << name;
        const auto& texts = tables.at(name);
        ASSERT_EQ(texts.size(), values.size()) << name;
        for (size_t i = 0; i < values.size(); ++i) {
          // ±0 compare equal: the generator writes -0.0 as 0.0.
          EXPECT_EQ(std::strtod(texts[i].c_str(), nullptr), values[i]) << name << "[" << i << "] " << texts[i];
          EXPECT_EQ(std::strtof(texts[i].c_str(), nullptr), static_cast<float>(values[i])) << name << "[" << i << "]";
        }
      }
    }
  }
}

TEST(CodegenHeader, DeterministicAndPrecisionSelectsTheDefaultType) {
  const std::string json = slurp(source_path("configs/paper.json"));
  const Design& cached = design_from_json(json);
  const DesignResult again = synthesize(parse_config(nlohmann::json::parse(json)));
  ASSERT_EQ(again.status, DesignStatus::Done);
  for (const Precision p : {Precision::Float, Precision::Double}) {
    EXPECT_EQ(params_header(cached, p), params_header(again.design, p));
    EXPECT_EQ(controller_header(cached, p), controller_header(again.design, p));
  }
  EXPECT_EQ(example_main(cached), example_main(again.design));
  const std::string f = params_header(cached, Precision::Float), dbl = params_header(cached, Precision::Double);
  EXPECT_NE(f.find("#define BD_REAL float\n#define BD_REAL_IS_FLOAT 1\n"), std::string::npos);
  EXPECT_NE(dbl.find("#define BD_REAL double\n#define BD_REAL_IS_FLOAT 0\n"), std::string::npos);
  // No timestamps: nothing that looks like a date or a time of day.
  const std::regex date("(19|20)[0-9]{2}-[01][0-9]-[0-3][0-9]|[0-2][0-9]:[0-5][0-9]:[0-5][0-9]");
  for (const std::string& text : {f, controller_header(cached, Precision::Float), example_main(cached)})
    EXPECT_FALSE(std::regex_search(text, date));
}

TEST(CodegenHeader, KernelHasNoDivisionAndNoLibraryCalls) {
  for (const std::string& json : variant_configs()) {
    const Design& d = design_from_json(json);
    const std::string ctrl = controller_header(d, Precision::Float);
    const std::string params = params_header(d, Precision::Float);
    // Outside comments there is no '/' operator, and the only #includes are the params header and
    // <stdint.h> (the dither's uint32_t; a freestanding header, no library code).
    const std::string code = std::regex_replace(ctrl + params, std::regex("/\\*[^*]*\\*+([^/*][^*]*\\*+)*/"), "");
    EXPECT_EQ(code.find('/'), std::string::npos) << d.config.name;
    std::smatch m;
    std::string rest = code;
    int includes = 0;
    while (std::regex_search(rest, m, std::regex("#include [<\"]([^>\"]*)[>\"]"))) {
      EXPECT_TRUE(m[1].str() == params_header_name(d) || m[1].str() == "stdint.h") << m[1].str();
      ++includes;
      rest = m.suffix();
    }
    EXPECT_EQ(includes, 2);
    for (const char* banned : {"malloc", "free(", "sqrt", "fabs", "exp(", "math.h", "stdlib.h", "static float",
                               "static double"})
      EXPECT_EQ(code.find(banned), std::string::npos) << banned;
  }
}

TEST(CodegenHeader, RejectsWhatItCannotRepresent) {
  Design d = design_from_config("paper.json");
  Design bad_grid = d;
  bad_grid.realization.schedule.vin_V[3] += 1.0;  // not uniform
  EXPECT_THROW(params_header(bad_grid, Precision::Float), std::invalid_argument);
  Design bad_size = d;
  bad_size.realization.schedule.h.pop_back();
  EXPECT_THROW(controller_header(bad_size, Precision::Float), std::invalid_argument);
  Design bad_P = d;
  bad_P.P(0, 1) = std::nan("");
  EXPECT_THROW(params_header(bad_P, Precision::Float), std::invalid_argument);
  EXPECT_THROW(sample_estimator(d.config.circuit, d.realization.estimator, 0.0), std::invalid_argument);
}

// Golden files: the paper and polynomial designs' headers (float, the default) are checked in;
// any change of the emitted code shows up in review. Regenerate with
//   BOOSTDESIGN_UPDATE_GOLDEN=1 ./build/tests/test_codegen --gtest_filter='CodegenGolden.*'
TEST(CodegenGolden, HeadersMatchTheCheckedInFiles) {
  const bool update = std::getenv("BOOSTDESIGN_UPDATE_GOLDEN") != nullptr;
  std::vector<std::string> written;
  // The bundled configs, and the multi-rate variants the multi-rate SIL test compiles
  // (tests/codegen/configs: the paper's and led_5to12's designs at slow dividers 1, 10, 100), and
  // the paper's with a measurement chain (12-bit ADCs, one-period delay: the banner's timing), and
  // asbuilt_12to24 with ADCs and a two-period delay (ESR: the measurement map on the applied σ).
  const std::vector<std::string> configs = {"configs/paper.json",
                                            "configs/polynomial.json",
                                            "configs/asbuilt_12to24.json",
                                            "configs/asbuilt_light_12to24.json",
                                            "configs/deadtime_12to24.json",
                                            "tests/codegen/configs/paper_n10.json",
                                            "tests/codegen/configs/paper_n100.json",
                                            "tests/codegen/configs/led_n1.json",
                                            "tests/codegen/configs/led_n10.json",
                                            "tests/codegen/configs/led_n100.json",
                                            "tests/codegen/configs/paper_adc12.json",
                                            "tests/codegen/configs/asbuilt_delay.json"};
  for (const std::string& config : configs) {
    const Design& d = design_from_json(slurp(source_path(config)));
    const std::pair<std::string, std::string> files[] = {
        {params_header_name(d), params_header(d, Precision::Float)},
        {controller_header_name(d), controller_header(d, Precision::Float)},
    };
    for (const auto& [name, text] : files) {
      const std::string path = source_path("tests/codegen/golden/" + name);
      if (update) {
        write_file_atomic(path, text);
        written.push_back(path);
        continue;
      }
      const std::string golden = slurp(path);
      ASSERT_FALSE(golden.empty()) << path << " missing: run with BOOSTDESIGN_UPDATE_GOLDEN=1";
      if (golden != text) {
        // Report the first differing line to make the review easy.
        std::istringstream a(golden), b(text);
        std::string la, lb;
        int line = 1;
        while (std::getline(a, la) && std::getline(b, lb) && la == lb) ++line;
        ADD_FAILURE() << name << " differs from the golden file at line " << line << ":\n  golden:    " << la
                      << "\n  generated: " << lb << "\n(regenerate with BOOSTDESIGN_UPDATE_GOLDEN=1)";
      }
    }
  }
  // Update mode rewrites the tree, so it must never pass: a run with the variable set (in CI or
  // by accident) would otherwise accept any generator change silently.
  if (update) {
    std::string list;
    for (const std::string& p : written) list += "\n  " + p;
    FAIL() << "BOOSTDESIGN_UPDATE_GOLDEN is set: rewrote " << written.size() << " golden files (review the diff, "
           << "then run again without it):" << list;
  }
}
