// settle/campaign: the MPI transport (mpi.hpp).
#include "campaign/mpi.hpp"

// The C API only (Open MPI would pull in its deprecated C++ bindings).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include "campaign/internal.hpp"
#include "solver/hybrid.hpp"

namespace settle::campaign {
namespace {

// Tags: a result (a packed row), and the coordinator's messages: a sample index, or stop. The
// coordinator sends work unasked to every rank that holds less than the window.
constexpr int kResult = 2, kWork = 3, kStop = 4;
// Samples a worker holds at once: the one it evaluates and the next, already sent, so that it
// never waits for the coordinator between two samples (one more held sample per rank is all the
// dynamic distribution gives up at the end).
constexpr int kWindow = 2;

void check(int rc, const char* call) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string(call) + " failed");
}

class Ranks final : public Remote {
 public:
  explicit Ranks(int size) : held_(static_cast<std::size_t>(size), 0), leaving_(static_cast<std::size_t>(size), false) {}
  bool serve(const std::function<std::optional<std::size_t>()>& take,
             const std::function<void(std::size_t, const Row&)>& put) override {
    reap();
    // The ranks that ran dry in an earlier call (an adaptive grid's earlier level) first.
    for (std::size_t r = 1; r < held_.size(); ++r)
      if (held_[r] == 0) top_up(static_cast<int>(r), take);
    for (;;) {
      int flag = 0;
      MPI_Status st;
      check(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st), "MPI_Iprobe");
      if (!flag) break;
      int count = 0;
      check(MPI_Get_count(&st, MPI_BYTE, &count), "MPI_Get_count");
      std::vector<char> buf(static_cast<std::size_t>(count));
      check(MPI_Recv(buf.data(), count, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
      const auto r = static_cast<std::size_t>(st.MPI_SOURCE);
      if (st.MPI_TAG != kResult) throw std::runtime_error("campaign: an unexpected MPI message (tag " + std::to_string(st.MPI_TAG) + ")");
      {
        std::size_t i = 0;
        const Row row = unpack(buf, &i);
        --held_[r];
        if (row.interrupted) leaving_[r] = true;  // a signal reached that rank: it gets no more
        put(i, row);                               // (an interrupted row is counted, not stored)
      }
      top_up(st.MPI_SOURCE, take);
    }
    return std::any_of(held_.begin(), held_.end(), [](int h) { return h > 0; });
  }
  // Every rank waits for work or stop once it holds nothing: stop them all (the end of the run),
  // and complete every send.
  void finish() {
    for (std::size_t r = 1; r < held_.size(); ++r) send(static_cast<int>(r), kStop, 0);
    for (auto& p : sends_) check(MPI_Wait(&p->request, MPI_STATUS_IGNORE), "MPI_Wait");
    sends_.clear();
  }

 private:
  // Rank 0's sends do not block (MPI_Isend): a worker may itself be in a blocking send of its
  // result, and a blocking send both ways is only safe while MPI buffers the messages.
  struct Pending {
    MPI_Request request;
    std::uint64_t value;
  };
  void send(int r, int tag, std::uint64_t value) {
    sends_.push_back(std::make_unique<Pending>());
    Pending& p = *sends_.back();
    p.value = value;
    if (tag == kWork) check(MPI_Isend(&p.value, 1, MPI_UINT64_T, r, kWork, MPI_COMM_WORLD, &p.request), "MPI_Isend");
    else check(MPI_Isend(nullptr, 0, MPI_BYTE, r, tag, MPI_COMM_WORLD, &p.request), "MPI_Isend");
  }
  // Drop the sends that completed.
  void reap() {
    std::vector<std::unique_ptr<Pending>> still;
    for (auto& p : sends_) {
      int done = 0;
      check(MPI_Test(&p->request, &done, MPI_STATUS_IGNORE), "MPI_Test");
      if (!done) still.push_back(std::move(p));
    }
    sends_ = std::move(still);
  }
  // Send rank r samples until it holds the window or take() has none.
  void top_up(int r, const std::function<std::optional<std::size_t>()>& take) {
    const auto k = static_cast<std::size_t>(r);
    while (!leaving_[k] && held_[k] < kWindow) {
      const auto next = take();
      if (!next) break;
      send(r, kWork, *next);
      ++held_[k];
    }
  }
  std::vector<int> held_;       // per rank: samples sent and not yet returned
  std::vector<bool> leaving_;   // per rank: interrupted
  std::vector<std::unique_ptr<Pending>> sends_;  // not yet complete
};

// A worker rank: evaluate each index as it comes (the next one is already queued) until stop,
// waiting between an adaptive grid's levels. A signal here makes every further sample return at
// once as interrupted, so the rank drains what it holds and waits for the stop.
std::string work_for_rank0(const Spec& spec) {
  const Design design(spec);
  bool interrupted = false;
  for (;;) {
    MPI_Status st;
    check(MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &st), "MPI_Probe");
    if (st.MPI_TAG == kStop) {
      check(MPI_Recv(nullptr, 0, MPI_BYTE, 0, kStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
      return interrupted ? "interrupted" : "worker";
    }
    std::uint64_t i = 0;
    check(MPI_Recv(&i, 1, MPI_UINT64_T, 0, kWork, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
    const Row row = evaluate(spec, design, static_cast<std::size_t>(i));
    interrupted = interrupted || row.interrupted;
    const std::vector<char> b = pack(static_cast<std::size_t>(i), row);
    check(MPI_Send(b.data(), static_cast<int>(b.size()), MPI_BYTE, 0, kResult, MPI_COMM_WORLD), "MPI_Send");
  }
}

}  // namespace

namespace {
// The number of processes the launcher says it started (0: none said): Open MPI's mpirun sets
// OMPI_COMM_WORLD_SIZE; PMI-1/2 launchers (MPICH's Hydra, srun --mpi=pmi2) set PMI_SIZE. A PMI
// size of 1 is any single srun task, not a campaign over ranks.
long launched_size() {
  if (const char* v = std::getenv("OMPI_COMM_WORLD_SIZE")) return std::max(1L, std::strtol(v, nullptr, 10));
  if (const char* v = std::getenv("PMI_SIZE"); v && std::strtol(v, nullptr, 10) > 1) return std::strtol(v, nullptr, 10);
  return 0;
}
}  // namespace

bool mpi_launched() { return launched_size() > 0; }

MpiSession::MpiSession() {
  int provided = 0;
  check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  if (provided < MPI_THREAD_FUNNELED) throw std::runtime_error("MPI does not allow threads beside its calls (MPI_THREAD_FUNNELED)");
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  // A launcher of another MPI (Hydra for this Open MPI build) starts N singletons of size 1,
  // each of which would run the whole campaign into the same file.
  if (const long n = launched_size(); n > 0 && n != size_) {
    MPI_Finalize();
    throw std::runtime_error("the launcher started " + std::to_string(n) + " processes, but MPI sees a world of " +
                             std::to_string(size_) + ": launch settle with the mpirun of the MPI it was built with (Open MPI)");
  }
}

MpiSession::~MpiSession() { MPI_Finalize(); }

void MpiSession::abort(int code) const {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

int MpiSession::agree(int code) const {
  int out = code;
  check(MPI_Allreduce(&code, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
  return out;
}

std::string run_mpi(const MpiSession& mpi, const Spec& spec, Results& results, const std::string& out,
                    const RunOptions& opt) {
  if (mpi.rank() != 0) return work_for_rank0(spec);
  if (mpi.size() == 1) return run(spec, results, out, opt);
  Ranks ranks(mpi.size());
  const std::string state = run_with(spec, results, out, opt, &ranks);
  ranks.finish();
  return state;
}

}  // namespace settle::campaign
