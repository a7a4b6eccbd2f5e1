// The embedded report assets: the pieces of each text that cmake/embed_text.cmake wrote, joined once.
#include "report_assets.hpp"

#include <span>
#include <string>

#include "report_assets.inc"  // generated into the build folder

namespace helitrack::app {
namespace {

std::string Join(std::span<const std::string_view> pieces) {
  std::string text;
  for (std::string_view piece : pieces) text.append(piece);
  return text;
}

struct Texts {
  std::string template_html = Join(embedded::k_template_html);
  std::string report_js = Join(embedded::k_report_js);
  std::string report_css = Join(embedded::k_report_css);
  std::string three_module_js = Join(embedded::k_three_module_js);
  std::string uplot_js = Join(embedded::k_uplot_js);
  std::string uplot_css = Join(embedded::k_uplot_css);
};

}  // namespace

bool ReportAssetsAvailable() { return embedded::kAvailable; }
std::string_view ReportAssetsMissing() { return embedded::kMissing; }

const io::ReportAssets& EmbeddedReportAssets() {
  static const Texts texts;
  static const io::ReportAssets assets{texts.template_html, texts.report_js,  texts.report_css,
                                       texts.three_module_js, texts.uplot_js, texts.uplot_css};
  return assets;
}

}  // namespace helitrack::app
