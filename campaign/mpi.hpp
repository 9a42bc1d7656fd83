// settle/campaign: a campaign over MPI ranks (Open MPI; `mpirun -n N settle campaign ...`).
//
// Rank 0 coordinates: it hands out sample indices, keeping two with each rank (the one it
// evaluates and the next, so a rank never waits for rank 0 between samples; dynamic
// distribution: a slow sample stalls only its own rank), stores the rows, writes the checkpoints
// and the file, and works on samples itself with its local threads. The other ranks evaluate
// the samples they are given, send each row back (8 (2 d + 3 n + c + 28) bytes plus the message,
// for 11 measures of which 3 per joint), and wait between an adaptive grid's levels until rank 0
// stops them. Every row is a function of (campaign, i), so the table is the one a single
// process gives.
#pragma once

#include <string>

#include "campaign/run.hpp"

namespace settle::campaign {

// Whether this process was started by an MPI launcher (Open MPI's mpirun, a PMIx or a PMI one).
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
