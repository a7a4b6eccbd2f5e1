// `helitrack report DIR`: the HTML page of a run result folder, DIR/report.html (docs/report.md).
#include <fmt/core.h>

#include <filesystem>

#include "commands.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/run_report.hpp"
#include "report_assets.hpp"

namespace helitrack::app {

int RunReport(const ReportCliOptions& o) {
  if (!ReportAssetsAvailable()) {
    fmt::print(stderr, "helitrack: error: report: this helitrack was built without the report's libraries ({}); "
               "run scripts/install-deps.sh and build again\n", ReportAssetsMissing());
    return kExitBadInput;
  }
  try {
    const std::filesystem::path file = io::WriteRunReport(o.result_dir, EmbeddedReportAssets());
    if (!o.quiet) fmt::print("report: {}\n", file.string());
  } catch (const io::ReportInputError& e) {
    fmt::print(stderr, "helitrack: error: report: {}\n", e.what());
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace helitrack::app
