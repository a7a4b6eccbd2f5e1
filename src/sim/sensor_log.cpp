#include "helitrack/sim/sensor_log.hpp"

namespace helitrack {
namespace {

// The estimator seen by the sensing loop: records its inputs, forwards them unchanged.
class RecordingEstimator final : public StateEstimator {
 public:
  RecordingEstimator(std::unique_ptr<StateEstimator> inner, std::shared_ptr<SensorLog> log)
      : inner_(std::move(inner)), log_(std::move(log)) {}
  void Reset() noexcept override {
    log_->imu.clear();
    log_->gnss.clear();
    log_->magnetometer.clear();
    log_->yaw.clear();
    log_->baro.clear();
    inner_->Reset();
  }
  // push_back may throw std::bad_alloc; a logger that cannot grow ends the program as any allocation failure does.
  void FeedImu(const ImuSample& s) noexcept override {
    log_->imu.push_back(s);
    inner_->FeedImu(s);
  }
  void FeedGnss(const GnssSample& s) noexcept override {
    log_->gnss.push_back(s);
    inner_->FeedGnss(s);
  }
  void FeedMagnetometer(const MagnetometerSample& s) noexcept override {
    log_->magnetometer.push_back(s);
    inner_->FeedMagnetometer(s);
  }
  void FeedYaw(const YawSample& s) noexcept override {
    log_->yaw.push_back(s);
    inner_->FeedYaw(s);
  }
  void FeedBaro(const BaroSample& s) noexcept override {
    log_->baro.push_back(s);
    inner_->FeedBaro(s);
  }
  EstimatorStatus Output(EstimatorOutput* output) const noexcept override { return inner_->Output(output); }
  const EstimatorCounters& counters() const noexcept override { return inner_->counters(); }
  double AlignmentTimeS() const noexcept override { return inner_->AlignmentTimeS(); }

 private:
  std::unique_ptr<StateEstimator> inner_;
  std::shared_ptr<SensorLog> log_;
};

}  // namespace

SensorLogRecorder::SensorLogRecorder() : log_(std::make_shared<SensorLog>()) {}

EstimatorFactory SensorLogRecorder::Wrap(EstimatorFactory inner) {
  return [inner = std::move(inner), log = log_]() -> std::unique_ptr<StateEstimator> {
    std::unique_ptr<StateEstimator> built = inner();
    if (!built) return built;
    return std::make_unique<RecordingEstimator>(std::move(built), log);
  };
}

void SensorLogRecorder::Attach(ClosedLoop& loop, std::vector<std::pair<std::string, InjectionSignal>> excitation) {
  log_->excitation_points.clear();
  signals_.clear();
  for (auto& [name, signal] : excitation) {
    log_->excitation_points.push_back(name);
    signals_.push_back(std::move(signal));
  }
  log_->excitation.assign(signals_.size(), {});
  loop.SubscribePlantSteps([this, &loop](const PlantStepView& view) {
    if (view.index % loop.steps_per_sample() != 0) return;
    SensorLog& log = *log_;
    log.actuator_time_s.push_back(view.time_s);
    log.actuator_command.push_back(RotorInputsAsVector(loop.commanded_inputs()));
    log.estimate_euler_rad.push_back(loop.last_sample().estimate.measurement.euler_rad);
    for (std::size_t s = 0; s < signals_.size(); ++s) log.excitation[s].push_back(signals_[s](view.time_s));
  });
}

}  // namespace helitrack
