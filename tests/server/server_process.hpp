// A `klimt serve` process for the server tests: started on a free loopback port (--listen
// 127.0.0.1:0 --port-file), ready once the port file appears, stopped with SIGTERM (its exit
// status is checked: a graceful shutdown exits 0).
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace klimt::test {

class ServerProcess {
 public:
  /// `listen`: empty for a free loopback port, else e.g. "unix:PATH".
  explicit ServerProcess(std::vector<std::string> extra, const std::string& listen = "") : listen_(listen) {
    dir_ = std::filesystem::temp_directory_path() /
           ("klimt-server-test-" + std::to_string(getpid()) + "-" + std::to_string(counter()++));
    std::filesystem::create_directories(dir_);
    const std::string port_file = (dir_ / "port").string();
    std::vector<std::string> args = {KLIMT_CLI, "serve", "--listen", listen.empty() ? "127.0.0.1:0" : listen, "--port-file", port_file,
                                     "--work-dir", (dir_ / "work").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    // Its "listening on" line would clutter the test log.
    posix_spawn_file_actions_addopen(&actions, 1, (dir_ / "stdout").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    // Two malloc arenas at most: on a loaded machine gRPC's threads otherwise open arenas one by
    // one (8 MiB steps of RSS), which the memory test cannot tell from a leak.
    std::vector<std::string> env_strings;
    for (char** e = environ; *e; ++e)
      if (std::string(*e).rfind("MALLOC_ARENA_MAX=", 0) != 0) env_strings.push_back(*e);
    env_strings.push_back("MALLOC_ARENA_MAX=2");
    std::vector<char*> env;
    for (auto& e : env_strings) env.push_back(e.data());
    env.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), env.data()) != 0)
      throw std::runtime_error("cannot start " + args[0]);
    posix_spawn_file_actions_destroy(&actions);
    // Ready when the port file is there (written atomically once the server listens); a
    // generous limit for a loaded machine.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      std::ifstream in(port_file);
      if (in >> port_) break;  // 0 for a Unix socket
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error("klimt serve exited at start");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (port_ < 0 || (port_ == 0 && listen.empty()))
      throw std::runtime_error("klimt serve did not write its port within 60 s");
  }

  ~ServerProcess() {
    if (pid_ > 0) stop();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  /// SIGTERM, then its exit status (0: a graceful shutdown).
  int stop() {
    if (pid_ <= 0) return -1;
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

  std::string address() const { return listen_.empty() ? "127.0.0.1:" + std::to_string(port_) : listen_; }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  const std::filesystem::path& dir() const { return dir_; }

  /// The process's resident memory, kB (VmRSS of /proc/PID/status).
  long rss_kb() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
    std::string key;
    while (in >> key) {
      if (key == "VmRSS:") {
        long kb = 0;
        in >> kb;
        return kb;
      }
      std::getline(in, key);
    }
    return -1;
  }

 private:
  static int& counter() {
    static int n = 0;
    return n;
  }
  std::filesystem::path dir_;
  std::string listen_;
  pid_t pid_ = -1;
  int port_ = -1;
};

}  // namespace klimt::test
