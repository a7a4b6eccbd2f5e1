#pragma once
// The columns the comparison and the suite tables share (comparison.md, suite.md): the tracking figures and what
// the tracking costs the inputs, read from a flight entry's "metrics" object (io::MetricsToJson).
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace helitrack::study {

/// One column: its header, the JSON pointer of its metric in a flight entry, the scale it is shown at (100 for a
/// fraction in %) and its format (fmt syntax).
struct MetricColumn {
  const char* header;
  const char* pointer;
  double scale;
  const char* format;
};

/// Every column is a cost (lower is better): position error (RMS, last 10 s, max, max after the gust), recovery,
/// the saturated fraction, and per input the RMS from hover trim, the servo travel per second and the fraction of
/// samples on a limit (docs/suite.md). A metric that does not apply (no gust, never recovered) is null: n/a.
const std::vector<MetricColumn>& MetricColumns();

/// The column's value in `entry` (scaled), or nothing when the metric is absent or null.
std::optional<double> ColumnValue(const nlohmann::json& entry, const MetricColumn& column);

/// A value as a table shows it: the column's format, or "n/a".
std::string ColumnCell(const std::optional<double>& value, const MetricColumn& column);

/// A metric as the comparison table shows it: "n/a" for none, yes/no for a flag, else `format` (fmt syntax).
std::string FormatCell(const nlohmann::json& value, const char* format = "{:.4f}");

/// " h1 | h2 |" and "---|---|" for the columns, to follow a table's own leading columns.
std::string ColumnHeaders();
std::string ColumnRule();

/// " v1 | v2 |": the entry's cells.
std::string ColumnCells(const nlohmann::json& entry);

}  // namespace helitrack::study
