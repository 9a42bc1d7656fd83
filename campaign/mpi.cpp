// settle/campaign: the MPI transport (mpi.hpp).
#include "campaign/mpi.hpp"

// The C API only (Open MPI would pull in its deprecated C++ bindings).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <cstdint>
#include <cstdlib>
#include <stdexcept>

#include "campaign/internal.hpp"
#include "solver/hybrid.hpp"

namespace settle::campaign {
namespace {

// Tags: a worker's first request (no payload), a result (a packed row, which is also the next
// request), the coordinator's answer: a sample index, or stop.
constexpr int kRequest = 1, kResult = 2, kWork = 3, kStop = 4;

void check(int rc, const char* call) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string(call) + " failed");
}

class Ranks final : public Remote {
 public:
  explicit Ranks(int workers) : active_(workers) {}
  bool serve(const std::function<std::optional<std::size_t>()>& take,
             const std::function<void(std::size_t, const Row&)>& put) override {
    while (active_ > 0) {
      int flag = 0;
      MPI_Status st;
      check(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st), "MPI_Iprobe");
      if (!flag) break;
      int count = 0;
      check(MPI_Get_count(&st, MPI_BYTE, &count), "MPI_Get_count");
      std::vector<char> buf(static_cast<std::size_t>(count));
      check(MPI_Recv(buf.data(), count, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
      if (st.MPI_TAG == kResult) {
        std::size_t i = 0;
        const Row row = unpack(buf, &i);
        if (row.interrupted) {  // a signal reached that rank: it has left
          --active_;
          continue;
        }
        put(i, row);
      }
      if (const auto next = take()) {
        const std::uint64_t v = *next;
        check(MPI_Send(&v, 1, MPI_UINT64_T, st.MPI_SOURCE, kWork, MPI_COMM_WORLD), "MPI_Send");
      } else {
        check(MPI_Send(nullptr, 0, MPI_BYTE, st.MPI_SOURCE, kStop, MPI_COMM_WORLD), "MPI_Send");
        --active_;
      }
    }
    return active_ > 0;
  }

 private:
  int active_;
};

std::string work_for_rank0(const Spec& spec) {
  const Design design(spec);
  check(MPI_Send(nullptr, 0, MPI_BYTE, 0, kRequest, MPI_COMM_WORLD), "MPI_Send");
  for (;;) {
    MPI_Status st;
    check(MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &st), "MPI_Probe");
    if (st.MPI_TAG == kStop) {
      check(MPI_Recv(nullptr, 0, MPI_BYTE, 0, kStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
      return "worker";
    }
    std::uint64_t i = 0;
    check(MPI_Recv(&i, 1, MPI_UINT64_T, 0, kWork, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
    const Row row = evaluate(spec, design, static_cast<std::size_t>(i));
    const std::vector<char> b = pack(static_cast<std::size_t>(i), row);
    check(MPI_Send(b.data(), static_cast<int>(b.size()), MPI_BYTE, 0, kResult, MPI_COMM_WORLD), "MPI_Send");
    if (row.interrupted) return "interrupted";
  }
}

}  // namespace

bool mpi_launched() { return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr; }

MpiSession::MpiSession() {
  int provided = 0;
  check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  if (provided < MPI_THREAD_FUNNELED) throw std::runtime_error("MPI does not allow threads beside its calls (MPI_THREAD_FUNNELED)");
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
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
  Ranks ranks(mpi.size() - 1);
  return coordinate(spec, results, out, opt, &ranks);
}

}  // namespace settle::campaign
