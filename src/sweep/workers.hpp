// Variants running in processes of their own: each is `klimt run DIR/variants/ID.yaml -o
// DIR/variants/ID`, an ordinary scene run, so that a crash takes only its own variant and a
// variant gives the same bytes whichever worker runs it and after whatever ran before.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <csignal>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "klimt/sweep.hpp"

namespace klimt::sweep::detail {

/// Set by SIGINT, SIGTERM or SIGHUP while a sweep runs (the signal's number).
extern volatile std::sig_atomic_t g_stop;
/// Installs the handlers that set g_stop (restored by the destructor).
class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_[3];
};

/// The processors this process may run on.
int cores();

/// Removes what a run killed half-way leaves of variant `id` (its temporary output folders).
void remove_partial(const std::string& variants_dir, const std::string& id);

/// Starts and reaps the runs of variants on this machine.
class LocalRunner {
 public:
  /// `jobs`: how many may run at once here; `share`: how many run at once on this machine in
  /// all (the rendering threads of each run are the cores over it).
  LocalRunner(const Sweep& sweep, const SweepOptions& options, const std::string& variants_dir, int jobs, int share);
  ~LocalRunner();  ///< kills what still runs
  LocalRunner(const LocalRunner&) = delete;
  LocalRunner& operator=(const LocalRunner&) = delete;

  int free() const { return jobs_ - static_cast<int>(running_.size()); }
  int running() const { return static_cast<int>(running_.size()); }
  void start(const Variant& v);
  /// The records of the runs that ended (without waiting). After g_stop, a run that did not end
  /// well gives {index, interrupted: true} instead, and its outputs are removed (--resume runs it
  /// again).
  std::vector<nlohmann::json> poll();
  /// Sends SIGTERM to every run, waits for them and returns their records (as poll() after
  /// g_stop: interrupted ones marked so).
  std::vector<nlohmann::json> stop();

 private:
  struct Job {
    int index;
    pid_t pid;
    std::chrono::steady_clock::time_point start;
  };
  nlohmann::json finish(const Job& job, int status, bool stopping);

  const Sweep& sweep_;
  std::string variants_dir_, exe_;
  std::vector<std::string> args_;  ///< after the scene and the output folder
  std::vector<std::string> env_;
  std::function<int(int, char**)> in_process_;  ///< SweepOptions::in_process, when it may be used
  std::string lp_threads_;                       ///< LP_NUM_THREADS for in-process children; empty: set
  int jobs_;
  std::vector<Job> running_;
};

/// Other processes that run variants: the MPI ranks (mpi.cpp).
class Remote {
 public:
  virtual ~Remote() = default;
  virtual int free() const = 0;
  virtual int running() const = 0;
  virtual void start(int index) = 0;
  virtual std::vector<nlohmann::json> poll() = 0;
  /// Tells every rank to end, killing what runs there; returns the records that came back.
  virtual std::vector<nlohmann::json> stop() = 0;
};

}  // namespace klimt::sweep::detail
