#pragma once
// The study runner over MPI ranks (docs/scale.md): rank 0 hands out flight indices one at a time as ranks ask for
// work (dynamic distribution: a slow flight does not idle the others), flies on its own threads too, gathers the
// records and writes the study; every other rank flies what it is given and returns the record. Every rank builds
// the same plan from the same command line, so a flight is the same on every rank and the files equal those of a
// single process byte for byte. Built only when CMake finds MPI (HELITRACK_WITH_MPI).
#include <functional>
#include <string>
#include <vector>

#include "helitrack/study/robustness.hpp"
#include "helitrack/study/runner.hpp"

namespace helitrack::study::mpi {

/// MPI_Init_thread (funneled: only the calling thread talks to MPI) on construction, MPI_Finalize on destruction.
class Session {
 public:
  Session(int* argc, char*** argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0;
  int size_ = 1;
};

/// Rank 0's executor: flies `todo` over every rank (and `options.jobs` threads of its own), calling on_done for each
/// record as it arrives. Time series (options.after_flight) are written by the rank that flew the flight: with
/// --timeseries the output folder must be on a file system every rank sees.
FlightExecutor CoordinatorExecutor();

/// The loop of ranks other than 0: ask for an index, fly it, return its record, until rank 0 says stop.
/// `after_flight` as in RunnerOptions (may be empty).
void ServeFlights(const FlightFactory& make, const std::function<void(const FlightOutcome&)>& after_flight);

/// Rank 0 tells the other ranks that there is no study (e.g. bad input) so that they return.
void ReleaseWorkers();

// Studies of many batches whose flights depend on a context known only to rank 0 when the batch starts (the
// tuner: each candidate's flights). Each batch: rank 0 sends the context text to every worker, which builds its
// factory from it (`factory_of`, the same function of the text on every rank), then the batch is flown as by
// CoordinatorExecutor; at its end the workers wait for the next batch. ReleaseContextWorkers ends them.

/// Rank 0: flies one batch over every rank and `options.jobs` threads of its own.
void CoordinateContextBatch(const std::string& context, const FlightFactory& make, const std::vector<std::size_t>& todo,
                            const RunnerOptions& options, const std::function<void(FlightOutcome&&)>& on_done);
/// Ranks other than 0: serve batches until ReleaseContextWorkers. A context `factory_of` refuses is reported to
/// rank 0 as the batch's error.
void ServeContextBatches(const std::function<FlightFactory(const std::string& context)>& factory_of);
/// Rank 0, between batches (or before the first): the workers return from ServeContextBatches.
void ReleaseContextWorkers();

}  // namespace helitrack::study::mpi
