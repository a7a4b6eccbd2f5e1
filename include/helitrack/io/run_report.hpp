#pragma once
// The HTML report of a run result folder (docs/report.md): DIR/report.html, one self-contained page with a three.js
// 3D replay, uPlot time plots, the metrics and the resolved scenario. The page's JavaScript and the libraries are
// handed in as text (ReportAssets): the program embeds them at build time, so io itself reads no node_modules.
#include <cstddef>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace helitrack::io {

/// A folder or file the report cannot be made from (not a run result, a missing or malformed timeseries.csv or
/// summary.json), or a report.html that helitrack did not write: one line naming it (the CLI's exit code 2).
class ReportInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The texts the page is assembled from: the template with its @@NAME@@ slots, the page's own script and style,
/// and the libraries (three.js as an ES module, uPlot as a classic script and its style sheet).
struct ReportAssets {
  std::string_view template_html;
  std::string_view report_js;
  std::string_view report_css;
  std::string_view three_module_js;
  std::string_view uplot_js;
  std::string_view uplot_css;
};

/// How much of the flight goes into the page: the replay keeps every k-th row so that at most `max_replay_frames`
/// remain (the last row always); each plot keeps, per bucket of rows, the minimum and the maximum of every series,
/// at most `max_plot_buckets` buckets (2 points each).
struct ReportLimits {
  std::size_t max_replay_frames = 10000;
  std::size_t max_plot_buckets = 1000;
};

/// The numeric columns of a timeseries.csv by header name (the text columns status and estimator_status left out;
/// "nan" and "inf" read as NaN), one value per row.
struct TimeseriesTable {
  std::map<std::string, std::vector<double>> columns;
  std::size_t rows = 0;
  bool Has(const std::string& name) const { return columns.count(name) != 0; }
  const std::vector<double>& At(const std::string& name) const { return columns.at(name); }
};
/// Reads `file`; throws ReportInputError naming the file and line of a row with another field count than the
/// header's (a truncated file) or a field that is not a number, and for a file without rows.
TimeseriesTable ReadTimeseriesTable(const std::filesystem::path& file);

/// Throws ReportInputError naming `directory` unless it is a complete run result folder (its .helitrack-result
/// marker says kind run, state complete).
void CheckRunResultFolder(const std::filesystem::path& directory);

/// The file name of the report inside a result folder.
inline constexpr const char* kReportFile = "report.html";

/// The page of the run whose timeseries.csv and summary.json are in `directory` (any folder: also a staging
/// folder before its marker is written). Throws ReportInputError naming the file when one is missing or malformed.
std::string MakeRunReportHtml(const std::filesystem::path& directory, const ReportAssets& assets,
                              const ReportLimits& limits = {});

/// `helitrack report DIR`: checks that `directory` is a complete run result (its .helitrack-result marker says kind
/// run, state complete), takes the folder's OutputLock (no helitrack run replaces it meanwhile), refuses a
/// report.html that helitrack did not write, and writes DIR/report.html atomically (whole or not at all). Returns
/// the path written. Throws ReportInputError (or OutputError for a held lock) and writes nothing on bad input.
std::filesystem::path WriteRunReport(const std::filesystem::path& directory, const ReportAssets& assets,
                                     const ReportLimits& limits = {});

/// True when `file` is a page this writer made (its generator meta tag in the first 4 KiB).
bool IsHelitrackReport(const std::filesystem::path& file);

/// Envelope decimation of one plot (exposed for its tests): `t` and each of `series` have one value per row; rows
/// are cut into at most `max_buckets` buckets of consecutive rows, and each bucket gives two points, at its first
/// and last row's time, holding each series' minimum and maximum in the order they occur. Every series' extremes
/// survive. Fewer than 2 x max_buckets rows are kept as they are.
struct DecimatedPlot {
  std::vector<double> t;
  std::vector<std::vector<double>> series;
};
DecimatedPlot DecimateEnvelope(const std::vector<double>& t, const std::vector<const std::vector<double>*>& series,
                               std::size_t max_buckets);

}  // namespace helitrack::io
