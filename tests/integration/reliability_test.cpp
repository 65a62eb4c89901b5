// Reliability (issue 17), end to end through the CLI: the same scene gives the same bytes with any
// number of rendering threads; SIGINT/SIGTERM, --timeout, --max-memory, a full disk and a
// read-only output folder end a run with one message and leave the file system as it was; many
// short runs in a row never hang (the encoder hang of issue 14 had to be found by luck); `klimt
// check` reads everything a run needs; inputs far beyond any real robot are refused quickly.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "test_support.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

const klimt::test::TempDir& scratch() {
  static const klimt::test::TempDir dir("klimt_reliability");
  return dir;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct CliRun {
  int code = -1;
  std::string out, err;
  double seconds = 0;
};

// Runs the CLI in the source folder with a limit; `env` is prefixed to the command.
CliRun klimt_cli(const std::string& args, const std::string& env = "", int limit_s = 180) {
  static int n = 0;
  const std::string tag = std::to_string(++n);
  const std::string out = (scratch() / ("stdout" + tag)).string(), err = (scratch() / ("stderr" + tag)).string();
  const std::string cmd = "cd " + klimt::test::source_path("") + " && " + env + " timeout " + std::to_string(limit_s) +
                          " " + KLIMT_CLI + " " + args + " >" + out + " 2>" + err;
  const Clock::time_point t0 = Clock::now();
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// Every file and folder under `dir`, relative, sorted: "the file system as it was" is this set.
std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> names;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); it != fs::recursive_directory_iterator(); it.increment(ec))
    names.insert(fs::relative(it->path(), dir).string());
  return names;
}

// The temporary folder the interrupted runs get (TMPDIR): whatever they leave in it is theirs.
fs::path run_tmpdir() {
  const fs::path p = scratch() / "tmpdir";
  fs::create_directories(p);
  return p;
}

json without_wall_times(json j) {
  if (j.is_object()) {
    json out = json::object();
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key().find("wall") == std::string::npos && it.key() != "real_time_factor")
        out[it.key()] = without_wall_times(it.value());
    return out;
  }
  if (j.is_array())
    for (json& e : j) e = without_wall_times(e);
  return j;
}

// A short scene of the paper's gripper on its one-link arm, whose run renders and encodes a
// video (the threads a hang would live in) in about a second.
fs::path short_scene() {
  const fs::path p = scratch() / "short.yaml";
  if (!fs::exists(p))
    std::ofstream(p) << "name: short\nrobots:\n"
                        "  - {name: m2, model: " << klimt::test::source_path("assets/paper/m2.yaml") << ", base: {xyz: [0, 0, 0]}}\n"
                        "  - {name: m1, model: " << klimt::test::source_path("assets/paper/m1.yaml") << ", mount: {on: m2, at: RTCP}}\n"
                        "program:\n  - ptp: {robot: m2, to: [0.3], speed: 1}\n  - grip: {robot: m1, close: 0.01, speed: 1}\n"
                        "simulation: {dt: 0.001, settle: 0.1}\n"
                        "output: {video: true, fps: 15, size: [96, 64], plots: false, keyframes: false, replay: false}\n";
  return p;
}

// ---- Reproducibility ---------------------------------------------------------------------------

// Two shipped scenes, each run with one and with four rasterizer threads (llvmpipe's
// LP_NUM_THREADS), video and key frames on: trajectory.csv and the key frames are the same bytes,
// report.json the same numbers apart from wall times.
TEST(Reliability, TheSameSceneGivesTheSameBytesWithAnyNumberOfRenderingThreads) {
  for (const char* scene : {"scenes/paper_m1_on_m2.yaml", "scenes/step_response.yaml"}) {
    SCOPED_TRACE(scene);
    const fs::path a = scratch() / (fs::path(scene).stem().string() + "_t1");
    const fs::path b = scratch() / (fs::path(scene).stem().string() + "_t4");
    const std::string opts = std::string(" --size 160x120 --fps 10 --no-plots --no-replay --quiet -o ");
    const CliRun ra = klimt_cli("run " + std::string(scene) + opts + a.string(), "LP_NUM_THREADS=1");
    const CliRun rb = klimt_cli("run " + std::string(scene) + opts + b.string(), "LP_NUM_THREADS=4");
    ASSERT_EQ(ra.code, 0) << ra.err;
    ASSERT_EQ(rb.code, 0) << rb.err;
    const std::string csv = slurp(a / "trajectory.csv");
    ASSERT_GT(csv.size(), 10000u);
    EXPECT_TRUE(csv == slurp(b / "trajectory.csv")) << "trajectory.csv differs";
    const json ja = without_wall_times(json::parse(slurp(a / "report.json")));
    const json jb = without_wall_times(json::parse(slurp(b / "report.json")));
    EXPECT_TRUE(ja == jb) << json::diff(ja, jb).dump();
    int keyframes = 0;
    for (const auto& e : fs::directory_iterator(a / "keyframes")) {
      EXPECT_TRUE(slurp(e.path()) == slurp(b / "keyframes" / e.path().filename())) << e.path().filename() << " differs";
      ++keyframes;
    }
    EXPECT_GE(keyframes, 2);
    EXPECT_GT(fs::file_size(a / "video.mp4"), 1000u);
  }
}

// ---- Interrupts and guards ---------------------------------------------------------------------

struct Interrupted {
  int code = -1;
  int killed_by = 0;  ///< the signal that ended the process, when it did not exit
  double after_signal = 0;  ///< seconds from the signal to the process's end
  std::string err;
};

// Starts `klimt run ARGS`, sends `sig` after `delay` seconds and waits for the end.
Interrupted interrupt_run(const std::vector<std::string>& args, double delay, int sig) {
  const std::string err_path = (scratch() / "interrupt_stderr").string();
  const pid_t pid = fork();
  if (pid == 0) {
    if (chdir(klimt::test::source_path("").c_str()) != 0) _exit(127);
    setenv("TMPDIR", run_tmpdir().c_str(), 1);
    if (!freopen(err_path.c_str(), "w", stderr) || !freopen("/dev/null", "w", stdout)) _exit(127);
    std::vector<char*> argv{const_cast<char*>(KLIMT_CLI), const_cast<char*>("run")};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(KLIMT_CLI, argv.data());
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(delay));
  kill(pid, sig);
  const Clock::time_point t0 = Clock::now();
  int status = 0;
  // Bounded wait: a run that ignores the signal is killed after 20 s and fails the test.
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (Clock::now() - t0 > std::chrono::seconds(20)) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  Interrupted r;
  r.after_signal = std::chrono::duration<double>(Clock::now() - t0).count();
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.killed_by = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  r.err = slurp(err_path);
  return r;
}

// SIGINT at several points of the demo (assembling and planning, the simulation with the video
// being rendered and encoded, late in the run) and SIGTERM once: exit 128 + signal, one message,
// within a second of the signal, and the output's parent folder and the temporary folder as
// they were (no half-written output folder, no temporary files). The points are fractions of an
// uninterrupted run timed first on this machine: fixed delays let a fast machine finish the run
// before the last signal (as CI did at 4 s).
TEST(Reliability, SigintOrSigtermEndsARunWithinASecondAndLeavesNothing) {
  const std::vector<std::string> args{"scenes/demo.yaml", "--size", "320x240"};
  const CliRun whole = klimt_cli("run scenes/demo.yaml --size 320x240 --quiet -o " + (scratch() / "uninterrupted").string());
  ASSERT_EQ(whole.code, 0) << whole.err;
  const double t = whole.seconds;
  ASSERT_GT(t, 1.5) << "the demo ran too briefly to be interrupted at several points";
  const fs::path parent = scratch() / "interrupted";
  fs::create_directories(parent);
  struct Case {
    double delay;
    int sig;
  };
  for (const Case c : {Case{0.5, SIGINT}, Case{0.35 * t, SIGINT}, Case{0.75 * t, SIGINT}, Case{0.55 * t, SIGTERM}}) {
    SCOPED_TRACE("signal " + std::to_string(c.sig) + " after " + std::to_string(c.delay) + " s");
    std::vector<std::string> a = args;
    a.insert(a.end(), {"-o", (parent / "demo").string()});
    // A run that ended before the signal came (the machine got faster than when it was timed)
    // proves nothing: its output is taken away and the case tried again earlier in the run.
    Interrupted r;
    double delay = c.delay;
    for (int attempt = 0; attempt < 4; ++attempt, delay *= 0.6) {
      r = interrupt_run(a, delay, c.sig);
      if (r.code != 0) break;
      fs::remove_all(parent / "demo");
    }
    ASSERT_NE(r.code, 0) << "the run ended before every signal";
    EXPECT_LT(r.after_signal, 1.0);
    // The first signal may come while the process is still starting (the dynamic loader, before
    // main installs its handler; seen on a loaded machine): the default action then ends it,
    // which is as good, since nothing is written yet. Later ones meet the handler.
    if (c.delay < 1 && r.killed_by == c.sig) {
      EXPECT_TRUE(r.err.empty()) << r.err;
    } else {
      EXPECT_EQ(r.code, 128 + c.sig) << r.err;
      EXPECT_NE(r.err.find(c.sig == SIGINT ? "interrupted by SIGINT" : "interrupted by SIGTERM"), std::string::npos) << r.err;
      EXPECT_NE(r.err.find("nothing was written"), std::string::npos) << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
    EXPECT_TRUE(listing(parent).empty()) << "left behind: " << *listing(parent).begin();
    EXPECT_TRUE(listing(run_tmpdir()).empty()) << "left in TMPDIR: " << *listing(run_tmpdir()).begin();
  }
}

TEST(Reliability, TimeoutAndMaxMemoryStopARunAndLeaveNothing) {
  const fs::path parent = scratch() / "guarded";
  fs::create_directories(parent);
  const CliRun t = klimt_cli("run scenes/demo.yaml --size 160x120 --timeout 1.5 -o " + (parent / "demo").string());
  EXPECT_EQ(t.code, 1) << t.err;
  EXPECT_NE(t.err.find("stopped by --timeout 1.5 s"), std::string::npos) << t.err;
  EXPECT_LT(t.seconds, 6.0);  // the demo runs for about ten
  const CliRun m = klimt_cli("run scenes/demo.yaml --size 160x120 --max-memory 20 -o " + (parent / "demo").string());
  EXPECT_EQ(m.code, 1) << m.err;
  EXPECT_NE(m.err.find("stopped by --max-memory 20 MB"), std::string::npos) << m.err;
  EXPECT_TRUE(listing(parent).empty());
  // The guards are checked: a value that is no positive number is a usage error.
  EXPECT_EQ(klimt_cli("run scenes/demo.yaml --timeout -1").code, 2);
}

// ---- Full disk and read-only output ------------------------------------------------------------

// A small tmpfs where this process may mount one (root); the test then fills a real disk.
struct SmallDisk {
  fs::path path;
  bool mounted = false;
  SmallDisk(const std::string& name, const char* options) : path(scratch() / name) {
    fs::create_directories(path);
    mounted = geteuid() == 0 && mount("tmpfs", path.c_str(), "tmpfs", 0, options) == 0;
  }
  ~SmallDisk() {
    if (mounted) umount(path.c_str());
  }
};

TEST(Reliability, AFullDiskEndsTheRunWithTheReasonAndLeavesNothing) {
  // Through the writer's own hook (always): report.json is the last file a run writes.
  const fs::path parent = scratch() / "full_hook";
  fs::create_directories(parent);
  const CliRun h = klimt_cli("run " + short_scene().string() + " -o " + (parent / "out").string(), "KLIMT_TEST_FULL_DISK=report.json");
  EXPECT_EQ(h.code, 1) << h.err;
  EXPECT_NE(h.err.find("report.json: writing failed (No space left on device)"), std::string::npos) << h.err;
  EXPECT_TRUE(listing(parent).empty());
  // And on a real disk of 64 kB where one can be mounted: whichever writer meets the full disk
  // (video, key frames, plots, CSV) must say so and the run must take its files away again.
  SmallDisk disk("full_tmpfs", "size=64k");
  if (!disk.mounted) {
    std::printf("note: no tmpfs could be mounted here (not root); the hook above stands for a full disk\n");
    return;
  }
  const CliRun r = klimt_cli("run scenes/demo.yaml --size 320x240 -o " + (disk.path / "demo").string());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_TRUE(listing(disk.path).empty()) << "left behind: " << *listing(disk.path).begin();
}

TEST(Reliability, AReadOnlyOutputFolderIsRefusedWithItsName) {
  SmallDisk ro("readonly", "ro,size=64k");
  if (!ro.mounted) fs::permissions(ro.path, fs::perms::owner_read | fs::perms::owner_exec);  // not root: permissions hold
  const CliRun r = klimt_cli("run " + short_scene().string() + " -o " + (ro.path / "sub" / "out").string());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find((ro.path / "sub" / "out").string() + ": cannot make the output folder"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(ro.mounted ? "Read-only file system" : "Permission denied"), std::string::npos) << r.err;
  EXPECT_TRUE(listing(ro.path).empty());
  if (!ro.mounted) fs::permissions(ro.path, fs::perms::owner_all);
}

// ---- Many short runs under a watchdog ----------------------------------------------------------

// The encoder hang of issue 14 showed once in ten runs: twenty runs in a row, each with its
// video, must all finish, each well within its limit (timeout kills a hung one: exit 124).
TEST(Reliability, TwentyShortRunsInARowNeverHang) {
  const fs::path out = scratch() / "loop";
  double slowest = 0;
  for (int i = 0; i < 20; ++i) {
    const CliRun r = klimt_cli("run " + short_scene().string() + " --quiet -o " + out.string(), "", 30);
    ASSERT_EQ(r.code, 0) << "run " << i << (r.code == 124 ? ": hung (killed after 30 s)" : "") << "\n" << r.err;
    ASSERT_TRUE(fs::exists(out / "video.mp4")) << "run " << i;
    slowest = std::max(slowest, r.seconds);
  }
  EXPECT_LT(slowest, 15.0);
}

// ---- klimt check -----------------------------------------------------------------------------

// A URDF of one link with the given visual mesh and inertial block.
fs::path robot_with(const std::string& name, const std::string& mesh, const std::string& inertial) {
  const fs::path p = scratch() / (name + ".urdf");
  std::ofstream(p) << "<robot name=\"" << name << "\"><link name=\"a\">" << inertial
                   << "<visual><geometry><mesh filename=\"" << mesh << "\"/></geometry></visual></link></robot>";
  return p;
}

const char* const kInertial =
    "<inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial>";

fs::path ascii_stl(const std::string& name, double size) {
  const fs::path p = scratch() / name;
  std::ofstream(p) << "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex " << size << " 0 0\nvertex 0 " << size
                   << " 0\nendloop\nendfacet\nendsolid t\n";
  return p;
}

// The new user: a mesh file of garbage bytes passed `klimt check` and failed in the
// renderer and the simulator. Now check reads every mesh as they do.
TEST(Reliability, CheckReadsEveryMeshAndRefusesGarbage) {
  const fs::path garbage = scratch() / "garbage.stl";
  std::ofstream(garbage, std::ios::binary) << std::string("\x13\x37 not a mesh \xff\xfe", 16) << std::string(300, '\x01');
  const CliRun bad = klimt_cli("check " + robot_with("garbage_mesh", garbage.string(), kInertial).string());
  EXPECT_EQ(bad.code, 1) << bad.err;
  EXPECT_NE(bad.err.find("link 'a' visual"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("garbage.stl"), std::string::npos) << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  const CliRun good = klimt_cli("check " + robot_with("good_mesh", ascii_stl("tri.stl", 0.1).string(), kInertial).string());
  EXPECT_EQ(good.code, 0) << good.err;
  EXPECT_NE(good.out.find("1 meshes"), std::string::npos) << good.out;
  // A mesh in millimetres without its scale: 100 m across, a warning (an error with --strict).
  const fs::path mm = robot_with("mm_mesh", ascii_stl("mm.stl", 100).string(), kInertial);
  const CliRun warned = klimt_cli("check " + mm.string());
  EXPECT_EQ(warned.code, 0) << warned.err;
  EXPECT_NE(warned.err.find("warning: " + mm.string() + ": link 'a' visual: mesh"), std::string::npos) << warned.err;
  EXPECT_NE(warned.err.find("millimetres"), std::string::npos) << warned.err;
  EXPECT_EQ(klimt_cli("check --strict " + mm.string()).code, 1);
  // A Collada file whose index list holds a stray character (assimp would loop on it forever).
  const fs::path dae = scratch() / "stray.dae";
  const std::string text = slurp(klimt::test::source_path("tests/fuzz/regressions/mesh/collada_quote_in_index_list")).substr(1);
  std::ofstream(dae) << text;
  const CliRun loop = klimt_cli("check " + robot_with("stray_dae", dae.string(), kInertial).string(), "", 20);
  EXPECT_EQ(loop.code, 1) << loop.err;
  EXPECT_NE(loop.err.find("stray.dae:17: Collada <p> index list holds '''"), std::string::npos) << loop.err;
  // The long fuzz run's out-of-memory findings: a form feed in an index list (assimp skips only
  // space, tab and line ends), and sizes declared past what the file holds (assimp reserves them).
  const std::pair<const char*, const char*> refused[] = {
      {"collada_form_feed_in_index_list", ":31: Collada <p> index list holds '\\x0c'"},
      {"collada_triangle_count_past_the_file", ":9: Collada <triangles> declares 100000000 primitives"},
      {"collada_input_offset_past_the_file", ":9: Collada <triangles> declares 1 primitives with inputs up to offset 100000000"},
      {"collada_vcount_sum_past_the_file", ":9: Collada <polylist> declares 1 primitives"},
      {"collada_float_array_count_past_the_file", ":4: Collada <float_array> declares 1000000000 values"}};
  for (const auto& [name, message] : refused) {
    const fs::path file = scratch() / (std::string(name) + ".dae");
    std::ofstream(file) << slurp(klimt::test::source_path(std::string("tests/fuzz/regressions/mesh/") + name)).substr(1);
    const CliRun r = klimt_cli("check " + robot_with(name, file.string(), kInertial).string(), "", 20);
    EXPECT_EQ(r.code, 1) << name << ": " << r.err;
    EXPECT_NE(r.err.find(file.filename().string() + message), std::string::npos) << name << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST(Reliability, CheckJudgesMassPropertiesAndCouplingsOverTheLimits) {
  // Diagonal moments that pass the reader, products that make the tensor indefinite.
  const fs::path indefinite = scratch() / "indefinite.urdf";
  std::ofstream(indefinite) << "<robot name=\"r\"><link name=\"a\"><inertial><mass value=\"1\"/>"
                               "<inertia ixx=\"0.01\" ixy=\"0.02\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link></robot>";
  const CliRun w = klimt_cli("check " + indefinite.string());
  EXPECT_EQ(w.code, 0) << w.err;
  EXPECT_NE(w.err.find("warning: " + indefinite.string() + ": link 'a': inertia is not positive definite"), std::string::npos) << w.err;
  const CliRun s = klimt_cli("check --strict " + indefinite.string());
  EXPECT_EQ(s.code, 1);
  EXPECT_NE(s.err.find("error: " + indefinite.string() + ": link 'a': inertia is not positive definite"), std::string::npos) << s.err;
  EXPECT_NE(s.err.find("(--strict)"), std::string::npos) << s.err;
  // A coupling that is fine at the initial value and not a number over part of the limits.
  const fs::path sqrt_robot = scratch() / "sqrt.yaml";
  std::string m1 = slurp(klimt::test::source_path("assets/paper/m1.yaml"));
  const std::string fn = "fn: \"-x\"";
  m1.replace(m1.find(fn), fn.size(), "fn: \"-x + 0*sqrt(x - 0.01)\"");
  std::ofstream(sqrt_robot) << m1;
  const CliRun c = klimt_cli("check " + sqrt_robot.string());
  EXPECT_EQ(c.code, 1) << c.err;
  EXPECT_NE(c.err.find("joint 'left': its coupling '-x + 0*sqrt(x - 0.01)' gives nan at right = 0"), std::string::npos) << c.err;
}

TEST(Reliability, CheckOfScenesAndSweepsWithoutSimulating) {
  const CliRun scene = klimt_cli("check scenes/demo.yaml");
  EXPECT_EQ(scene.code, 0) << scene.err;
  EXPECT_NE(scene.out.find("program entries"), std::string::npos) << scene.out;
  EXPECT_LT(scene.seconds, 30.0);
  const CliRun sweep = klimt_cli("check scenes/sweeps/box_and_gains.yaml");
  EXPECT_EQ(sweep.code, 0) << sweep.err;
  EXPECT_NE(sweep.out.find("6 variants"), std::string::npos) << sweep.out;
  EXPECT_NE(sweep.out.find("6 check"), std::string::npos) << sweep.out;
  // A scene whose object mesh is garbage fails the check (a run would fail when it builds the world).
  const fs::path garbage = scratch() / "garbage_object.stl";
  std::ofstream(garbage, std::ios::binary) << std::string(200, '\x07');
  std::string demo = slurp(klimt::test::source_path("scenes/demo.yaml"));
  const fs::path scene_file = scratch() / "garbage_object_scene.yaml";
  const std::string abs = klimt::test::source_path("scenes/");
  for (std::size_t p = 0; (p = demo.find("../assets", p)) != std::string::npos; p += abs.size() + 9) demo.replace(p, 9, abs + "../assets");
  demo.replace(demo.find("objects:\n") + 9, 0, "  - {name: junk, mesh: " + garbage.string() + ", mass: 0, pose: {xyz: [-1, -1, 0.1]}}\n");
  std::ofstream(scene_file) << demo;
  const CliRun bad = klimt_cli("check " + scene_file.string());
  EXPECT_EQ(bad.code, 1) << bad.err;
  EXPECT_NE(bad.err.find("object 'junk'"), std::string::npos) << bad.err;
}

// ---- Inputs beyond any real robot --------------------------------------------------------------

TEST(Reliability, HugeAndDeepInputsAreRefusedQuickly) {
  // A million links (about 80 MB of URDF): refused by its size before it is read.
  const fs::path million = scratch() / "million.urdf";
  {
    std::ofstream f(million);
    f << "<robot name=\"m\"><link name=\"l0\"/>\n";
    for (int i = 1; i <= 1000000; ++i)
      f << "<link name=\"l" << i << "\"/><joint name=\"j" << i << "\" type=\"fixed\"><parent link=\"l" << i - 1
        << "\"/><child link=\"l" << i << "\"/></joint>\n";
    f << "</robot>\n";
  }
  const CliRun m = klimt_cli("check " + million.string(), "", 30);
  EXPECT_EQ(m.code, 1) << m.err;
  EXPECT_NE(m.err.find("MiB is over the limit of 16 MiB"), std::string::npos) << m.err;
  EXPECT_LT(m.seconds, 10.0) << "million links";
  fs::remove(million);
  // 150,000 links under the size limit (a YAML chain): refused by compile, in seconds.
  const fs::path many = scratch() / "many.yaml";
  {
    std::ofstream f(many);
    f << "name: many\nbases: [{name: l0}]\nlinks:\n";
    for (int i = 0; i < 150000; ++i) f << "- {name: l" << i << ", joint: {type: fixed}, successors: [{name: l" << i + 1 << "}]}\n";
    f << "- {name: l150000, joint: {type: fixed}}\n";
  }
  const CliRun n = klimt_cli("check " + many.string(), "", 60);
  EXPECT_EQ(n.code, 1) << n.err;
  EXPECT_NE(n.err.find("150001 links are over the limit of 100000"), std::string::npos) << n.err;
  EXPECT_LT(n.seconds, 60.0);  // the YAML parse of 150,000 entries
  // A mesh of 50 million triangles (2.5 GB of binary STL, a sparse file here): refused by size.
  const fs::path stl = scratch() / "huge.stl";
  {
    std::ofstream f(stl, std::ios::binary);
    f << std::string(80, ' ');
    const std::uint32_t count = 50000000;
    f.write(reinterpret_cast<const char*>(&count), 4);
  }
  fs::resize_file(stl, 84 + 50ull * 50000000);
  const CliRun h = klimt_cli("check " + robot_with("huge_mesh", stl.string(), kInertial).string(), "", 30);
  EXPECT_EQ(h.code, 1) << h.err;
  EXPECT_NE(h.err.find("huge.stl: mesh file of 2384 MiB is over the limit of 256 MiB"), std::string::npos) << h.err;
  EXPECT_LT(h.seconds, 10.0) << "50 million triangles";
  fs::remove(stl);
  // XML nested 300,000 deep (TinyXML's recursion overflowed the stack).
  const fs::path deep = scratch() / "deep.urdf";
  {
    std::ofstream f(deep);
    f << "<robot name=\"d\">";
    for (int i = 0; i < 300000; ++i) f << "<a>";
    for (int i = 0; i < 300000; ++i) f << "</a>";
    f << "</robot>\n";
  }
  const CliRun d = klimt_cli("check " + deep.string(), "", 30);
  EXPECT_EQ(d.code, 1) << d.err;
  EXPECT_NE(d.err.find("deep.urdf:1: invalid URDF: elements nested more than 200 deep"), std::string::npos) << d.err;
  // An expression of 1 MB as a coupling: parsed and evaluated over the limits in bounded time.
  const fs::path big = scratch() / "big_expression.yaml";
  std::string m1 = slurp(klimt::test::source_path("assets/paper/m1.yaml"));
  std::string e = "-x";
  while (e.size() < (1u << 20)) e += " + 0*x";
  const std::string fn = "fn: \"-x\"";
  m1.replace(m1.find(fn), fn.size(), "fn: \"" + e + "\"");
  std::ofstream(big) << m1;
  const CliRun b = klimt_cli("check " + big.string(), "", 60);
  EXPECT_TRUE(b.code == 0 || b.code == 1) << b.err;
  EXPECT_LT(b.seconds, 60.0) << "1 MB expression";
  EXPECT_EQ(std::count(b.err.begin(), b.err.end(), '\n'), b.code == 0 ? 0 : 1) << b.err;
}

}  // namespace
