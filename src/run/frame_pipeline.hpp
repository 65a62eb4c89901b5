// Rendering and encoding on threads of their own, fed with snapshots of the poses: the
// simulation, llvmpipe and the encoder work at the same time. llvmpipe waits for its own
// rasterizer threads at the end of every frame, so one renderer keeps about one core busy; two
// renderers (one OSMesa context each) render alternate frames, and the encoder puts them back
// in order.
#pragma once

#include <Eigen/Geometry>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>
#include <future>

#include "klimt/model.hpp"
#include "klimt/render.hpp"
#include "run/channel.hpp"

namespace klimt::run {

class FramePipeline {
 public:
  /// The poses of one video frame.
  struct Snapshot {
    int index = 0;
    double t = 0;
    std::vector<Eigen::Isometry3d> X_WB, objects;
    std::vector<render::Contact> contacts;
    std::string caption;
  };
  struct Setup {
    const Model* model = nullptr;
    render::Frame frame;
    std::vector<int> object_items;  ///< frame item of each scene object
    std::vector<Eigen::Isometry3d> object_X_OG;  ///< geometry in its object
    render::Camera camera;
    render::RenderOptions render;
    int width = 0, height = 0;
    double fps = 30;
    int renderers = 1;
    std::vector<std::string> paths;  ///< video.mp4, video.gif, frames/frame_%05d.png
  };

  /// Starts the renderers and the encoder; throws when a renderer or a writer cannot start.
  explicit FramePipeline(Setup setup);
  ~FramePipeline();
  FramePipeline(const FramePipeline&) = delete;
  FramePipeline& operator=(const FramePipeline&) = delete;

  /// Queues a frame (waits while the renderers are behind); rethrows a renderer's error.
  void push(Snapshot s);

  /// Waits for every frame and finishes the files; returns the frames written.
  int finish();

 private:
  struct Rendered {
    int index = 0;
    render::Image image;
  };

  void rethrow();
  void fail();
  void stop(bool keep);
  void render_loop(std::promise<void>& ready);
  void encode_loop();

  Setup setup_;
  std::vector<render::VideoWriter> writers_;
  Channel<Snapshot> snapshots_{4};
  Channel<Rendered> images_{4};
  Channel<render::Image> spare_{8};
  std::vector<std::thread> render_threads_;
  std::thread encode_thread_;
  std::mutex error_mutex_;
  std::exception_ptr error_;
  int frames_ = 0;
};

}  // namespace klimt::run
