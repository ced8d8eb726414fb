#include "jamode/integrate/event_locator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace jamode {

namespace {

// Illinois (regula falsi with the stale end's value halved) on a bracket
// [a, b] with g(a) on the old side and g(b) on the new side, whose sign is
// `side`: shrinks it to width tol. Trial points stay tol/2 inside the
// bracket, as SUNDIALS' own root finder keeps them, so every iteration makes
// progress even when regula falsi stalls at one end.
template <class G>
void illinois(G&& g, double& a, double ga, double& b, double gb, double side, double tol) {
  int moved = 0;  // the end that moved last: -1 a, +1 b
  for (int iteration = 0; iteration < 200 && b - a > tol; ++iteration) {
    double t = b - gb * (b - a) / (gb - ga);
    const double lo = a + 0.5 * tol, hi = b - 0.5 * tol;
    if (!(t > lo)) t = lo;  // also catches a NaN from equal values
    if (!(t < hi)) t = hi;
    const double gt = g(t);
    if (gt * side > 0.0) {
      b = t;
      gb = gt;
      if (moved == 1) ga *= 0.5;
      moved = 1;
    } else {
      a = t;
      ga = gt;
      if (moved == -1) gb *= 0.5;
      moved = -1;
    }
  }
}

}  // namespace

void EventLocator::arm(const DiskSystem& system, double t, const double* y) {
  direction_ = system.root_directions();
  t_old_ = t;
  y_old_.assign(y, y + system.size());
  g_old_.resize(system.n_roots());
  system.roots(t, y, g_old_.data());
}

bool EventLocator::crossed(std::size_t r, double g) const {
  const int d = direction_[r];
  const double g0 = g_old_[r];
  if (d > 0) return g0 < 0.0 && g > 0.0;
  if (d < 0) return g0 > 0.0 && g < 0.0;
  return (g0 < 0.0 && g > 0.0) || (g0 > 0.0 && g < 0.0);
}

bool EventLocator::apply_next_event(DiskSystem& system, double& t, const double* y_new,
                                    const DenseOutput& dense, EventOutcome& outcome) {
  if (!locate(system, t, y_new, dense)) return false;
  t = t_root_;
  outcome = system.handle_events(t_root_, y_root_.data(), found_.data());
  return true;
}

void EventLocator::ensure_slopes(const DiskSystem& system, double t_new, const double* y_new) {
  if (have_slopes_) return;
  const std::size_t n = system.size();
  f_old_.resize(n);
  f_new_.resize(n);
  system.rhs(t_old_, y_old_.data(), f_old_.data());
  system.rhs(t_new, y_new, f_new_.data());
  have_slopes_ = true;
}

const double* EventLocator::hermite4(const DiskSystem& system, double t_new, const double* y_new,
                                     double t) {
  // arkode_interp.c, arkInterpEvaluate_Hermite, degree 4, d = 0, with
  // tau = (t - t_new) / h in [-1, 0] and X = (y_old, y_new, f_old, f_new, f_a).
  const std::size_t n = system.size();
  const double h = t_new - t_old_;
  y_dense_.resize(n);
  if (!have_fa_) {
    // f_a: the right-hand side on the cubic at tau = -1/3.
    const double tau = -1.0 / 3.0, tau2 = tau * tau, tau3 = tau * tau2;
    const double a0 = 3.0 * tau2 + 2.0 * tau3, a1 = 1.0 - 3.0 * tau2 - 2.0 * tau3;
    const double a2 = h * (tau2 + tau3), a3 = h * (tau + 2.0 * tau2 + tau3);
    for (std::size_t e = 0; e < n; ++e)
      y_dense_[e] = a0 * y_old_[e] + a1 * y_new[e] + a2 * f_old_[e] + a3 * f_new_[e];
    f_a_.resize(n);
    system.rhs(t_new - h / 3.0, y_dense_.data(), f_a_.data());
    have_fa_ = true;
  }
  const double tau = (t - t_new) / h, tau2 = tau * tau, tau3 = tau * tau2, tau4 = tau * tau3;
  const double a0 = -6.0 * tau2 - 16.0 * tau3 - 9.0 * tau4;
  const double a1 = 1.0 + 6.0 * tau2 + 16.0 * tau3 + 9.0 * tau4;
  const double a2 = h * 0.25 * (-5.0 * tau2 - 14.0 * tau3 - 9.0 * tau4);
  const double a3 = h * (tau + 2.0 * tau2 + tau3);
  const double a4 = h * 27.0 * 0.25 * (-tau4 - 2.0 * tau3 - tau2);
  for (std::size_t e = 0; e < n; ++e)
    y_dense_[e] = a0 * y_old_[e] + a1 * y_new[e] + a2 * f_old_[e] + a3 * f_new_[e] +
                  a4 * f_a_[e];
  return y_dense_.data();
}

bool EventLocator::locate(const DiskSystem& system, double t_new, const double* y_new,
                          const DenseOutput& solver_dense) {
  have_slopes_ = have_fa_ = false;
  const DenseOutput own = [&](double t) { ensure_slopes(system, t_new, y_new);
                                           return hermite4(system, t_new, y_new, t); };
  const DenseOutput& dense = interpolant_ == Interpolant::hermite4 ? own : solver_dense;
  const std::size_t n = system.size();
  const std::size_t m = system.n_roots();
  g_new_.resize(m);
  system.roots(t_new, y_new, g_new_.data());
  crossed_.clear();
  for (std::size_t r = 0; r < m; ++r)
    if (crossed(r, g_new_[r])) crossed_.push_back(r);
  if (crossed_.empty()) {
    t_old_ = t_new;
    y_old_.assign(y_new, y_new + n);
    std::swap(g_old_, g_new_);
    return false;
  }

  const double t_old = t_old_;
  const double h = t_new - t_old;
  const double tol = 100.0 * std::numeric_limits<double>::epsilon() * (std::fabs(t_new) + std::fabs(h));
  auto side = [&](std::size_t r) { return static_cast<double>(direction_[r]); };
  auto dense_root = [&](std::size_t r, double t) {
    ++dense_evals_;
    return system.root_value(r, t, dense(t));
  };

  // Local roots on a cubic Hermite interpolant of the entries they read.
  // y_root serves as the buffer: its other entries are never read.
  std::size_t first = m;
  double t_first = t_new;
  std::vector<double>& y_root = y_root_;
  y_root.assign(y_new, y_new + n);
  local_.assign(crossed_.size(), 0);
  for (std::size_t k = 0; k < crossed_.size(); ++k) {
    const std::size_t r = crossed_[k];
    inputs_.clear();
    if (!system.root_inputs(r, inputs_)) continue;
    local_[k] = 1;
    ensure_slopes(system, t_new, y_new);
    auto cubic = [&](double t) {
      const double s = (t - t_old) / h, s2 = s * s, s3 = s2 * s;
      const double h00 = 2 * s3 - 3 * s2 + 1, h10 = (s3 - 2 * s2 + s) * h;
      const double h01 = 3 * s2 - 2 * s3, h11 = (s3 - s2) * h;
      for (const std::size_t e : inputs_)
        y_root[e] = h00 * y_old_[e] + h10 * f_old_[e] + h01 * y_new[e] + h11 * f_new_[e];
      return system.root_value(r, t, y_root.data());
    };
    double a = t_old, b = t_new;
    illinois(cubic, a, g_old_[r], b, g_new_[r], side(r), tol);
    if (first == m || b < t_first) {
      first = r;
      t_first = b;
    }
  }

  // The earliest, refined on the dense output in a bracket around its
  // estimate, widened (by 100x each time) until it brackets; the step's
  // ends always do.
  double t_star = t_new;
  if (first < m) {
    const double s = side(first);
    auto value = [&](double t) {
      if (t <= t_old) return g_old_[first];
      if (t >= t_new) return g_new_[first];
      return dense_root(first, t);
    };
    double delta = std::max(1e-6 * std::fabs(h), tol);
    double a = std::max(t_old, t_first - delta), b = std::min(t_new, t_first + delta);
    double ga = value(a), gb = value(b);
    while (!(ga * s < 0.0)) {  // the root lies before a
      b = a;
      gb = ga;
      delta *= 100.0;
      a = std::max(t_old, t_first - delta);
      ga = value(a);
    }
    while (!(gb * s > 0.0)) {  // the root lies after b
      a = b;
      ga = gb;
      delta *= 100.0;
      b = std::min(t_new, t_first + delta);
      gb = value(b);
    }
    illinois([&](double t) { return dense_root(first, t); }, a, ga, b, gb, s, tol);
    t_star = b;
  }

  // Non-local roots: located only if one has crossed by t_star already.
  for (std::size_t k = 0; k < crossed_.size(); ++k) {
    if (local_[k]) continue;
    const std::size_t r = crossed_[k];
    const double g_star = t_star < t_new ? dense_root(r, t_star) : g_new_[r];
    if (!(g_star * side(r) > 0.0)) continue;
    double a = t_old, b = t_star;
    illinois([&](double t) { return dense_root(r, t); }, a, g_old_[r], b, g_star, side(r), tol);
    t_star = b;
    first = r;
  }

  // Every root that has crossed by t_star is applied there.
  if (t_star < t_new) {
    const double* y_star = dense(t_star);
    ++dense_evals_;
    y_root.assign(y_star, y_star + n);
  } else {
    y_root.assign(y_new, y_new + n);
  }
  system.roots(t_star, y_root.data(), g_new_.data());
  found_.assign(m, 0);
  bool any = false;
  for (const std::size_t r : crossed_)
    if (crossed(r, g_new_[r])) {
      found_[r] = 1;
      any = true;
    }
  // root_value and roots() share their formulas; this only guards the
  // event that set t_star against a disagreement in the last digit.
  if (!any) found_[first] = 1;
  t_root_ = t_star;
  return true;
}

}  // namespace jamode
