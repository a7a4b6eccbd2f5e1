#pragma once
// The report's page and libraries as the build embedded them (cmake/report_assets.cmake, docs/report.md).
#include <string_view>

#include "helitrack/io/run_report.hpp"

namespace helitrack::app {

/// False when the program was built without the report's JavaScript libraries (web/node_modules not installed).
bool ReportAssetsAvailable();
/// What was missing at build time (empty when ReportAssetsAvailable()).
std::string_view ReportAssetsMissing();
/// The embedded texts (joined once, on first use).
const io::ReportAssets& EmbeddedReportAssets();

}  // namespace helitrack::app
