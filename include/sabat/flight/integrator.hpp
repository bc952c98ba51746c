#pragma once
// Generic one-step integrators for y' = f(t, y), with error control, dense
// output and event location. Nothing here knows about balloons: the state is
// any fixed-size vector type with +, scalar *, size() and operator[] (an
// Eigen column vector in the flight), and the right-hand side is any callable
// `State rhs(double t, const State& y)`.
//
// Methods:
//   dp5_step    Dormand & Prince 1980, "A family of embedded Runge-Kutta
//               formulae", J. Comput. Appl. Math. 6: the 5th-order solution
//               with the 4th-order embedded error estimate, 7 stages of which
//               the last is the derivative at the end (FSAL: it is the next
//               step's first stage). Global error O(h^5).
//   rk4_step    the classical 4th-order Runge-Kutta (global error O(h^4)),
//               plus the derivative at the end for the dense output.
//   hermite     cubic Hermite interpolation on [t0, t0 + h] from the values
//               and derivatives at both ends: interpolation error
//               h^4 max|y''''| / 384, O(h^4), continuous (C^1) across steps.
//               DP5's own quartic continuous extension is not used: the
//               flight's outputs were produced with this interpolant.
//   locate_crossing
//               the Illinois variant of false position (Dahlquist & Björck,
//               "Numerical Methods", 1974, §6.2) on a function of the step
//               fraction theta, for an event function that goes from > 0 at
//               theta = 0 to <= 0 at theta = 1. Superlinear (order ~1.44);
//               a bisection step replaces any false-position point that falls
//               outside the bracket.
//   StepSizeController
//               the standard controller h_new = h min(f_max, max(f_min,
//               0.9 err^(-1/5))) (Hairer, Nørsett & Wanner, "Solving ODEs I",
//               §II.4), with err the RMS of the error scaled by
//               atol_i + rtol_i max(|y0_i|, |y1_i|) (ErrorNorm).
//
// No function allocates: every temporary is a State on the stack.
#include <algorithm>
#include <cmath>

namespace sabat::flight {

//! One step from (t, y) to (t + h, y1).
template <class State>
struct StepResult {
  State y1;          //!< the state at the end of the step
  State f1;          //!< the derivative at the end (FSAL: the next step's first stage)
  double err = 0.0;  //!< scaled error norm (<= 1: accept); 0 for methods without an estimate
};

//! RMS of the error vector e scaled per component by
//! atol_i + rtol_i max(|y0_i|, |y1_i|) over `components` of them (0: all):
//! a component with an infinite atol_i adds 0 and is left out of the count
//! by setting components to the number of the others. The step is accepted
//! when <= 1.
template <class State>
struct ErrorNorm {
  State atol;          //!< absolute tolerance per component (state units)
  State rtol;          //!< relative tolerance per component [-]
  int components = 0;  //!< components counted in the mean (0: all)

  double operator()(const State& y0, const State& y1, const State& e) const {
    double sum = 0.0;
    const auto n = y0.size();
    for (decltype(y0.size()) i = 0; i < n; ++i) {
      const double sc = atol[i] + rtol[i] * std::max(std::fabs(y0[i]), std::fabs(y1[i]));
      const double q = e[i] / sc;
      sum += q * q;
    }
    const double err =
        std::sqrt(sum / static_cast<double>(components > 0 ? components : static_cast<int>(n)));
    return std::isfinite(err) ? err : 1e10;
  }
};

//! One Dormand-Prince 5(4) step. k1 = rhs(t, y) is given (FSAL); `stage`
//! evaluates stages 2-6 and `last` the derivative at the end (the caller may
//! use it to keep diagnostics of the end point). err is norm(y, y1, error
//! estimate).
template <class State, class Stage, class Last>
StepResult<State> dp5_step(Stage&& stage, Last&& last, double t, const State& y, const State& k1,
                           double h, const ErrorNorm<State>& norm) {
  static constexpr double a21 = 1.0 / 5.0;
  static constexpr double a31 = 3.0 / 40.0, a32 = 9.0 / 40.0;
  static constexpr double a41 = 44.0 / 45.0, a42 = -56.0 / 15.0, a43 = 32.0 / 9.0;
  static constexpr double a51 = 19372.0 / 6561.0, a52 = -25360.0 / 2187.0, a53 = 64448.0 / 6561.0,
                          a54 = -212.0 / 729.0;
  static constexpr double a61 = 9017.0 / 3168.0, a62 = -355.0 / 33.0, a63 = 46732.0 / 5247.0,
                          a64 = 49.0 / 176.0, a65 = -5103.0 / 18656.0;
  static constexpr double b1 = 35.0 / 384.0, b3 = 500.0 / 1113.0, b4 = 125.0 / 192.0,
                          b5 = -2187.0 / 6784.0, b6 = 11.0 / 84.0;
  // e_i = b_i - b*_i (5th minus 4th order weights).
  static constexpr double e1 = 71.0 / 57600.0, e3 = -71.0 / 16695.0, e4 = 71.0 / 1920.0,
                          e5 = -17253.0 / 339200.0, e6 = 22.0 / 525.0, e7 = -1.0 / 40.0;
  const State y2 = y + h * a21 * k1;
  const State k2 = stage(t + h / 5.0, y2);
  const State y3 = y + h * (a31 * k1 + a32 * k2);
  const State k3 = stage(t + 0.3 * h, y3);
  const State y4 = y + h * (a41 * k1 + a42 * k2 + a43 * k3);
  const State k4 = stage(t + 0.8 * h, y4);
  const State y5 = y + h * (a51 * k1 + a52 * k2 + a53 * k3 + a54 * k4);
  const State k5 = stage(t + 8.0 / 9.0 * h, y5);
  const State y6 = y + h * (a61 * k1 + a62 * k2 + a63 * k3 + a64 * k4 + a65 * k5);
  const State k6 = stage(t + h, y6);
  StepResult<State> r;
  r.y1 = y + h * (b1 * k1 + b3 * k3 + b4 * k4 + b5 * k5 + b6 * k6);
  r.f1 = last(t + h, r.y1);
  const State e = h * (e1 * k1 + e3 * k3 + e4 * k4 + e5 * k5 + e6 * k6 + e7 * r.f1);
  r.err = norm(y, r.y1, e);
  return r;
}

//! Same, with one right-hand side for every evaluation.
template <class State, class Rhs>
StepResult<State> dp5_step(Rhs&& rhs, double t, const State& y, const State& k1, double h,
                           const ErrorNorm<State>& norm) {
  return dp5_step(rhs, rhs, t, y, k1, h, norm);
}

//! One classical RK4 step (k1 = rhs(t, y) given); f1 = last(t + h, y1) for
//! the dense output. err = 0.
template <class State, class Stage, class Last>
StepResult<State> rk4_step(Stage&& stage, Last&& last, double t, const State& y, const State& k1,
                           double h) {
  const State y2 = y + 0.5 * h * k1;
  const State k2 = stage(t + 0.5 * h, y2);
  const State y3 = y + 0.5 * h * k2;
  const State k3 = stage(t + 0.5 * h, y3);
  const State y4 = y + h * k3;
  const State k4 = stage(t + h, y4);
  StepResult<State> r;
  r.y1 = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  r.f1 = last(t + h, r.y1);
  r.err = 0.0;
  return r;
}

template <class State, class Rhs>
StepResult<State> rk4_step(Rhs&& rhs, double t, const State& y, const State& k1, double h) {
  return rk4_step(rhs, rhs, t, y, k1, h);
}

//! Cubic Hermite interpolation on [t0, t0 + h] at t0 + theta h, theta in
//! [0, 1], from the values y0, y1 and derivatives f0, f1 at both ends.
template <class State>
State hermite(const State& y0, const State& f0, const State& y1, const State& f1, double h,
              double theta) {
  const double t2 = theta * theta, t3 = t2 * theta;
  const double h10 = t3 - 2 * t2 + theta, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
  // y0 + h01 (y1 - y0) + ...: exact for components that do not change (h00 = 1 - h01).
  return y0 + h01 * (y1 - y0) + (h10 * h) * f0 + (h11 * h) * f1;
}

//! One accepted step with its dense output: the interval [t0, t0 + h] and
//! the values and derivatives at both ends.
template <class State>
struct DenseStep {
  double t0 = 0.0, h = 0.0;
  State y0, f0, y1, f1;
  //! The state at t0 + theta h (cubic Hermite).
  State at(double theta) const { return hermite(y0, f0, y1, f1, h, theta); }
};

//! Step-size control of an embedded pair of order 5(4):
//! factor = clamp(safety err^exponent, min_factor, max_factor).
struct StepSizeController {
  double safety = 0.9;
  double exponent = -0.2;  //!< -1/(q+1), q = 4 the lower order of the pair
  double min_factor = 0.2;
  double max_factor = 5.0;
  double min_step = 1e-6;  //!< a step shrunk below this is a failure (step size underflow)

  //! Factor for the retry of a rejected step (err > 1).
  double shrink(double err) const { return std::max(min_factor, safety * std::pow(err, exponent)); }
  //! Factor for the step after an accepted one (err <= 1; err = 0 grows the most).
  double grow(double err) const {
    return err > 0 ? std::min(max_factor, std::max(min_factor, safety * std::pow(err, exponent)))
                   : max_factor;
  }
  //! The same with proportional-integral control (Gustafsson 1991; Hairer,
  //! Nørsett & Wanner, "Solving ODEs II", §IV.2, as in their DOPRI5 code):
  //! factor = safety err^(exponent + 0.75 beta) err_prev^beta, err_prev the
  //! error of the previous accepted step (at least 1e-4). Where stability
  //! rather than accuracy limits the step, the elementary controller
  //! alternates growth and rejection; the integral term damps that. beta = 0
  //! is grow(err).
  double grow(double err, double err_prev, double beta) const {
    if (!(err > 0)) return max_factor;
    const double f =
        safety * std::pow(err, exponent + 0.75 * beta) * std::pow(std::max(err_prev, 1e-4), beta);
    return std::min(max_factor, std::max(min_factor, f));
  }
};

//! A DP5 step attempted at h and retried with smaller steps until its error
//! is accepted. On return h holds the step taken; accepted is false when
//! the step had to shrink below control.min_step (the last attempt is
//! returned).
template <class State>
struct AdaptiveStep {
  StepResult<State> step;
  double h = 0.0;
  bool accepted = false;
  int rejected = 0;  //!< attempts rejected before the accepted one
};

template <class State, class Stage, class Last>
AdaptiveStep<State> dp5_adaptive_step(Stage&& stage, Last&& last, double t, const State& y,
                                      const State& k1, double h, const ErrorNorm<State>& norm,
                                      const StepSizeController& control) {
  AdaptiveStep<State> a;
  a.h = h;
  for (;;) {
    a.step = dp5_step(stage, last, t, y, k1, a.h, norm);
    if (a.step.err <= 1.0) break;
    ++a.rejected;
    a.h *= control.shrink(a.step.err);
    if (a.h < control.min_step) break;
  }
  a.accepted = a.step.err <= 1.0;
  return a;
}

//! The step fraction theta in (0, 1] at which g(theta) first reaches <= 0,
//! given g(0) = g0 > 0 and g(1) = g1 <= 0 (Illinois false position). Stops
//! when the bracket is shorter than tol_s seconds for a step of h seconds,
//! or after max_iter evaluations of g. The returned theta is the bracket's
//! right end: g(theta) <= 0 there, and the root lies at most tol_s before it.
template <class G>
double locate_crossing(G&& g, double g0, double g1, double h, double tol_s, int max_iter = 60) {
  double a = 0.0, b = 1.0, ga = g0, gb = g1;
  int side = 0;
  for (int it = 0; it < max_iter && (b - a) * h > tol_s; ++it) {
    double m = (a * gb - b * ga) / (gb - ga);
    if (!(m > a && m < b)) m = 0.5 * (a + b);
    const double gm = g(m);
    if (gm > 0.0) {
      a = m;
      ga = gm;
      if (side == -1) gb *= 0.5;  // the same end moved twice: halve the other's weight
      side = -1;
    } else {
      b = m;
      gb = gm;
      if (side == 1) ga *= 0.5;
      side = 1;
    }
  }
  return b;
}

}  // namespace sabat::flight
