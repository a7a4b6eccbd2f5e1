#pragma once
// The trampoline that lets a Python subclass of TrackingController be flown by the C++ simulator.
#include <exception>

#include "common.hpp"
#include "helitrack/control/controller.hpp"

namespace helitrack::python {

/// Forwards the virtual calls to the Python methods sample_period(), reset() and step(). Each call takes the GIL
/// (the simulator runs with it released). Reset() and Step() are noexcept: a Python exception is kept and raised
/// by RethrowPending() once the simulator has returned, and Step() returns a safe output meanwhile.
class PyTrackingController final : public TrackingController {
 public:
  double SamplePeriod() const override;
  void Reset() noexcept override;
  ControlStatus Step(const Measurement& measurement, const ReferenceSample& reference,
                     ControllerOutput* output) noexcept override;
  void RethrowPending();

 private:
  std::exception_ptr error_;
};

/// Raises the exception a Python controller kept during a flight, if any (the GIL must be held).
void RethrowControllerError(TrackingController& controller);

}  // namespace helitrack::python
