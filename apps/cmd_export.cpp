// `helitrack export DIR --format mcap`: a run's flight as a log the ecosystem's tools open (docs/report.md).
#include <fmt/core.h>

#include <filesystem>

#include "commands.hpp"
#include "helitrack/io/mcap_export.hpp"
#include "helitrack/io/run_report.hpp"

namespace helitrack::app {

int RunExport(const ExportCliOptions& o) {
  try {
    const std::filesystem::path file = io::ExportRunMcap(o.result_dir);  // --format: mcap only (the parser checks)
    if (!o.quiet) fmt::print("export: {}\n", file.string());
  } catch (const io::ReportInputError& e) {
    fmt::print(stderr, "helitrack: error: export: {}\n", e.what());
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace helitrack::app
