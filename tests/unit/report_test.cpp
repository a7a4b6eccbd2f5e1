// `helitrack report DIR` and `run --report` (docs/report.md): the page's data are timeseries.csv's rows, the plots
// keep every series' extremes, bad input exits 2 naming the folder or file with nothing written, and a report.html
// that helitrack did not write is never replaced. The page in a real browser: web/test/report_browser_test.mjs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "helitrack/io/run_report.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;
using test::kCli;
using test::kPaperScenario;

// A short run of the paper's helix into `out` (2 s: 401 rows).
void FlyShortRun(const fs::path& out, const std::string& extra = "") {
  const test::CommandResult r =
      test::RunCommand(kCli + " run " + kPaperScenario + " --set duration_s=2 --quiet --out " + out.string() + extra);
  ASSERT_EQ(r.exit_code, 0) << r.output;
}

// The JSON the page reads (#helitrack-data), as written into report.html.
nlohmann::json PageData(const fs::path& report) {
  const std::string html = test::ReadFile(report);
  const std::string open = R"(<script type="application/json" id="helitrack-data">)";
  const std::size_t begin = html.find(open);
  EXPECT_NE(begin, std::string::npos);
  const std::size_t start = begin + open.size();
  const std::size_t end = html.find("</script>", start);
  EXPECT_NE(end, std::string::npos);
  return nlohmann::json::parse(html.substr(start, end - start));
}

std::vector<std::vector<double>> CsvColumns(const fs::path& file, const std::vector<std::string>& names) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::stringstream h(line); std::getline(h, line, ',');) header.push_back(line);
  std::vector<std::size_t> index;
  for (const std::string& n : names) index.push_back(std::find(header.begin(), header.end(), n) - header.begin());
  std::vector<std::vector<double>> columns(names.size());
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    for (std::stringstream c(line); std::getline(c, line, ',');) cells.push_back(line);
    for (std::size_t k = 0; k < names.size(); ++k) columns[k].push_back(std::stod(cells.at(index[k])));
  }
  return columns;
}

TEST(ReportCli, PageDataAreTheTimeseriesRowsAndTheSummary) {
  const test::ScratchDir dir("report_data");
  const fs::path out = dir.path() / "run";
  FlyShortRun(out);
  const test::CommandResult r = test::RunCommand(kCli + " report " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "report: " + (out / "report.html").string() + "\n");
  const std::string html = test::ReadFile(out / "report.html");
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("</html>"), std::string::npos);
  // Self-contained: no script or style sheet is loaded from elsewhere.
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_NE(html.find("import * as THREE from \"data:text/javascript;base64,"), std::string::npos);

  const nlohmann::json data = PageData(out / "report.html");
  const auto csv = CsvColumns(out / "timeseries.csv", {"t_s", "x_m", "z_m", "psi_rad", "a_rad", "wind_x_mps"});
  const nlohmann::json& replay = data.at("replay");
  ASSERT_EQ(replay.at("t").size(), csv[0].size());  // 401 rows: every one is a frame
  for (std::size_t i = 0; i < csv[0].size(); ++i) {
    EXPECT_NEAR(replay["t"][i].get<double>(), csv[0][i], 1e-9) << i;
    EXPECT_NEAR(replay["x"][i].get<double>(), csv[1][i], 1e-5 * std::max(1.0, std::abs(csv[1][i]))) << i;
    EXPECT_NEAR(replay["z"][i].get<double>(), csv[2][i], 1e-5 * std::max(1.0, std::abs(csv[2][i]))) << i;
    EXPECT_NEAR(replay["psi"][i].get<double>(), csv[3][i], 1e-5) << i;
    EXPECT_NEAR(replay["a"][i].get<double>(), csv[4][i], 1e-5 * std::max(1e-3, std::abs(csv[4][i]))) << i;
    EXPECT_NEAR(replay["wind_x"][i].get<double>(), csv[5][i], 1e-5) << i;
  }
  EXPECT_FALSE(replay.contains("x_est"));  // no sensing in the paper's scenario
  std::ifstream summary_in(out / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(summary_in);
  EXPECT_EQ(data.at("metrics").at("metrics"), summary.at("metrics"));
  EXPECT_EQ(nlohmann::json::parse(data.at("scenario_text").get<std::string>()), summary.at("scenario"));
  // The input plots carry the vehicle's limits from the resolved scenario.
  const nlohmann::json& limits = summary["scenario"]["vehicle"]["limits"];
  for (const nlohmann::json& p : data.at("plots")) {
    if (p["id"] == "a") {
      EXPECT_DOUBLE_EQ(p["limits"][1].get<double>(), limits["tilt_max_rad"].get<double>());
    }
    if (p["id"] == "T_T") {
      EXPECT_DOUBLE_EQ(p["limits"][0].get<double>(), -limits["thrust_tail_max_n"].get<double>());
    }
  }
}

TEST(ReportCli, InputPlotsShadeTheTimeOnALimitThatTheMetricsCount) {
  // The paper's helix: a reaches its 0.17 rad limit after the gust. The shaded time is summary.json's
  // on_limit_fraction of the samples, each lasting the 5 ms controller sample.
  const test::ScratchDir dir("report_limits");
  const fs::path out = dir.path() / "run";
  ASSERT_EQ(test::RunCommand(kCli + " run " + kPaperScenario + " --quiet --report --out " + out.string()).exit_code, 0);
  const nlohmann::json data = PageData(out / "report.html");
  std::ifstream summary_in(out / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(summary_in);
  const double samples = summary.at("samples").get<double>();
  int checked = 0;
  for (const nlohmann::json& p : data.at("plots")) {
    if (!p.contains("on_limit")) continue;
    const std::string id = p["id"].get<std::string>();
    const double fraction = summary["metrics"]["input_cost"][id]["on_limit_fraction"].get<double>();
    EXPECT_NEAR(p["on_limit_s"].get<double>(), fraction * samples * 0.005, 1e-9) << id;
    double shaded = 0.0;
    for (const nlohmann::json& interval : p["on_limit"]) {
      EXPECT_LT(interval[0].get<double>(), interval[1].get<double>()) << id;
      shaded += interval[1].get<double>() - interval[0].get<double>();
    }
    EXPECT_NEAR(shaded, p["on_limit_s"].get<double>(), 1e-6) << id;
    ++checked;
  }
  EXPECT_EQ(checked, 4);  // T_M, T_T, a, b
  EXPECT_GT(summary["metrics"]["input_cost"]["a"]["on_limit_fraction"].get<double>(), 0.0);  // something to shade
}

TEST(ReportCli, WithSensingThePlotsCarryTheEstimateAndItsSigmaBand) {
  const test::ScratchDir dir("report_sensing");
  const fs::path out = dir.path() / "run";
  const test::CommandResult r = test::RunCommand(kCli + " run " + test::kRtkScenario +
                                                 " --set duration_s=2 --quiet --report --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json data = PageData(out / "report.html");
  const auto csv = CsvColumns(out / "timeseries.csv", {"z_est_m", "z_sigma_m", "phi_est_rad", "roll_sigma_rad"});
  EXPECT_TRUE(data.at("replay").contains("x_est"));
  int checked = 0;
  for (const nlohmann::json& p : data.at("plots")) {
    const std::string id = p["id"].get<std::string>();
    if (id != "z" && id != "phi") continue;
    const auto& est = csv[id == "z" ? 0 : 2];
    const auto& sigma = csv[id == "z" ? 1 : 3];
    ASSERT_EQ(p["series"].size(), 5u) << id;  // flown, reference, estimate, estimate -+ 1 sigma
    EXPECT_EQ(p["series"][3]["label"], "estimate - 1 sigma");
    EXPECT_EQ(p["series"][4]["label"], "estimate + 1 sigma");
    for (std::size_t i = 0; i < est.size(); ++i) {
      const double tol = 1e-5 * std::max(1.0, std::abs(est[i]));
      EXPECT_NEAR(p["series"][2]["values"][i].get<double>(), est[i], tol) << id << " " << i;
      EXPECT_NEAR(p["series"][3]["values"][i].get<double>(), est[i] - sigma[i], tol) << id << " " << i;
      EXPECT_NEAR(p["series"][4]["values"][i].get<double>(), est[i] + sigma[i], tol) << id << " " << i;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 2);
}

TEST(ReportCli, RunReportWritesThePageIntoTheResultAndOnlyWhenAsked) {
  const test::ScratchDir dir("report_run");
  FlyShortRun(dir.path() / "plain");
  EXPECT_FALSE(fs::exists(dir.path() / "plain" / "report.html"));
  FlyShortRun(dir.path() / "with", " --report");
  ASSERT_TRUE(fs::exists(dir.path() / "with" / "report.html"));
  EXPECT_TRUE(io::IsHelitrackReport(dir.path() / "with" / "report.html"));
  EXPECT_EQ(PageData(dir.path() / "with" / "report.html").at("rows").get<int>(), 401);
}

TEST(ReportCli, AFolderThatIsNotARunResultExitsTwoNamingItAndGetsNoReport) {
  const test::ScratchDir dir("report_bad");
  const fs::path run = dir.path() / "run";
  FlyShortRun(run);
  // A copy of the run's files without the marker, a compare result, a file, a missing path.
  const fs::path unmarked = dir.path() / "unmarked";
  fs::create_directories(unmarked);
  fs::copy_file(run / "timeseries.csv", unmarked / "timeseries.csv");
  fs::copy_file(run / "summary.json", unmarked / "summary.json");
  const fs::path compare = dir.path() / "compare";
  fs::create_directories(compare);
  std::ofstream(compare / ".helitrack-result") << R"({"tool": "helitrack", "kind": "compare", "state": "complete"})";
  const std::string file = dir.Write("file.txt", "x");
  for (const fs::path& bad : {unmarked, compare, fs::path(file), dir.path() / "missing"}) {
    const test::CommandResult r = test::RunCommand(kCli + " report " + bad.string());
    EXPECT_EQ(r.exit_code, 2) << bad << r.output;
    std::string quoted = "'";  // appended, not "'" + ...: GCC 12 warns falsely (-Wrestrict) on a literal + a temporary
    quoted += bad.string();
    quoted += "'";
    EXPECT_NE(r.output.find(quoted), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_FALSE(fs::exists(bad / "report.html")) << bad;
  }
}

TEST(ReportCli, NeverReplacesAReportItDidNotWriteAndKeepsItsOwnOnBadData) {
  const test::ScratchDir dir("report_keep");
  const fs::path run = dir.path() / "run";
  FlyShortRun(run);
  // Someone's own report.html stays.
  std::ofstream(run / "report.html") << "<html>my notes</html>";
  test::CommandResult r = test::RunCommand(kCli + " report " + run.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find((run / "report.html").string()), std::string::npos) << r.output;
  EXPECT_EQ(test::ReadFile(run / "report.html"), "<html>my notes</html>");
  // Without it, the report is written, and written again over itself.
  fs::remove(run / "report.html");
  ASSERT_EQ(test::RunCommand(kCli + " report --quiet " + run.string()).exit_code, 0);
  r = test::RunCommand(kCli + " report --quiet " + run.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "");
  const std::string good = test::ReadFile(run / "report.html");
  // A truncated timeseries.csv (a row cut in the middle): exit 2 naming it; the good page stays whole.
  std::string csv = test::ReadFile(run / "timeseries.csv");
  csv.resize(csv.size() - 40);
  std::ofstream(run / "timeseries.csv", std::ios::binary | std::ios::trunc) << csv;
  r = test::RunCommand(kCli + " report " + run.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("timeseries.csv' line 402"), std::string::npos) << r.output;
  EXPECT_EQ(test::ReadFile(run / "report.html"), good);
  // A corrupt summary.json too.
  std::ofstream(run / "summary.json", std::ios::trunc) << "{\"metrics\": ";
  r = test::RunCommand(kCli + " report " + run.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("summary.json"), std::string::npos) << r.output;
  EXPECT_EQ(test::ReadFile(run / "report.html"), good);
  // No temporary file is left beside it.
  for (const fs::directory_entry& e : fs::directory_iterator(run))
    EXPECT_EQ(e.path().filename().string().find("helitrack-tmp"), std::string::npos) << e.path();
}

TEST(ReportDecimation, EveryBucketKeepsItsSeriesMinimumAndMaximumInTimeOrder) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  const std::size_t n = 10007, buckets = 100;
  std::vector<double> t(n), a(n), b(n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = 0.005 * static_cast<double>(i);
    a[i] = std::sin(t[i]) + 0.01 * noise(rng);
    b[i] = noise(rng);
  }
  a[5003] = 50.0;  // single-sample spikes: kept however coarse the overview
  b[77] = -40.0;
  const io::DecimatedPlot d = io::DecimateEnvelope(t, {&a, &b}, buckets);
  ASSERT_LE(d.t.size(), 2 * buckets);
  ASSERT_EQ(d.series.size(), 2u);
  ASSERT_EQ(d.series[0].size(), d.t.size());
  EXPECT_EQ(*std::max_element(d.series[0].begin(), d.series[0].end()), 50.0);
  EXPECT_EQ(*std::min_element(d.series[1].begin(), d.series[1].end()), -40.0);
  EXPECT_TRUE(std::is_sorted(d.t.begin(), d.t.end()));
  EXPECT_EQ(d.t.front(), t.front());
  EXPECT_EQ(d.t.back(), t.back());
  // Each bucket's pair is its own minimum and maximum.
  const std::size_t size = (n + buckets - 1) / buckets;
  for (std::size_t k = 0; 2 * k + 1 < d.t.size(); ++k) {
    const auto begin = a.begin() + static_cast<long>(k * size);
    const auto end = a.begin() + static_cast<long>(std::min(n, (k + 1) * size));
    const auto [lo, hi] = std::minmax_element(begin, end);
    EXPECT_EQ(std::min(d.series[0][2 * k], d.series[0][2 * k + 1]), *lo) << k;
    EXPECT_EQ(std::max(d.series[0][2 * k], d.series[0][2 * k + 1]), *hi) << k;
    EXPECT_EQ(d.series[0][2 * k] == *lo, lo <= hi) << "bucket " << k << ": the extremes in the order they occur";
  }
  // Short series are kept whole.
  const std::vector<double> few_t = {0, 1, 2}, few = {3, 1, 2};
  const io::DecimatedPlot kept = io::DecimateEnvelope(few_t, {&few}, buckets);
  EXPECT_EQ(kept.t, few_t);
  EXPECT_EQ(kept.series[0], few);
}

}  // namespace
}  // namespace helitrack
