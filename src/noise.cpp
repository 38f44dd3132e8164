#include "noise.hpp"

#include <cmath>
#include <stdexcept>

namespace boostdesign {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
}  // namespace

NormalSource::NormalSource(std::uint64_t seed) : rng_(seed) {
  // Marsaglia & Tsang (2000), zigset for the normal density with 128 strips.
  const double m1 = 2147483648.0;  // 2^31
  const double vn = 9.91256303526217e-3;
  double dn = 3.442619855899, tn = dn;
  const double q = vn / std::exp(-0.5 * dn * dn);
  kn_[0] = static_cast<std::uint32_t>((dn / q) * m1);
  kn_[1] = 0;
  wn_[0] = q / m1;
  wn_[127] = dn / m1;
  fn_[0] = 1.0;
  fn_[127] = std::exp(-0.5 * dn * dn);
  for (int i = 126; i >= 1; --i) {
    dn = std::sqrt(-2.0 * std::log(vn / dn + std::exp(-0.5 * dn * dn)));
    kn_[i + 1] = static_cast<std::uint32_t>((dn / tn) * m1);
    tn = dn;
    fn_[i] = std::exp(-0.5 * dn * dn);
    wn_[i] = dn / m1;
  }
}

double NormalSource::tail(std::int32_t hz, unsigned iz) {
  constexpr double r = 3.442619855899;  // start of the tail
  for (;;) {
    const double x = hz * wn_[iz];
    if (iz == 0) {  // base strip: sample the tail beyond r (Marsaglia 1964)
      double xt = 0.0, y = 0.0;
      do {
        xt = -std::log(uniform()) / r;
        y = -std::log(uniform());
      } while (y + y < xt * xt);
      return hz > 0 ? r + xt : -r - xt;
    }
    if (fn_[iz] + uniform() * (fn_[iz - 1] - fn_[iz]) < std::exp(-0.5 * x * x)) return x;
    const std::uint64_t u = rng_();
    hz = static_cast<std::int32_t>(static_cast<std::uint32_t>(u));
    iz = static_cast<unsigned>(u >> 32) & 127u;
    const std::uint32_t ahz = hz < 0 ? 0u - static_cast<std::uint32_t>(hz) : static_cast<std::uint32_t>(hz);
    if (ahz < kn_[iz]) return hz * wn_[iz];
  }
}

NoiseGenerator::NoiseGenerator(double power, double highpass_Hz, double Ts_s, std::uint64_t seed)
    : normal_(seed) {
  if (!(power >= 0.0) || !(Ts_s > 0.0) || !(highpass_Hz >= 0.0))
    throw std::invalid_argument("NoiseGenerator: needs power >= 0, Ts > 0, highpass >= 0");
  sigma_ = std::sqrt(power / Ts_s);  // DESIGN.md §6: per-sample variance = power / Ts
  if (highpass_Hz > 0.0) {
    a_ = std::exp(-kTwoPi * highpass_Hz * Ts_s);
    one_minus_a_ = -std::expm1(-kTwoPi * highpass_Hz * Ts_s);  // 1 - a without cancellation
  } else {
    a_ = 1.0;  // no high-pass: the low-pass state stays at 0
    one_minus_a_ = 0.0;
  }
}

void NoiseGenerator::refill() {
  // Locals: the stores to block_ may not alias them, so the recurrence stays in registers.
  const double sigma = sigma_, a = a_, b = one_minus_a_;
  double lowpass = lowpass_;
  for (double& y : block_) {
    const double w = sigma * normal_.next();
    y = w - lowpass;
    lowpass = a * lowpass + b * w;
  }
  lowpass_ = lowpass;
  pos_ = 0;
}

}  // namespace boostdesign
