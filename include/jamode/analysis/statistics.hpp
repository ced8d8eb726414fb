// Ensemble statistics (SPEC section 7, "Fits"): summaries, histograms, and
// maximum-likelihood fits of a sample x_1 ... x_n.
//
// Summary: mean, sample standard deviation sd = sqrt(sum (x - mean)^2 / (n - 1))
// and standard error of the mean se = sd / sqrt(n).
//
// Gaussian fit: the maximum-likelihood estimates mu = mean and
// sigma = sqrt(sum (x - mean)^2 / n) (the 1/n, not the 1/(n-1), estimate),
// with the asymptotic standard errors from the inverse Fisher information,
// se(mu) = sigma / sqrt(n) and se(sigma) = sigma / sqrt(2 n).
//
// Weibull fit (x > 0): density f(x) = (k/lambda) (x/lambda)^(k-1) exp(-(x/lambda)^k).
// Setting d(log L)/d(lambda) = 0 gives lambda^k = mean(x^k); inserted in
// d(log L)/dk = 0 it leaves the profile equation for the shape alone,
//   g(k) = sum x^k ln x / sum x^k - 1/k - mean(ln x) = 0,
// whose left side increases strictly from -inf (k -> 0) to
// ln max(x) - mean(ln x) > 0 (k -> inf) unless every x is equal, so its root
// is unique. It is found by Newton's method kept inside a bracket, with a
// bisection step whenever Newton would leave it. The samples are divided by
// their maximum first (g does not change), so x^k never overflows. Standard
// errors come from the inverse of the observed information (minus the
// Hessian of log L at the estimate); they are asymptotic, good to O(1/n).
//
// Histograms count every sample exactly once: a value in [edge_k, edge_k+1)
// goes to bin k, the upper end of the range to the last bin, values outside
// the range to `below` / `above` (log bins: also every value <= 0 to
// `below`), so counts + below + above = sample size.
//
// Invalid input (too few samples, non-finite or non-positive values, bad
// ranges) throws ConfigError naming the problem and the value.
#pragma once

#include <cstddef>
#include <vector>

namespace jamode {

struct SampleSummary {
  std::size_t n = 0;
  double mean = 0;  ///< NaN when n = 0
  double sd = 0;    ///< sample standard deviation (n - 1); NaN when n < 2
  double se = 0;    ///< standard error of the mean, sd / sqrt(n); NaN when n < 2
  double min = 0;   ///< NaN when n = 0
  double max = 0;
};

/// Summary of the samples (any n, NaN fields where undefined). Throws
/// ConfigError on a non-finite sample.
SampleSummary summarize(const std::vector<double>& x);

struct Histogram {
  std::vector<double> edges;         ///< bins + 1 ascending edges
  std::vector<std::size_t> counts;   ///< one per bin
  std::size_t below = 0;             ///< samples under edges.front() (log bins: and <= 0)
  std::size_t above = 0;             ///< samples over edges.back()
  bool logarithmic = false;

  std::size_t bins() const { return counts.size(); }
  /// Every sample seen: sum of counts + below + above.
  std::size_t total() const;
  /// counts[k] / (total() * width of bin k): a probability density in x that
  /// integrates to the fraction of samples inside the range.
  double density(std::size_t k) const;
};

/// `bins` equal bins on [lo, hi]. Requires lo < hi (finite) and bins >= 1.
Histogram linear_histogram(const std::vector<double>& x, double lo, double hi, int bins);

/// `bins` bins of equal width in ln x on [lo, hi]. Requires 0 < lo < hi.
Histogram log_histogram(const std::vector<double>& x, double lo, double hi, int bins);

/// Linear bins spanning [min, max] of the samples (a unit-wide range around
/// the value when all are equal; [0, 1] when there are none).
Histogram linear_histogram(const std::vector<double>& x, int bins);

/// Log bins with edges on whole decades around the positive samples,
/// `per_decade` bins per decade (1e-3 ... 1 when there are none).
Histogram log_histogram_decades(const std::vector<double>& x, int per_decade);

struct GaussianFit {
  std::size_t n = 0;
  double mean = 0, mean_se = 0;
  double sd = 0, sd_se = 0;  ///< maximum-likelihood sigma (1/n)
  double log_likelihood = 0;
  double pdf(double x) const;
};

/// Needs n >= 2 samples that are not all equal.
GaussianFit fit_gaussian(const std::vector<double>& x);

struct WeibullFit {
  std::size_t n = 0;
  double scale = 0, scale_se = 0;  ///< lambda
  double shape = 0, shape_se = 0;  ///< k
  double correlation = 0;          ///< of the (lambda, k) estimates
  double log_likelihood = 0;
  int iterations = 0;              ///< of the shape solve
  double pdf(double x) const;
};

/// Needs n >= 2 positive, finite samples that are not all equal.
WeibullFit fit_weibull(const std::vector<double>& x);

}  // namespace jamode
