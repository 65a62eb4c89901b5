// Variants over MPI ranks: dynamic distribution from rank 0 (a variant to each free slot as
// the records come back), so that slow variants do not hold up a fixed share of the others.
// Messages: JOB (an index), RESULT (a record as JSON text), STOP, DONE (a rank has ended).
#include "sweep/mpi.hpp"

#include <cstdlib>
#include <ctime>

#ifdef KLIMT_HAVE_MPI
#include <mpi.h>
#endif

#include "klimt/error.hpp"

namespace klimt::sweep {

bool under_mpi() {
#ifdef KLIMT_HAVE_MPI
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"})
    if (const char* v = std::getenv(var); v && std::atoi(v) > 1) return true;
#endif
  return false;
}

namespace detail {

#ifdef KLIMT_HAVE_MPI

namespace {

enum Tag { kJob = 1, kResult = 2, kStop = 3, kDone = 4 };

void nap() {
  timespec t{0, 3000000L};
  nanosleep(&t, nullptr);
}

void send_json(const nlohmann::json& j, int to, int tag) {
  const std::string s = j.dump();
  MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, to, tag, MPI_COMM_WORLD);
}

nlohmann::json recv_json(const MPI_Status& probe) {
  int n = 0;
  MPI_Get_count(&probe, MPI_CHAR, &n);
  std::string s(static_cast<size_t>(n), '\0');
  MPI_Recv(s.data(), n, MPI_CHAR, probe.MPI_SOURCE, probe.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return nlohmann::json::parse(s);
}

class MpiRemote : public Remote {
 public:
  MpiRemote(const Mpi& mpi, int jobs) : size_(mpi.size), jobs_(jobs), inflight_(static_cast<size_t>(mpi.size), 0) {}

  int free() const override {
    if (stopped_) return 0;
    int n = 0;
    for (int r = 1; r < size_; ++r) n += jobs_ - inflight_[static_cast<size_t>(r)];
    return n;
  }
  int running() const override {
    int n = 0;
    for (int r = 1; r < size_; ++r) n += inflight_[static_cast<size_t>(r)];
    return n;
  }
  void start(int index) override {
    int best = 1;
    for (int r = 2; r < size_; ++r)
      if (inflight_[static_cast<size_t>(r)] < inflight_[static_cast<size_t>(best)]) best = r;
    MPI_Send(&index, 1, MPI_INT, best, kJob, MPI_COMM_WORLD);
    ++inflight_[static_cast<size_t>(best)];
  }
  std::vector<nlohmann::json> poll() override {
    std::vector<nlohmann::json> out;
    while (true) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      if (!flag) return out;
      if (st.MPI_TAG == kDone) {
        int dummy = 0;
        MPI_Recv(&dummy, 1, MPI_INT, st.MPI_SOURCE, kDone, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        ++done_;
        inflight_[static_cast<size_t>(st.MPI_SOURCE)] = 0;
        continue;
      }
      nlohmann::json rec = recv_json(st);
      --inflight_[static_cast<size_t>(st.MPI_SOURCE)];
      rec["worker"] = "rank " + std::to_string(st.MPI_SOURCE);
      out.push_back(std::move(rec));
    }
  }
  std::vector<nlohmann::json> stop() override {
    std::vector<nlohmann::json> out;
    if (stopped_) return out;
    stopped_ = true;
    int zero = 0;
    for (int r = 1; r < size_; ++r) MPI_Send(&zero, 1, MPI_INT, r, kStop, MPI_COMM_WORLD);
    while (done_ < size_ - 1) {
      std::vector<nlohmann::json> recs = poll();
      if (recs.empty()) nap();
      for (nlohmann::json& r : recs) out.push_back(std::move(r));
    }
    return out;
  }

 private:
  int size_, jobs_;
  std::vector<int> inflight_;
  int done_ = 0;
  bool stopped_ = false;
};

}  // namespace

Mpi mpi_start() {
  Mpi m;
  if (!under_mpi()) return m;
  int ready = 0;
  MPI_Initialized(&ready);
  if (!ready) {
    MPI_Init(nullptr, nullptr);
    m.started = true;
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &m.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &m.size);
  return m;
}

void mpi_end(Mpi& m) {
  if (!m.started) return;
  MPI_Finalize();
  m.started = false;
}

std::unique_ptr<Remote> mpi_remote(const Mpi& mpi, int jobs) {
  if (mpi.size < 2) return nullptr;
  return std::make_unique<MpiRemote>(mpi, jobs);
}

void mpi_worker(const Mpi& mpi, const Sweep& sweep, const SweepOptions& options, const std::string& variants_dir, int jobs) {
  (void)mpi;
  // The runs on this rank share its machine with the other ranks' runs there: one core each.
  LocalRunner local(sweep, options, variants_dir, jobs, cores());
  auto send_all = [](const std::vector<nlohmann::json>& recs) {
    for (const nlohmann::json& r : recs) send_json(r, 0, kResult);
  };
  while (true) {
    bool idle = true;
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (flag) {
      idle = false;
      int value = 0;
      MPI_Recv(&value, 1, MPI_INT, 0, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (st.MPI_TAG == kStop) {
        send_all(local.stop());
        int zero = 0;
        MPI_Send(&zero, 1, MPI_INT, 0, kDone, MPI_COMM_WORLD);
        return;
      }
      if (value >= 0 && value < static_cast<int>(sweep.variants.size())) local.start(sweep.variants[static_cast<size_t>(value)]);
    }
    if (g_stop) {
      // This rank was signalled: its runs end; rank 0 hears of them as interrupted.
      send_all(local.stop());
      g_stop = 0;
    }
    std::vector<nlohmann::json> recs = local.poll();
    if (!recs.empty()) idle = false;
    send_all(recs);
    if (idle) nap();
  }
}

#else  // without MPI: one process, rank 0 of 1.

Mpi mpi_start() { return {}; }
void mpi_end(Mpi&) {}
std::unique_ptr<Remote> mpi_remote(const Mpi&, int) { return nullptr; }
void mpi_worker(const Mpi&, const Sweep&, const SweepOptions&, const std::string&, int) {}

#endif

}  // namespace detail
}  // namespace klimt::sweep
