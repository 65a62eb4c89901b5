// The sweep's run: the output folder prepared (or resumed), every variant's files written, the
// variants handed to worker processes (and MPI ranks) as slots free up, each result recorded in
// results.json and results.csv (atomically) as it arrives, report.html at the end.
#include <fcntl.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "klimt/error.hpp"
#include "sweep/internal.hpp"
#include "sweep/mpi.hpp"
#include "sweep/workers.hpp"

extern char** environ;

namespace klimt::sweep {

namespace fs = std::filesystem;
using nlohmann::json;

namespace detail {

volatile std::sig_atomic_t g_stop = 0;

namespace {
void on_stop(int sig) { g_stop = sig; }
const int kStopSignals[3] = {SIGINT, SIGTERM, SIGHUP};

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The last "error: ..." line a run printed (without "error: "), else its last line.
std::string last_error(const std::string& log) {
  std::istringstream in(log);
  std::string line, error, last;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    last = line;
    if (line.rfind("error: ", 0) == 0) error = line.substr(7);
  }
  return error.empty() ? last : error;
}

void sleep_ms(int ms) {
  timespec t{0, ms * 1000000L};
  nanosleep(&t, nullptr);
}

}  // namespace

StopSignals::StopSignals() {
  g_stop = 0;
  struct sigaction sa {};
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  for (int k = 0; k < 3; ++k) sigaction(kStopSignals[k], &sa, &old_[k]);
}

StopSignals::~StopSignals() {
  for (int k = 0; k < 3; ++k) sigaction(kStopSignals[k], &old_[k], nullptr);
}

int cores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
}

void remove_partial(const std::string& variants_dir, const std::string& id) {
  std::error_code ec;
  for (const std::string& prefix : {"." + id + ".tmp-", id + ".old-"})
    for (const auto& e : fs::directory_iterator(variants_dir, ec))
      if (e.path().filename().string().rfind(prefix, 0) == 0) fs::remove_all(e.path(), ec);
}

LocalRunner::LocalRunner(const Sweep& sweep, const SweepOptions& options, const std::string& variants_dir, int jobs, int share)
    : sweep_(sweep), variants_dir_(variants_dir), jobs_(std::max(1, jobs)) {
  exe_ = options.klimt;
  if (exe_.empty()) {
    std::error_code ec;
    exe_ = fs::read_symlink("/proc/self/exe", ec).string();
    if (ec) throw Error("sweep: cannot find the klimt executable (/proc/self/exe): " + ec.message());
  }
  args_ = {"--quiet"};
  if (!options.video) args_.push_back("--no-video");
  if (!options.plots) args_.push_back("--no-plots");
  if (options.timeout_s > 0) args_.insert(args_.end(), {"--timeout", format_number(options.timeout_s)});
  if (options.max_memory_mb > 0) args_.insert(args_.end(), {"--max-memory", format_number(options.max_memory_mb)});
  for (const std::string& p : options.load.package_path) {
    args_.push_back("--package-path");
    args_.push_back(p);
  }
  // llvmpipe's rasterizer threads: the cores shared among the runs at once (unless set).
  bool lp = false;
  for (char** e = environ; *e; ++e) {
    env_.emplace_back(*e);
    lp = lp || env_.back().rfind("LP_NUM_THREADS=", 0) == 0;
  }
  if (!lp) {
    lp_threads_ = std::to_string(std::max(1, cores() / std::max(1, share)));
    env_.push_back("LP_NUM_THREADS=" + lp_threads_);
  }
  if (options.klimt.empty()) in_process_ = options.in_process;
}

namespace {

// The threads of this process (a fork of a process with more than one may only exec).
int threads_of_this_process() {
  std::error_code ec;
  int n = 0;
  for (auto it = fs::directory_iterator("/proc/self/task", ec); !ec && it != fs::directory_iterator(); it.increment(ec)) ++n;
  return ec ? 0 : n;
}

}  // namespace

LocalRunner::~LocalRunner() {
  for (const Job& j : running_) kill(j.pid, SIGKILL);
  for (const Job& j : running_) {
    int status = 0;
    waitpid(j.pid, &status, 0);
    remove_partial(variants_dir_, sweep_.variants[j.index].id);
  }
}

void LocalRunner::start(const Variant& v) {
  const std::string scene = (fs::path(variants_dir_) / (v.id + ".yaml")).string();
  const std::string out = (fs::path(variants_dir_) / v.id).string();
  const std::string log = (fs::path(variants_dir_) / (v.id + ".log")).string();
  std::vector<std::string> args = {exe_, "run", scene, "-o", out};
  args.insert(args.end(), args_.begin(), args_.end());
  // Everything the child needs is made before fork(): after it only async-signal-safe calls.
  std::vector<char*> argv, envp;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  for (std::string& e : env_) envp.push_back(e.data());
  envp.push_back(nullptr);
  const int log_fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) throw Error(log + ": cannot be written: " + std::strerror(errno));
  const int null_fd = ::open("/dev/null", O_RDWR | O_CLOEXEC);
  const bool in_process = in_process_ && threads_of_this_process() == 1;
  // Nothing buffered here may be written twice by the child.
  std::fflush(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    ::close(log_fd);
    if (null_fd >= 0) ::close(null_fd);
    throw Error("sweep: cannot start a worker process: " + std::string(std::strerror(errno)));
  }
  if (pid == 0) {
    // The run dies with the sweep (kill -9 of the sweep loses only the variants in flight).
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    if (null_fd >= 0) {
      dup2(null_fd, STDIN_FILENO);
      dup2(null_fd, STDOUT_FILENO);
    }
    dup2(log_fd, STDERR_FILENO);
    if (in_process) {
      // One thread: the child may do anything the parent could. The sweep's signal handlers go,
      // the run installs its own; the rendering threads as an exec'd run would get them.
      for (int s : {SIGINT, SIGTERM, SIGHUP}) signal(s, SIG_DFL);
      if (!lp_threads_.empty()) setenv("LP_NUM_THREADS", lp_threads_.c_str(), 1);
      const int code = in_process_(static_cast<int>(argv.size()) - 1, argv.data());
      std::fflush(nullptr);
      _exit(code);
    }
    execve(exe_.c_str(), argv.data(), envp.data());
    _exit(127);
  }
  ::close(log_fd);
  if (null_fd >= 0) ::close(null_fd);
  running_.push_back({v.index, pid, std::chrono::steady_clock::now()});
}

json LocalRunner::finish(const Job& job, int status, bool stopping) {
  const Variant& v = sweep_.variants[job.index];
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - job.start).count();
  const fs::path log = fs::path(variants_dir_) / (v.id + ".log");
  const std::string text = read_text(log);
  std::error_code ec;
  remove_partial(variants_dir_, v.id);
  const fs::path report = fs::path(variants_dir_) / v.id / "report.json";
  const bool exited_ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (stopping && !(exited_ok && fs::exists(report))) {
    // Interrupted: nothing of it stays, so that --resume runs it again.
    fs::remove_all(fs::path(variants_dir_) / v.id, ec);
    fs::remove(log, ec);
    return {{"index", v.index}, {"interrupted", true}};
  }
  if (text.empty()) fs::remove(log, ec);
  std::string st = "ok", error;
  json rep = json::object();
  if (exited_ok) {
    try {
      rep = json::parse(read_text(report));
    } catch (const std::exception&) {
      st = "failed";
      error = "the run ended without a readable report.json";
    }
  } else if (WIFEXITED(status)) {
    st = "failed";
    error = last_error(text);
    if (WEXITSTATUS(status) == 127 && error.empty()) error = "the run could not be started (" + exe_ + ")";
    if (error.empty()) error = "the run exited with status " + std::to_string(WEXITSTATUS(status));
  } else {
    st = "crashed";
    const int sig = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    error = "the run's process was killed by signal " + std::to_string(sig) + " (" + strsignal(sig) + ")";
    const std::string last = last_error(text);
    if (!last.empty()) error += "; its last words: " + last;
  }
  if (st != "ok") fs::remove_all(fs::path(variants_dir_) / v.id, ec);
  return record(sweep_, v, st, error, wall, rep, "");
}

std::vector<json> LocalRunner::poll() {
  std::vector<json> out;
  for (size_t k = 0; k < running_.size();) {
    int status = 0;
    const pid_t r = waitpid(running_[k].pid, &status, WNOHANG);
    if (r == 0 || (r < 0 && errno == EINTR)) {
      ++k;
      continue;
    }
    const Job job = running_[k];
    running_.erase(running_.begin() + static_cast<long>(k));
    if (r < 0) status = 0x7f00;  // lost (ECHILD): recorded as a failure below
    out.push_back(finish(job, status, g_stop != 0));
  }
  return out;
}

std::vector<json> LocalRunner::stop() {
  for (const Job& j : running_) kill(j.pid, SIGTERM);
  std::vector<json> out;
  for (const Job& j : running_) {
    int status = 0;
    while (waitpid(j.pid, &status, 0) < 0 && errno == EINTR) {
    }
    out.push_back(finish(j, status, true));
  }
  running_.clear();
  return out;
}

}  // namespace detail

namespace {

// The output folder: made, or resumed (the records whose inputs are unchanged kept), with every
// pending variant's files written.
class Output {
 public:
  Output(const Sweep& sweep, const SweepOptions& options)
      : sweep_(sweep), dir_(options.output_dir.empty() ? (fs::path("out") / sweep.name).string() : options.output_dir),
        variants_((fs::path(dir_) / "variants").string()), builder_(sweep, options.load) {}

  const std::string& dir() const { return dir_; }
  const std::string& variants_dir() const { return variants_; }
  const detail::Builder& builder() const { return builder_; }
  json& records() { return records_; }

  // Returns the indices still to run, in order.
  std::vector<int> prepare(bool resume) {
    std::error_code ec;
    std::map<std::string, json> earlier;
    if (resume && fs::exists(fs::path(dir_) / "results.json")) {
      try {
        const json r = json::parse(detail::read_text(fs::path(dir_) / "results.json"));
        for (const json& v : r.at("variants")) earlier[v.at("id").get<std::string>()] = v;
      } catch (const std::exception& e) {
        throw Error((fs::path(dir_) / "results.json").string() + ": cannot be resumed from: " + e.what());
      }
    }
    if (!resume) {
      fs::remove_all(variants_, ec);
      for (const char* f : {"results.json", "results.csv", "report.html"}) fs::remove(fs::path(dir_) / f, ec);
    }
    fs::create_directories(variants_, ec);
    if (ec) throw Error(variants_ + ": cannot be made: " + ec.message());
    // What runs killed with the sweep left behind (temporary folders of their outputs).
    for (const auto& e : fs::directory_iterator(variants_, ec)) {
      const std::string n = e.path().filename().string();
      if (n.find(".tmp-") != std::string::npos || n.find(".old-") != std::string::npos) fs::remove_all(e.path(), ec);
    }
    records_ = json::array();
    std::vector<int> pending;
    for (const Variant& v : sweep_.variants) {
      std::vector<std::optional<std::string>> values(v.values.begin(), v.values.end());
      const detail::VariantFiles files = builder_.build(values, v.id, variants_);
      digests_.push_back(files.digest);
      const auto it = earlier.find(v.id);
      if (it != earlier.end() && it->second.value("digest", "") == files.digest &&
          (it->second.value("status", "") != "ok" || fs::exists(fs::path(variants_) / v.id / "report.json"))) {
        records_.push_back(it->second);
        ++skipped_;
        continue;
      }
      fs::remove_all(fs::path(variants_) / v.id, ec);
      write_file_atomically((fs::path(variants_) / files.scene_file).string(), files.scene_text);
      for (const auto& [file, text] : files.models) write_file_atomically((fs::path(variants_) / file).string(), text);
      pending.push_back(v.index);
    }
    return pending;
  }

  void add(json rec) {
    rec["digest"] = digests_.at(rec.at("index").get<size_t>());
    records_.push_back(std::move(rec));
  }

  std::string write(double wall, bool finished) {
    auto [results, csv] = detail::results_files(sweep_, records_, wall, finished);
    write_file_atomically((fs::path(dir_) / "results.json").string(), results);
    write_file_atomically((fs::path(dir_) / "results.csv").string(), csv);
    return results;
  }

  void write_report(const std::string& results) {
    detail::write_replay_assets(json::parse(results), dir_, viewer_js());
    write_file_atomically((fs::path(dir_) / "report.html").string(),
                          detail::sweep_report_html(sweep_, json::parse(results), builder_.scene_text(), dir_));
  }

  int skipped() const { return skipped_; }

  // The 3D viewer's script the build copied from web/node_modules: $KLIMT_VIEWER_JS, else the
  // installed one (share/klimt/web, relative to the executable), else the build tree's.
  static std::string viewer_js() {
    if (const char* e = std::getenv("KLIMT_VIEWER_JS")) return e;
    std::error_code ec;
#ifdef KLIMT_VIEWER_JS_INSTALLED
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec && fs::exists(exe.parent_path() / KLIMT_VIEWER_JS_INSTALLED, ec))
      return (exe.parent_path() / KLIMT_VIEWER_JS_INSTALLED).lexically_normal().string();
#endif
#ifdef KLIMT_VIEWER_JS_BUILD
    return KLIMT_VIEWER_JS_BUILD;
#else
    return "";
#endif
  }

 private:
  const Sweep& sweep_;
  std::string dir_, variants_;
  detail::Builder builder_;
  json records_ = json::array();
  std::vector<std::string> digests_;
  int skipped_ = 0;
};

}  // namespace

SweepResult run_sweep(const Sweep& sweep, const SweepOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  detail::Mpi mpi = detail::mpi_start();
  const int jobs = options.jobs > 0 ? options.jobs : (mpi.size > 1 ? 1 : detail::cores());
  const std::string dir = options.output_dir.empty() ? (fs::path("out") / sweep.name).string() : options.output_dir;
  const std::string variants_dir = (fs::path(dir) / "variants").string();
  detail::StopSignals signals;
  SweepResult result;
  result.output_dir = dir;
  result.total = static_cast<int>(sweep.variants.size());
  if (mpi.rank > 0) {
    // A worker rank: runs what rank 0 hands out until it says stop.
    detail::mpi_worker(mpi, sweep, options, variants_dir, jobs);
    detail::mpi_end(mpi);
    return result;
  }
  Output out(sweep, options);
  std::vector<int> queue;
  try {
    queue = out.prepare(options.resume);
  } catch (...) {
    if (mpi.size > 1) detail::mpi_remote(mpi, jobs)->stop();
    detail::mpi_end(mpi);
    throw;
  }
  std::string results = out.write(seconds(), queue.empty());
  result.skipped = out.skipped();
  std::unique_ptr<detail::Remote> remote = mpi.size > 1 ? detail::mpi_remote(mpi, jobs) : nullptr;
  {
    detail::LocalRunner local(sweep, options, variants_dir, jobs, jobs);
    size_t next = 0;
    Progress progress;
    progress.total = result.total;
    progress.done = out.skipped();
    auto take = [&](std::vector<json> recs) {
      for (json& r : recs) {
        if (r.contains("interrupted")) continue;  // not recorded: --resume runs it again
        ++progress.done;
        if (r["status"] != "ok") ++progress.failed;
        char buf[64];
        std::snprintf(buf, sizeof buf, " %.1f s", r["wall_time"].get<double>());
        progress.last = r["id"].get<std::string>() + " " + r["status"].get<std::string>() + buf;
        if (r["error"].is_string()) progress.last += ": " + r["error"].get<std::string>();
        out.add(std::move(r));
        results = out.write(seconds(), false);
        progress.running = local.running() + (remote ? remote->running() : 0);
        progress.wall_time = seconds();
        if (options.progress) options.progress(progress);
      }
    };
    while (next < queue.size() || local.running() > 0 || (remote && remote->running() > 0)) {
      if (detail::g_stop) {
        take(local.stop());
        if (remote) take(remote->stop());
        remote.reset();
        result.interrupted = true;
        break;
      }
      // Remote ranks first: rank 0's own slots keep it responsive to the others.
      while (next < queue.size() && remote && remote->free() > 0) remote->start(queue[next++]);
      while (next < queue.size() && local.free() > 0) local.start(sweep.variants[static_cast<size_t>(queue[next++])]);
      std::vector<json> done = local.poll();
      if (remote)
        for (json& r : remote->poll()) done.push_back(std::move(r));
      if (done.empty()) detail::sleep_ms(1);  // a finished run waits 0.5 ms on average
      take(std::move(done));
    }
  }
  if (remote) remote->stop();
  detail::mpi_end(mpi);
  results = out.write(seconds(), !result.interrupted);
  out.write_report(results);
  result.results_json = results;
  for (const json& r : out.records()) (r["status"] == "ok" ? result.ok : result.failed)++;
  return result;
}

}  // namespace klimt::sweep
