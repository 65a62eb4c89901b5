#include "run/frame_pipeline.hpp"

#include <map>
#include <optional>

#include "klimt/error.hpp"

namespace klimt::run {

FramePipeline::FramePipeline(Setup setup) : setup_(std::move(setup)) {
  render::VideoOptions vo;
  vo.fps = setup_.fps;
  vo.preset = "ultrafast";  // x264: the encoder shares the cores with llvmpipe and the simulation
  for (const std::string& p : setup_.paths) writers_.emplace_back(p, setup_.width, setup_.height, vo);
  for (int k = 0; k < setup_.renderers; ++k) {
    std::promise<void> ready;
    std::future<void> started = ready.get_future();
    render_threads_.emplace_back([this, p = std::move(ready)]() mutable { render_loop(p); });
    try {
      started.get();  // throws when the renderer cannot start
    } catch (...) {
      stop(false);
      throw;
    }
  }
  encode_thread_ = std::thread([this] { encode_loop(); });
}

FramePipeline::~FramePipeline() { stop(false); }

void FramePipeline::push(Snapshot s) {
  rethrow();
  snapshots_.push(std::move(s));
}

int FramePipeline::finish() {
  stop(true);
  rethrow();
  for (render::VideoWriter& w : writers_) w.finish();
  return frames_;
}

void FramePipeline::rethrow() {
  std::lock_guard<std::mutex> lock(error_mutex_);
  if (error_) std::rethrow_exception(error_);
}

void FramePipeline::fail() {
  {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (!error_) error_ = std::current_exception();
  }
  snapshots_.close(true);
  images_.close(true);
  spare_.close(true);
}

// `keep`: render and encode what is queued; otherwise drop it (the writers, never finished,
// leave nothing behind).
void FramePipeline::stop(bool keep) {
  snapshots_.close(!keep);
  for (std::thread& t : render_threads_)
    if (t.joinable()) t.join();
  images_.close(!keep);
  if (encode_thread_.joinable()) encode_thread_.join();
  spare_.close(true);
}

void FramePipeline::render_loop(std::promise<void>& ready) {
  std::optional<render::Renderer> renderer;
  try {
    renderer.emplace(setup_.width, setup_.height, setup_.render);
    ready.set_value();
  } catch (...) {
    ready.set_exception(std::current_exception());
    return;
  }
  try {
    const Model& m = *setup_.model;
    Data d(m);
    render::Frame frame = setup_.frame;  // each renderer moves its own copy
    const int scale = std::max(1, setup_.height / 360);
    Snapshot s;
    while (snapshots_.pop(s)) {
      d.X_WB = s.X_WB;
      for (size_t f = 0; f < m.frames.size(); ++f)
        d.X_WF[f] = m.frames[f].body >= 0 ? s.X_WB[m.frames[f].body] * m.frames[f].X_BF : m.frames[f].X_BF;
      render::update_poses(frame, m, d);
      for (size_t o = 0; o < setup_.object_items.size(); ++o)
        frame.items[setup_.object_items[o]].X_WG = s.objects[o] * setup_.object_X_OG[o];
      frame.contacts = s.contacts;
      Rendered r;
      r.index = s.index;
      spare_.try_pop(r.image);  // an image the encoder is done with: no new buffer
      renderer->render(frame, setup_.camera, r.image);
      render::draw_text(r.image, 4 * scale, 4 * scale, s.caption, scale);
      if (!images_.push(std::move(r))) break;
    }
  } catch (...) {
    fail();
  }
}

void FramePipeline::encode_loop() {
  try {
    std::map<int, render::Image> waiting;  // frames that came before their turn
    Rendered r;
    while (images_.pop(r)) {
      waiting.emplace(r.index, std::move(r.image));
      for (auto it = waiting.find(frames_); it != waiting.end(); it = waiting.find(frames_)) {
        for (render::VideoWriter& w : writers_) w.add(it->second);
        ++frames_;
        render::Image done = std::move(it->second);
        waiting.erase(it);
        // Never waits: once the renderers have stopped taking buffers back, a full channel
        // would block the encoder for good (the run hung at its end about one time in ten).
        spare_.try_push(std::move(done));
      }
    }
    if (!waiting.empty()) throw Error("video: frames missing from the renderers");
  } catch (...) {
    fail();
  }
}

}  // namespace klimt::run
