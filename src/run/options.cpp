// Stage 1 of a run: the settings, from the scene's `output:` and the caller's overrides.
#include "klimt/error.hpp"
#include "run/stages.hpp"

namespace klimt::run {

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

Settings resolve_settings(const Scene& scene, const RunOptions& options) {
  const SceneOutput& so = scene.output;
  Settings s;
  s.video = options.video.value_or(so.video);
  s.gif = options.gif.value_or(so.gif);
  s.frames = options.frames.value_or(so.frames);
  s.plots = options.plots.value_or(so.plots);
  s.keyframes = options.keyframes.value_or(so.keyframes);
  s.replay = options.replay.value_or(so.replay);
  s.width = options.width.value_or(so.width);
  s.height = options.height.value_or(so.height);
  s.fps = options.fps.value_or(so.fps);
  if (s.width < 16 || s.height < 16 || s.width > 7680 || s.height > 4320)
    throw Error("the image size must lie between 16 x 16 and 7680 x 4320 pixels");
  if (!(s.fps > 0) || s.fps > 240) throw Error("fps must lie in (0, 240]");
  s.output_dir = options.output_dir.empty() ? std::filesystem::path("out") / scene.name : std::filesystem::path(options.output_dir);
  return s;
}

}  // namespace klimt::run
