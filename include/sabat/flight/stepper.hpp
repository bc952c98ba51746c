#pragma once
// The step control of one flight: which step the integrator tries next and
// how that changes once a step is taken. Adaptive Dormand-Prince 5(4): a
// trial step h under integrator.max_step_s, grown after each accepted step
// by proportional-integral control and restarted (at least
// integrator.initial_step_s) where the modes or the state jump. Classic RK4:
// the fixed grid t = t0 + n integrator.fixed_step_s, re-anchored at each
// restart. The flight loop (src/flight/flight.cpp) asks trial_step, flies
// the step, then reports committed, restarted or accepted.
#include <algorithm>
#include <cmath>

#include "sabat/flight/config.hpp"
#include "sabat/flight/integrator.hpp"

namespace sabat::flight {

class Stepper {
 public:
  explicit Stepper(const IntegratorConfig& ic)
      : ic_(ic),
        adaptive_(ic.method == IntegratorMethod::DormandPrince54),
        h_(adaptive_ ? ic.initial_step_s : ic.fixed_step_s) {}

  bool adaptive() const { return adaptive_; }
  //! The error-per-step controller of the adaptive pair (its retries of a
  //! rejected step happen inside dp5_adaptive_step).
  const StepSizeController& control() const { return control_; }

  //! [s] the step to try from t towards the hard stop t_stop (> t): the
  //! trial step under max_step_s, or up to the next RK4 grid point; within
  //! 1 ns of the stop, exactly onto it (0 when already there). Only the
  //! stop's nearness snaps: a small step size or max_step_s is kept.
  double trial_step(double t, double t_stop) const {
    double h;
    if (adaptive_) {
      h = std::min({h_, ic_.max_step_s, t_stop - t});
    } else {
      const double t_grid_next = grid_t0_ + static_cast<double>(grid_n_ + 1) * ic_.fixed_step_s;
      h = std::min(t_grid_next, t_stop) - t;
    }
    if (t_stop - t <= 1e-9) h = std::max(t_stop - t, 0.0);
    return h;
  }

  //! The flight moved to t, the end of a step: the RK4 grid counts it when
  //! t is its next grid point (a step truncated at an event is not one).
  void committed(double t) {
    if (adaptive_) return;
    const double t_grid_next = grid_t0_ + static_cast<double>(grid_n_ + 1) * ic_.fixed_step_s;
    if (std::fabs(t - t_grid_next) < 1e-9) ++grid_n_;
  }

  //! The integration restarts at t (modes or state changed): the RK4 grid
  //! is anchored at t, the adaptive step is at least initial_step_s.
  void restarted(double t) {
    grid_t0_ = t;
    grid_n_ = 0;
    h_ = adaptive_ ? std::max(h_, ic_.initial_step_s) : ic_.fixed_step_s;
  }

  //! After an accepted adaptive step of error norm err (< 0: none was
  //! measured, a zero-length step), tried at h_tried after `rejected`
  //! rejected attempts, and not followed by a restart: PI control with
  //! Hairer's DOPRI5 beta = 0.04 and no growth right after a rejected
  //! attempt (as in DOPRI5). The ascent's step is limited by stability (the
  //! drag relaxes the velocity in seconds), where the elementary controller
  //! alternates growth and rejection.
  void accepted(double err, double h_tried, int rejected) {
    if (!adaptive_ || !(err >= 0.0) || !(h_tried > 0.0)) return;
    constexpr double kBeta = 0.04;
    double fac = control_.grow(err, err_prev_, kBeta);
    if (rejected > 0) fac = std::min(fac, 1.0);
    h_ = h_tried * fac;
    err_prev_ = std::max(err, 1e-4);
  }

 private:
  const IntegratorConfig& ic_;
  bool adaptive_;
  StepSizeController control_;
  double h_;                //!< [s] next trial step (DP5)
  double err_prev_ = 1e-4;  //!< error norm of the last accepted DP5 step (PI control)
  double grid_t0_ = 0.0;    //!< [s] RK4 grid origin
  long grid_n_ = 0;         //!< RK4 steps since grid_t0_
};

}  // namespace sabat::flight
