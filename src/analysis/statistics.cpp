#include "jamode/analysis/statistics.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "jamode/core/error.hpp"

namespace jamode {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

std::string text(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

void require_finite(const std::vector<double>& x, const char* what) {
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i]))
      throw ConfigError(std::string(what) + ": sample " + std::to_string(i) + " is not finite (got " +
                        text(x[i]) + ")");
}

/// Sum of (x - mean)^2, two-pass so that a large common offset does not
/// cancel the spread.
double sum_squared_deviations(const std::vector<double>& x, double mean) {
  double s = 0.0;
  for (double v : x) s += (v - mean) * (v - mean);
  return s;
}

double mean_of(const std::vector<double>& x) {
  double s = 0.0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

void require_not_all_equal(const std::vector<double>& x, const char* what) {
  if (std::all_of(x.begin(), x.end(), [&](double v) { return v == x.front(); }))
    throw ConfigError(std::string(what) + ": all " + std::to_string(x.size()) +
                      " samples are equal (" + text(x.front()) + "); the spread is zero");
}

/// Bin index of `u` in [0, 1] (the position inside the range), the upper end
/// included in the last bin.
std::size_t bin_of(double u, std::size_t bins) {
  const auto k = static_cast<std::size_t>(std::floor(u * static_cast<double>(bins)));
  return std::min(k, bins - 1);
}

void check_bins(int bins, const char* what) {
  if (bins < 1) throw ConfigError(std::string(what) + ": bins must be >= 1 (got " + std::to_string(bins) + ")");
}

/// The profile-likelihood equation of the Weibull shape on y = x / max(x)
/// (0 < y <= 1, so y^k <= 1 for every k > 0): g(k) and g'(k).
struct WeibullProfile {
  const std::vector<double>& log_y;
  double mean_log_y;

  void evaluate(double k, double& g, double& dg) const {
    double s0 = 0, s1 = 0, s2 = 0;
    for (double l : log_y) {
      const double w = std::exp(k * l);
      s0 += w;
      s1 += w * l;
      s2 += w * l * l;
    }
    const double m1 = s1 / s0;
    g = m1 - 1.0 / k - mean_log_y;
    dg = s2 / s0 - m1 * m1 + 1.0 / (k * k);
  }
  double g(double k) const {
    double v, d;
    evaluate(k, v, d);
    return v;
  }
};

/// Root of the profile equation: a bracket [lo, hi] with g(lo) < 0 < g(hi),
/// then Newton steps that fall back to bisection when they would leave it.
/// g is increasing and its root unique (statistics.hpp), so this converges.
double solve_weibull_shape(const WeibullProfile& p, double guess, int& iterations) {
  double lo = guess, hi = guess;
  for (int i = 0; p.g(lo) > 0.0; ++i) {
    if (i > 2000) throw Error("fit_weibull: no lower bracket for the shape below " + text(lo));
    lo *= 0.5;
  }
  for (int i = 0; p.g(hi) < 0.0; ++i) {
    if (i > 2000) throw Error("fit_weibull: no upper bracket for the shape above " + text(hi));
    hi *= 2.0;
  }
  double k = std::clamp(guess, lo, hi);
  for (iterations = 1; iterations <= 200; ++iterations) {
    double g, dg;
    p.evaluate(k, g, dg);
    if (g == 0.0) return k;
    (g < 0.0 ? lo : hi) = k;
    double next = k - g / dg;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    // 1e-13 relative: well above roundoff in g (a sum of n terms), far below
    // any standard error the fit can report.
    if (std::fabs(next - k) <= 1e-13 * k) return next;
    k = next;
  }
  throw Error("fit_weibull: the shape did not converge in 200 iterations (last " + text(k) + ")");
}

}  // namespace

SampleSummary summarize(const std::vector<double>& x) {
  require_finite(x, "summarize");
  SampleSummary s;
  s.n = x.size();
  if (x.empty()) {
    s.mean = s.sd = s.se = s.min = s.max = nan;
    return s;
  }
  s.mean = mean_of(x);
  s.min = *std::min_element(x.begin(), x.end());
  s.max = *std::max_element(x.begin(), x.end());
  if (x.size() < 2) {
    s.sd = s.se = nan;
    return s;
  }
  const double n = static_cast<double>(x.size());
  s.sd = std::sqrt(sum_squared_deviations(x, s.mean) / (n - 1.0));
  s.se = s.sd / std::sqrt(n);
  return s;
}

// ---- histograms --------------------------------------------------------------

std::size_t Histogram::total() const {
  std::size_t t = below + above;
  for (std::size_t c : counts) t += c;
  return t;
}

double Histogram::density(std::size_t k) const {
  const std::size_t n = total();
  if (n == 0) return 0.0;
  return static_cast<double>(counts[k]) / (static_cast<double>(n) * (edges[k + 1] - edges[k]));
}

Histogram linear_histogram(const std::vector<double>& x, double lo, double hi, int bins) {
  check_bins(bins, "linear_histogram");
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi))
    throw ConfigError("linear_histogram: need finite lo < hi (got " + text(lo) + ", " + text(hi) + ")");
  require_finite(x, "linear_histogram");
  Histogram h;
  const auto nb = static_cast<std::size_t>(bins);
  h.counts.assign(nb, 0);
  for (std::size_t k = 0; k <= nb; ++k)
    h.edges.push_back(k == nb ? hi : lo + (hi - lo) * static_cast<double>(k) / bins);
  for (double v : x) {
    if (v < lo)
      ++h.below;
    else if (v > hi)
      ++h.above;
    else
      ++h.counts[bin_of((v - lo) / (hi - lo), nb)];
  }
  return h;
}

Histogram log_histogram(const std::vector<double>& x, double lo, double hi, int bins) {
  check_bins(bins, "log_histogram");
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo > 0.0 && lo < hi))
    throw ConfigError("log_histogram: need finite 0 < lo < hi (got " + text(lo) + ", " + text(hi) + ")");
  require_finite(x, "log_histogram");
  Histogram h;
  h.logarithmic = true;
  const auto nb = static_cast<std::size_t>(bins);
  h.counts.assign(nb, 0);
  const double log_lo = std::log(lo), span = std::log(hi) - log_lo;
  for (std::size_t k = 0; k <= nb; ++k)
    h.edges.push_back(k == 0 ? lo : k == nb ? hi : std::exp(log_lo + span * static_cast<double>(k) / bins));
  for (double v : x) {
    if (!(v >= lo))  // also v <= 0
      ++h.below;
    else if (v > hi)
      ++h.above;
    else
      ++h.counts[bin_of((std::log(v) - log_lo) / span, nb)];
  }
  return h;
}

Histogram linear_histogram(const std::vector<double>& x, int bins) {
  require_finite(x, "linear_histogram");
  if (x.empty()) return linear_histogram(x, 0.0, 1.0, bins);
  const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
  if (*lo == *hi) return linear_histogram(x, *lo - 0.5, *hi + 0.5, bins);
  return linear_histogram(x, *lo, *hi, bins);
}

Histogram log_histogram_decades(const std::vector<double>& x, int per_decade) {
  check_bins(per_decade, "log_histogram_decades");
  require_finite(x, "log_histogram_decades");
  double min_positive = std::numeric_limits<double>::infinity(), max_positive = 0.0;
  for (double v : x)
    if (v > 0.0) {
      min_positive = std::min(min_positive, v);
      max_positive = std::max(max_positive, v);
    }
  int first = -3, last = 0;
  if (max_positive > 0.0) {
    first = static_cast<int>(std::floor(std::log10(min_positive)));
    last = std::max(first + 1, static_cast<int>(std::ceil(std::log10(max_positive))));
  }
  return log_histogram(x, std::pow(10.0, first), std::pow(10.0, last), per_decade * (last - first));
}

// ---- fits --------------------------------------------------------------------

double GaussianFit::pdf(double x) const {
  const double u = (x - mean) / sd;
  return std::exp(-0.5 * u * u) / (sd * std::sqrt(2.0 * M_PI));
}

GaussianFit fit_gaussian(const std::vector<double>& x) {
  if (x.size() < 2)
    throw ConfigError("fit_gaussian: needs at least 2 samples (got " + std::to_string(x.size()) + ")");
  require_finite(x, "fit_gaussian");
  require_not_all_equal(x, "fit_gaussian");
  GaussianFit f;
  f.n = x.size();
  const double n = static_cast<double>(x.size());
  f.mean = mean_of(x);
  f.sd = std::sqrt(sum_squared_deviations(x, f.mean) / n);
  // Inverse Fisher information of (mu, sigma): diag(sigma^2 / n, sigma^2 / (2 n)).
  f.mean_se = f.sd / std::sqrt(n);
  f.sd_se = f.sd / std::sqrt(2.0 * n);
  f.log_likelihood = -0.5 * n * (std::log(2.0 * M_PI * f.sd * f.sd) + 1.0);
  return f;
}

double WeibullFit::pdf(double x) const {
  if (x <= 0.0) return 0.0;
  const double u = x / scale;
  return shape / scale * std::pow(u, shape - 1.0) * std::exp(-std::pow(u, shape));
}

WeibullFit fit_weibull(const std::vector<double>& x) {
  if (x.size() < 2)
    throw ConfigError("fit_weibull: needs at least 2 samples (got " + std::to_string(x.size()) + ")");
  require_finite(x, "fit_weibull");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!(x[i] > 0.0))
      throw ConfigError("fit_weibull: samples must be > 0 (sample " + std::to_string(i) + " is " +
                        text(x[i]) + ")");
  require_not_all_equal(x, "fit_weibull");

  const double n = static_cast<double>(x.size());
  const double x_max = *std::max_element(x.begin(), x.end());
  std::vector<double> log_y(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) log_y[i] = std::log(x[i] / x_max);
  const double mean_log_y = mean_of(log_y);
  const WeibullProfile profile{log_y, mean_log_y};

  // Starting guess: sd(ln x) = pi / (k sqrt 6) for a Weibull sample.
  const double sd_log = std::sqrt(sum_squared_deviations(log_y, mean_log_y) / n);
  WeibullFit f;
  f.n = x.size();
  f.shape = solve_weibull_shape(profile, M_PI / (std::sqrt(6.0) * sd_log), f.iterations);
  const double k = f.shape;
  double sum_yk = 0.0;
  for (double l : log_y) sum_yk += std::exp(k * l);
  f.scale = x_max * std::pow(sum_yk / n, 1.0 / k);
  const double lambda = f.scale;

  // Observed information -d2(log L) at the estimate, with t = (x/lambda)^k
  // and L = ln(x/lambda); log L = n ln k - n k ln lambda + (k-1) sum ln x - sum t.
  const double log_ratio = std::log(x_max / lambda);
  double sum_t = 0, sum_tl = 0, sum_tll = 0, sum_log_x = 0;
  for (double l : log_y) {
    const double ll = l + log_ratio;
    const double t = std::exp(k * ll);
    sum_t += t;
    sum_tl += t * ll;
    sum_tll += t * ll * ll;
    sum_log_x += l + std::log(x_max);
  }
  Eigen::Matrix2d information;
  information(0, 0) = -(k / (lambda * lambda)) * (n - (k + 1.0) * sum_t);
  information(1, 1) = n / (k * k) + sum_tll;
  information(0, 1) = information(1, 0) = n / lambda - sum_t / lambda - (k / lambda) * sum_tl;
  const Eigen::LLT<Eigen::Matrix2d> llt(information);
  if (llt.info() != Eigen::Success)
    throw Error("fit_weibull: the observed information is not positive definite at lambda = " +
                text(lambda) + ", k = " + text(k));
  const Eigen::Matrix2d covariance = llt.solve(Eigen::Matrix2d::Identity());
  f.scale_se = std::sqrt(covariance(0, 0));
  f.shape_se = std::sqrt(covariance(1, 1));
  f.correlation = covariance(0, 1) / (f.scale_se * f.shape_se);
  f.log_likelihood = n * std::log(k) - n * k * std::log(lambda) + (k - 1.0) * sum_log_x - sum_t;
  return f;
}

}  // namespace jamode
