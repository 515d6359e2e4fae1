#pragma once
// Standard normal variates by the ziggurat method (Marsaglia & Tsang, 2000; 128 layers), for
// the ADC's noise. std::normal_distribution draws a logarithm and a square root for every two
// variates (the polar method): about 200 instructions a sample, the largest cost of the
// controller's lock-step cycle after the control law. The ziggurat returns from its first test
// ~99 % of the time with a multiply and a compare. Exact in distribution (the tail beyond the
// base layer is sampled exactly); deterministic for a seeded generator. The layer index and the
// value come from different bits of one 64-bit draw, so they are independent.
#include <array>
#include <cmath>
#include <cstdint>
#include <random>

namespace hil::daq {

class ZigguratNormal {
 public:
  ZigguratNormal() noexcept : t_(&tables()) {}

  /// @rt One N(0, 1) variate from g (a 64-bit engine).
  double operator()(std::mt19937_64& g) noexcept {
    for (;;) {
      const std::uint64_t u = g();
      const auto i = static_cast<std::size_t>(u & 127u);
      const auto hz = static_cast<std::int32_t>(static_cast<std::uint32_t>(u >> 32));
      const double x = static_cast<double>(hz) * t_->w[i];
      if (static_cast<std::uint32_t>(std::abs(static_cast<std::int64_t>(hz))) < t_->k[i]) return x;
      if (i == 0) return tail(g, hz > 0);
      // The wedge between layer i and the curve: accept under the density.
      if (t_->f[i] + uniform(g) * (t_->f[i - 1] - t_->f[i]) < std::exp(-0.5 * x * x)) return x;
    }
  }

 private:
  static constexpr double kR = 3.442619855899;       // the base layer's edge
  static constexpr double kV = 9.91256303526217e-3;  // each layer's area
  static constexpr double kM = 2147483648.0;         // 2^31: the scale of hz

  static double uniform(std::mt19937_64& g) noexcept {  // (0, 1)
    return (static_cast<double>(g() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  // Beyond kR: Marsaglia's exact method for the normal tail.
  static double tail(std::mt19937_64& g, bool positive) noexcept {
    double x = 0.0, y = 0.0;
    do {
      x = -std::log(uniform(g)) / kR;
      y = -std::log(uniform(g));
    } while (y + y < x * x);
    return positive ? kR + x : -kR - x;
  }
  struct Tables {
    std::array<std::uint32_t, 128> k{};
    std::array<double, 128> w{};
    std::array<double, 128> f{};
  };
  // One set for every channel (built on first use, before any loop runs).
  static const Tables& tables() noexcept {
    static const Tables t = make_tables();
    return t;
  }
  static Tables make_tables() noexcept {
    Tables z;
    auto& k_ = z.k;
    auto& w_ = z.w;
    auto& f_ = z.f;
    double d = kR, t = kR;
    const double q = kV / std::exp(-0.5 * d * d);
    k_[0] = static_cast<std::uint32_t>((d / q) * kM);
    k_[1] = 0;
    w_[0] = q / kM;
    w_[127] = d / kM;
    f_[0] = 1.0;
    f_[127] = std::exp(-0.5 * d * d);
    for (int i = 126; i >= 1; --i) {
      d = std::sqrt(-2.0 * std::log(kV / d + std::exp(-0.5 * d * d)));
      k_[static_cast<std::size_t>(i) + 1] = static_cast<std::uint32_t>((d / t) * kM);
      t = d;
      f_[static_cast<std::size_t>(i)] = std::exp(-0.5 * d * d);
      w_[static_cast<std::size_t>(i)] = d / kM;
    }
    return z;
  }
  const Tables* t_;
};

}  // namespace hil::daq
