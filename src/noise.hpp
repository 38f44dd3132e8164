// Measurement noise of DESIGN.md §6: band-limited white noise, first-order high-pass.
#pragma once

#include <cmath>
#include <cstdint>

namespace boostdesign {

// Uniform 64-bit words: xoshiro256** (Blackman & Vigna, "Scrambled linear pseudorandom number
// generators", ACM TOMS 47(4), 2021), its state filled from the seed by SplitMix64 as the authors
// recommend. Chosen over std::mt19937_64 for speed (a few integer operations per word, no
// 312-word refill): the simulator draws one word per 50 ns step.
class Xoshiro256 {
 public:
  explicit Xoshiro256(std::uint64_t seed) {
    for (std::uint64_t& w : s_) w = splitmix64(seed);
  }
  std::uint64_t operator()() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // SplitMix64 (Steele, Lea & Flood 2014): advances x and returns the next mixed word.
  static std::uint64_t splitmix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4] = {0, 0, 0, 0};
};

// Standard normal deviates through the ziggurat method of Marsaglia & Tsang ("The Ziggurat
// Method for Generating Random Variables", J. Stat. Software 5(8), 2000; 128 strips), written out
// here: std::normal_distribution differs between standard libraries, this gives the same bytes
// wherever std::exp and std::log agree (IEEE-754 hosts with glibc). The fast path (≈ 99 % of
// draws) is one 64-bit draw, a compare and a multiply.
class NormalSource {
 public:
  explicit NormalSource(std::uint64_t seed);
  double next() {
    const std::uint64_t u = rng_();
    const std::int32_t hz = static_cast<std::int32_t>(static_cast<std::uint32_t>(u));
    const unsigned iz = static_cast<unsigned>(u >> 32) & 127u;
    const std::uint32_t ahz = hz < 0 ? 0u - static_cast<std::uint32_t>(hz) : static_cast<std::uint32_t>(hz);
    if (ahz < kn_[iz]) return hz * wn_[iz];
    return tail(hz, iz);
  }

 private:
  double tail(std::int32_t hz, unsigned iz);  // wedges and the base strip's tail
  // 53 random bits -> (0, 1) on the double grid.
  double uniform() { return (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53; }
  Xoshiro256 rng_;
  std::uint32_t kn_[128];
  double wn_[128], fn_[128];
};

// ν_k = HP(w)_k, w_k ~ N(0, power / Ts) i.i.d. (band-limited white noise of the given power).
// The high-pass H(s) = s / (s + ωc) is discretised exactly for an input held over each sample
// (zero-order hold): y_k = w_k - l_k, l_{k+1} = a l_k + (1 - a) w_k, a = exp(-ωc Ts), with l the
// state of the complementary low-pass ωc / (s + ωc). highpass_Hz = 0 leaves the noise white.
// Discrete transfer function: H(z) = (1 - z^-1) / (1 - a z^-1); output variance 2 σ² / (1 + a).
class NoiseGenerator {
 public:
  NoiseGenerator(double power, double highpass_Hz, double Ts_s, std::uint64_t seed);
  // Deviates are made kBlock at a time (refill): a tight loop of its own, out of the simulator's
  // step, which keeps the step loop short; the sequence is the same as one at a time.
  double next() {
    if (pos_ == kBlock) refill();
    return block_[pos_++];
  }
  double sample_std() const { return sigma_; }  // σ = sqrt(power / Ts) of the white input
  double pole() const { return a_; }            // a = exp(-ωc Ts)

 private:
  NormalSource normal_;
  double sigma_ = 0.0;
  double a_ = 0.0;
  double one_minus_a_ = 1.0;
  double lowpass_ = 0.0;
  static constexpr int kBlock = 256;
  void refill();
  int pos_ = kBlock;
  double block_[kBlock] = {};
};

}  // namespace boostdesign
