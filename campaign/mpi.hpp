// settle/campaign: a campaign over MPI ranks (Open MPI; `mpirun -n N settle campaign ...`).
//
// Rank 0 coordinates: it hands out sample indices one at a time to whichever rank asks (dynamic
// distribution: a slow sample stalls only its own rank), stores the rows, writes the
// checkpoints and the file, and works on samples itself with its local threads. The other ranks
// evaluate the samples they are given and send each row back (its bytes: about 8 (2 d + 3 n +
// c + 16) plus the message). Every row is a function of (campaign, i), so the table is the one
// a single process gives.
#pragma once

#include <string>

#include "campaign/run.hpp"

namespace settle::campaign {

// Whether this process was started by an MPI launcher (mpirun sets OMPI_COMM_WORLD_SIZE).
bool mpi_launched();

// MPI for the life of the object: MPI_Init_thread (main-thread calls only) and MPI_Finalize.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  // The largest of every rank's `code` (all ranks call it): 0 when every rank is ready.
  int agree(int code) const;
  // End every rank at once (an error on one would leave the others waiting for it).
  [[noreturn]] void abort(int code) const;
  int size() const { return size_; }

 private:
  int rank_ = 0, size_ = 1;
};

// On rank 0: run() with the other ranks as workers; returns its state. On the other ranks:
// evaluate what rank 0 hands out until it says stop; returns "worker" (or "interrupted" when a
// signal stopped this rank).
std::string run_mpi(const MpiSession& mpi, const Spec& spec, Results& results, const std::string& out,
                    const RunOptions& opt);

}  // namespace settle::campaign
