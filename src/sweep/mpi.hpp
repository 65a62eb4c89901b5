// The sweep over MPI ranks (Open MPI, optional at build time: KLIMT_HAVE_MPI): rank 0 hands out
// one variant at a time to each free slot of a rank and gathers the records; every rank runs
// its variants as worker processes of its own, like `-j` on one machine.
#pragma once

#include <memory>
#include <string>

#include "sweep/workers.hpp"

namespace klimt::sweep::detail {

struct Mpi {
  int rank = 0, size = 1;
  bool started = false;
};

/// MPI_Init when the process runs under mpirun with several ranks (and klimt has MPI); else
/// rank 0 of 1.
Mpi mpi_start();
/// MPI_Finalize when mpi_start began MPI.
void mpi_end(Mpi& mpi);
/// Rank 0's view of the other ranks, `jobs` slots each.
std::unique_ptr<Remote> mpi_remote(const Mpi& mpi, int jobs);
/// The loop of a rank other than 0: runs the variants it is sent, sends back their records.
void mpi_worker(const Mpi& mpi, const Sweep& sweep, const SweepOptions& options, const std::string& variants_dir, int jobs);

}  // namespace klimt::sweep::detail
