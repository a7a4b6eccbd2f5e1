// `helitrack identify LOG_DIR ...`: the vehicle's physical parameters from its sensor logs (docs/identification.md;
// the run is identify::RunIdentification). Prints the estimates, the fit and the validation.
#include <fmt/core.h>

#include <filesystem>
#include <string>

#include "commands.hpp"
#include "helitrack/identify/identify_run.hpp"
#include "notes.hpp"

namespace helitrack::app {

int RunIdentify(const IdentifyCliOptions& o) {
  identify::IdentifyRequest request;
  request.log_dirs = o.log_dirs;
  request.vehicle_file = o.vehicle_file;
  request.scenario_file = o.scenario_file;
  request.overrides = o.overrides;
  request.parameters = o.parameters;
  request.validate_dirs = o.validate_dirs;
  request.out_dir = o.out_dir.empty() ? std::filesystem::path("results") / "identify" : std::filesystem::path(o.out_dir);
  const identify::IdentifyRun run = identify::RunIdentification(request);
  PrintNotes(run.notes);
  if (o.quiet) return kExitOk;
  for (const identify::IdentifiedParameter& p : run.result.parameters) {
    if (p.identified)
      fmt::print("{:<42} {:>12.6g}  +- {:<10.3g} (CR {:.1f} %, insensitivity {:.1f} %)\n", p.key, p.estimate, p.sigma,
                 p.cramer_rao_percent, p.insensitivity_percent);
    else
      fmt::print("{:<42} {:>12.6g}  {}\n", p.key, p.estimate, p.note);
  }
  for (const identify::PairFit& f : run.result.pairs)
    if (f.points >= 5)
      fmt::print("  {} from {}: J = {:.1f} over {} frequencies\n", f.pair.output, f.pair.input, f.cost, f.points);
  for (const std::string& note : run.result.notes) fmt::print("  note: {}\n", note);
  for (std::size_t i = 0; i < run.validations.size(); ++i) {
    std::string line;
    for (const identify::ValidationOutput& out : run.validations[i].outputs)
      line += fmt::format(" {} {:.3f}", out.output, out.theil);
    fmt::print("  validation on {} ({} windows), Theil:{}\n", o.validate_dirs[i], run.validations[i].windows, line);
  }
  const std::string out = request.out_dir.string();
  fmt::print("identify: average J = {:.1f}; {}/vehicle.yaml, {}/plant.yaml, {}/identify.json\n",
             run.result.average_cost, out, out, out);
  return kExitOk;
}

}  // namespace helitrack::app
