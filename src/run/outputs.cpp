// The last stages of a run: trajectory.csv and the plots (while the pictures' last frames are
// still rendered), then report.json and report.html in the output folder.
#include <fstream>
#include <sstream>

#include "klimt/io.hpp"
#include "run/stages.hpp"
#include "sweep/html.hpp"

namespace klimt::run {

void write_data_files(RunData& data, const Settings& settings, const std::filesystem::path& dir) {
  if (settings.video) data.files.push_back("video.mp4");
  if (settings.gif) data.files.push_back("video.gif");
  if (settings.frames) data.files.push_back("frames/");
  planned_at_samples(data);
  write_file_atomically((dir / "trajectory.csv").string(), trajectory_csv(data));
  data.files.push_back("trajectory.csv");
  if (settings.plots)
    for (const std::string& f : write_plots(data, dir.string(), 1200, 800)) data.files.push_back(f);
}

std::string write_report(RunData& data, const std::filesystem::path& dir, Clock::time_point wall0) {
  data.files.push_back("report.json");
  data.files.push_back("report.html");
  data.wall_time = seconds_since(wall0);
  const std::string report = report_json(data);
  write_file_atomically((dir / "report.json").string(), report);
  // The page to look at: report.json, the plots, the video and the scene in one file.
  std::ifstream in(data.scene->source, std::ios::binary);
  std::stringstream scene;
  scene << in.rdbuf();
  write_file_atomically((dir / "report.html").string(), sweep::html::run_page(report, scene.str(), data.files));
  return report;
}

}  // namespace klimt::run
