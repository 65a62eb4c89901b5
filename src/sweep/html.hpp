// report.html: one self-contained page (styles, script and charts inline; pictures, plots and
// videos beside it, linked) of a scene run or of a sweep. No network at view time.
#pragma once

#include <string>
#include <vector>

namespace klimt::sweep::html {

/// The page of one scene run from its report.json text, the scene file's text and the files
/// the run wrote (relative to its folder, where the page goes).
std::string run_page(const std::string& report_json, const std::string& scene_text, const std::vector<std::string>& files);

/// Text made safe inside HTML.
std::string escape(const std::string& text);

}  // namespace klimt::sweep::html
