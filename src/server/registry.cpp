// What the server holds: ids, closing worlds, releasing the sessions whose grace is over, and
// the render thread.
#include <functional>
#include <future>
#include <random>
#include <thread>

#include "server/internal.hpp"

namespace klimt::server {

std::string Registry::new_id(const char* prefix) {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(rng()));
  std::lock_guard lock(mutex);
  return std::string(prefix) + "-" + std::to_string(++counter) + "-" + hex;
}

void Registry::close(WorldEntry& world) {
  {
    std::lock_guard lock(world.mutex);
    world.closed = true;
  }
  world.round_cv.notify_all();
  std::lock_guard lock(world.watch_mutex);
  for (const auto& w : world.watchers) {
    std::lock_guard wl(w->mutex);
    w->ended = true;
    w->cv.notify_all();
  }
  world.watchers.clear();
  world.watcher_count = 0;
}

int Registry::release_expired(std::chrono::milliseconds grace) {
  std::vector<std::shared_ptr<WorldEntry>> closing;
  std::vector<std::string> gone;
  int released = 0;
  {
    std::lock_guard lock(mutex);
    const auto now = Clock::now();
    for (auto s = sessions.begin(); s != sessions.end();) {
      if (s->second.connections > 0 || now - s->second.disconnected_at < grace) {
        ++s;
        continue;
      }
      const std::string id = s->first;
      for (auto w = worlds.begin(); w != worlds.end();) {
        if (w->second->owner == id) {
          closing.push_back(w->second);
          w = worlds.erase(w);
        } else {
          ++w;
        }
      }
      std::erase_if(models, [&](const auto& m) { return m.second->owner == id; });
      s = sessions.erase(s);
      gone.push_back(id);
      ++released;
    }
  }
  // Outside the registry's lock: closing waits for the world's running call.
  for (const auto& w : closing) close(*w);
  if (!gone.empty()) {
    // A lockstep world no longer waits for a controller that is gone.
    std::vector<std::shared_ptr<WorldEntry>> rest;
    {
      std::lock_guard lock(mutex);
      for (const auto& [id, w] : worlds) rest.push_back(w);
    }
    for (const auto& w : rest) {
      std::lock_guard lock(w->mutex);
      for (const std::string& id : gone)
        if (w->controllers.erase(id) > 0) {
          if (w->lockstep > 0) --w->lockstep;
          w->round_inputs.erase(id);
        }
      w->round_cv.notify_all();
    }
  }
  return released;
}

void Registry::release_all() {
  std::map<std::string, std::shared_ptr<WorldEntry>> all;
  {
    std::lock_guard lock(mutex);
    all.swap(worlds);
    models.clear();
    sessions.clear();
  }
  for (const auto& [id, w] : all) close(*w);
}

// ---- The render thread ----

struct RenderThread::Impl {
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<std::function<void()>> jobs;
  bool stop = false;
  // Renderers by size, made on the thread; a few sizes are kept.
  std::map<std::pair<int, int>, std::unique_ptr<render::Renderer>> renderers;
  std::thread thread;

  void run() {
    for (;;) {
      std::function<void()> job;
      {
        std::unique_lock lock(mutex);
        cv.wait(lock, [&] { return stop || !jobs.empty(); });
        if (jobs.empty()) break;
        job = std::move(jobs.front());
        jobs.pop_front();
      }
      job();
    }
    renderers.clear();  // their GL contexts belong to this thread
  }
};

RenderThread::RenderThread() : impl_(std::make_unique<Impl>()) {
  impl_->thread = std::thread([this] { impl_->run(); });
}

RenderThread::~RenderThread() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->stop = true;
  }
  impl_->cv.notify_all();
  impl_->thread.join();
}

render::Image RenderThread::render(const render::Frame& frame, const render::Camera& camera, int width, int height) {
  auto task = std::make_shared<std::packaged_task<render::Image()>>([this, &frame, &camera, width, height] {
    auto& r = impl_->renderers[{width, height}];
    if (!r) {
      if (impl_->renderers.size() > 4) {
        // Drop the others (sizes clients asked for once), keep this one.
        auto mine = std::move(r);
        impl_->renderers.clear();
        impl_->renderers[{width, height}] = std::move(mine);
      }
      auto& slot = impl_->renderers[{width, height}];
      if (!slot) slot = std::make_unique<render::Renderer>(width, height);
      return slot->render(frame, camera);
    }
    return r->render(frame, camera);
  });
  std::future<render::Image> result = task->get_future();
  {
    std::lock_guard lock(impl_->mutex);
    impl_->jobs.emplace_back([task] { (*task)(); });
  }
  impl_->cv.notify_one();
  return result.get();  // rethrows the renderer's klimt::Error
}

}  // namespace klimt::server
