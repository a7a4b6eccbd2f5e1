#include "progress.hpp"

#include <fmt/core.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>

namespace helitrack::app {
namespace {

bool ShowProgress(bool quiet) { return !quiet && isatty(fileno(stderr)) == 1; }

}  // namespace

std::function<void(const study::Progress&)> MakeProgressLine(bool quiet) {
  if (!ShowProgress(quiet)) return {};
  return [last = -1.0](const study::Progress& p) mutable {
    // At most five updates a second, and always the last one.
    if (p.done != p.total && p.elapsed_s - last < 0.2) return;
    last = p.elapsed_s;
    const double rate = p.elapsed_s > 0.0 ? static_cast<double>(p.done) / p.elapsed_s : 0.0;
    const double left = rate > 0.0 ? static_cast<double>(p.total - p.done) / rate : 0.0;
    fmt::print(stderr, "\r{}/{} flights, {:.1f} flights/s, {:.0f} s left   ", p.done, p.total, rate, left);
    std::fflush(stderr);
  };
}

void EndProgressLine(bool quiet) {
  if (ShowProgress(quiet)) fmt::print(stderr, "\n");
}

}  // namespace helitrack::app
