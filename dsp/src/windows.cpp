// Windows (DFT-even) and their gains; see windows.hpp.
#include "drn/dsp/windows.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "drn/data/errors.hpp"

namespace drn {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Generalised cosine window sum_k (-1)^k a_k cos(2 pi k n / N), DFT-even.
void fill_cosine_sum(std::span<float> out, std::span<const double> a) {
  const double n_total = static_cast<double>(out.size());
  for (std::size_t n = 0; n < out.size(); ++n) {
    double w = 0.0;
    double sign = 1.0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      w += sign * a[k] * std::cos(kTwoPi * static_cast<double>(k * n) / n_total);
      sign = -sign;
    }
    out[n] = static_cast<float>(w);
  }
}

}  // namespace

std::vector<double> taylor_coefficients(int nbar, double sidelobe_db) {
  if (nbar < 1) throw ConfigError("Taylor window: nbar = " + std::to_string(nbar) + ", expected >= 1");
  if (!(sidelobe_db > 0.0) || !std::isfinite(sidelobe_db)) {
    throw ConfigError("Taylor window: sidelobe level = " + std::to_string(sidelobe_db) +
                      " dB, expected a positive number of dB below the mainlobe");
  }
  const double eta = std::pow(10.0, sidelobe_db / 20.0);
  const double a = std::acosh(eta) / std::numbers::pi;
  const double a2 = a * a;
  const double nb = static_cast<double>(nbar);
  const double sigma2 = nb * nb / (a2 + (nb - 0.5) * (nb - 0.5));
  std::vector<double> f(static_cast<std::size_t>(nbar - 1));
  for (int m = 1; m < nbar; ++m) {
    const double m2 = static_cast<double>(m) * m;
    double num = 1.0;
    double den = 1.0;
    for (int i = 1; i < nbar; ++i) {
      const double ih = i - 0.5;
      num *= 1.0 - m2 / (sigma2 * (a2 + ih * ih));
      if (i != m) den *= 1.0 - m2 / (static_cast<double>(i) * i);
    }
    const double sign = (m % 2 == 1) ? 1.0 : -1.0;
    f[static_cast<std::size_t>(m - 1)] = sign * num / (2.0 * den);
  }
  return f;
}

void fill_window(const WindowSpec& spec, std::span<float> out) {
  if (out.empty()) throw ConfigError("window length 0, expected >= 1");
  switch (spec.kind) {
    case WindowKind::kRectangular:
      for (auto& w : out) w = 1.0f;
      return;
    case WindowKind::kHann: {
      const double a[] = {0.5, 0.5};
      fill_cosine_sum(out, a);
      return;
    }
    case WindowKind::kHamming: {
      const double a[] = {0.54, 0.46};
      fill_cosine_sum(out, a);
      return;
    }
    case WindowKind::kBlackman: {
      const double a[] = {0.42, 0.5, 0.08};
      fill_cosine_sum(out, a);
      return;
    }
    case WindowKind::kBlackmanHarris: {
      const double a[] = {0.35875, 0.48829, 0.14128, 0.01168};
      fill_cosine_sum(out, a);
      return;
    }
    case WindowKind::kTaylor: {
      const auto f = taylor_coefficients(spec.taylor_nbar, spec.taylor_sidelobe_db);
      const std::size_t n_total = out.size();
      if (2 * f.size() >= n_total) {
        throw ConfigError("Taylor window: nbar = " + std::to_string(spec.taylor_nbar) +
                          " too large for length " + std::to_string(n_total) +
                          ", expected 2 (nbar - 1) < length");
      }
      const double half = static_cast<double>(n_total) / 2.0;
      for (std::size_t n = 0; n < n_total; ++n) {
        const double x = (static_cast<double>(n) - half) / static_cast<double>(n_total);
        double w = 1.0;
        for (std::size_t m = 0; m < f.size(); ++m) w += 2.0 * f[m] * std::cos(kTwoPi * (m + 1.0) * x);
        out[n] = static_cast<float>(w);
      }
      return;
    }
  }
  throw ConfigError("unknown window kind");
}

std::vector<float> make_window(const WindowSpec& spec, std::size_t length) {
  std::vector<float> w(length);
  fill_window(spec, w);
  return w;
}

WindowGains window_gains(std::span<const float> window) {
  WindowGains g;
  for (float w : window) {
    g.sum += w;
    g.sum_squares += static_cast<double>(w) * w;
  }
  const double n = static_cast<double>(window.size());
  if (n == 0.0) return g;
  g.coherent_gain = g.sum / n;
  g.noise_gain = g.sum_squares / n;
  g.enbw_bins = g.sum != 0.0 ? n * g.sum_squares / (g.sum * g.sum) : 0.0;
  return g;
}

WindowSpec parse_window(const std::string& text) {
  WindowSpec s;
  if (text == "rect" || text == "rectangular" || text == "none") s.kind = WindowKind::kRectangular;
  else if (text == "hann" || text == "hanning") s.kind = WindowKind::kHann;
  else if (text == "hamming") s.kind = WindowKind::kHamming;
  else if (text == "blackman") s.kind = WindowKind::kBlackman;
  else if (text == "blackman-harris" || text == "blackmanharris") s.kind = WindowKind::kBlackmanHarris;
  else if (text.rfind("taylor", 0) == 0) {
    s.kind = WindowKind::kTaylor;
    if (text.size() > 6) {
      // taylor:NBAR:SLL
      int nbar = 0;
      double sll = 0.0;
      char c1 = 0, c2 = 0;
      std::istringstream in(text.substr(6));
      if (!(in >> c1 >> nbar >> c2 >> sll) || c1 != ':' || c2 != ':' || !in.eof()) {
        throw ConfigError("window '" + text + "': expected taylor:NBAR:SLL_DB, e.g. taylor:4:30");
      }
      s.taylor_nbar = nbar;
      s.taylor_sidelobe_db = sll;
    }
    taylor_coefficients(s.taylor_nbar, s.taylor_sidelobe_db);  // validates
  } else {
    throw ConfigError("unknown window '" + text +
                      "'; expected rect, hann, hamming, blackman, blackman-harris, taylor or taylor:NBAR:SLL_DB");
  }
  return s;
}

std::string to_string(const WindowSpec& spec) {
  switch (spec.kind) {
    case WindowKind::kRectangular: return "rect";
    case WindowKind::kHann: return "hann";
    case WindowKind::kHamming: return "hamming";
    case WindowKind::kBlackman: return "blackman";
    case WindowKind::kBlackmanHarris: return "blackman-harris";
    case WindowKind::kTaylor: {
      std::ostringstream o;
      o << "taylor:" << spec.taylor_nbar << ":" << spec.taylor_sidelobe_db;
      return o.str();
    }
  }
  return "unknown";
}

}  // namespace drn
