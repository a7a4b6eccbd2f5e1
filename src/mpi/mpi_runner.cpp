#include "helitrack/study/mpi_runner.hpp"

#include <mpi.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace helitrack::study::mpi {
namespace {

// Message tags. A worker sends kTagResult (a record as JSON text, or empty for its first request) or kTagError
// (the message of an exception); rank 0 answers kTagWork (one index) or kTagStop.
constexpr int kTagResult = 1;
constexpr int kTagError = 2;
constexpr int kTagWork = 3;
constexpr int kTagStop = 4;
// Studies of many batches (the tuner): rank 0 sends kTagContext (the batch's context text) to every worker before a
// batch and answers kTagPause instead of kTagStop at its end; the workers then wait for the next context or a stop.
constexpr int kTagContext = 5;
constexpr int kTagPause = 6;

void SendText(const std::string& text, int destination, int tag) {
  MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, destination, tag, MPI_COMM_WORLD);
}

std::string ReceiveText(const MPI_Status& probed) {
  int count = 0;
  MPI_Get_count(&probed, MPI_CHAR, &count);
  std::string text(static_cast<std::size_t>(count), '\0');
  MPI_Recv(text.data(), count, MPI_CHAR, probed.MPI_SOURCE, probed.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return text;
}

void SendIndex(std::size_t index, int destination) {
  const unsigned long long value = index;
  MPI_Send(&value, 1, MPI_UNSIGNED_LONG_LONG, destination, kTagWork, MPI_COMM_WORLD);
}

void SendStop(int destination) { MPI_Send(nullptr, 0, MPI_CHAR, destination, kTagStop, MPI_COMM_WORLD); }

}  // namespace

Session::Session(int* argc, char*** argv) {
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Session::~Session() { MPI_Finalize(); }

void ReleaseWorkers() {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  for (int r = 1; r < size; ++r) {  // each worker's first request, answered with stop
    MPI_Status status;
    MPI_Probe(r, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
    (void)ReceiveText(status);
    SendStop(r);
  }
}

namespace {

// Flies `todo` over every rank and rank 0's own threads; each worker's last request of the batch is answered with
// `end_tag` (kTagStop: the worker returns; kTagPause: it waits for the next batch).
void CoordinateBatch(const FlightFactory& make, const std::vector<std::size_t>& todo, const RunnerOptions& options,
                     const std::function<void(FlightOutcome&&)>& on_done, int end_tag) {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  std::mutex lock;  // the queue, on_done, progress and the first error
  std::deque<std::size_t> queue(todo.begin(), todo.end());
  std::exception_ptr error;
  std::string remote_error;
  std::size_t done = 0;
  const auto start = std::chrono::steady_clock::now();
  const auto deliver = [&](FlightOutcome&& outcome) {  // under lock
    on_done(std::move(outcome));
    ++done;
    if (options.progress) {
      options.progress(Progress{done, todo.size(),
                                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()});
    }
  };
  const auto take = [&](std::size_t* index) {  // under lock
    if (error || !remote_error.empty() || queue.empty()) return false;
    *index = queue.front();
    queue.pop_front();
    return true;
  };
  // Rank 0's own threads fly from the same queue (they make no MPI call: the session is funneled).
  const int local = options.jobs > 0 ? options.jobs : 1;
  std::vector<std::thread> pool;
  for (int t = 0; t < local; ++t) {
    pool.emplace_back([&] {
      for (;;) {
        std::size_t index = 0;
        {
          const std::lock_guard<std::mutex> guard(lock);
          if (!take(&index)) return;
        }
        try {
          FlightOutcome outcome = FlyFlight(make(index), index, static_cast<bool>(options.after_flight));
          if (options.after_flight) options.after_flight(outcome);
          outcome.result.reset();
          outcome.summary = nullptr;
          const std::lock_guard<std::mutex> guard(lock);
          if (!error) deliver(std::move(outcome));
        } catch (...) {
          const std::lock_guard<std::mutex> guard(lock);
          if (!error) error = std::current_exception();
          return;
        }
      }
    });
  }
  // The main thread serves the other ranks. It polls (MPI_Iprobe, then a short sleep) instead of blocking in
  // MPI_Recv, which in Open MPI spins a core that rank 0's own flights need.
  int active = size - 1;
  std::vector<bool> busy(static_cast<std::size_t>(size), false);
  while (active > 0) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (!flag) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    const int worker = status.MPI_SOURCE;
    const std::string text = ReceiveText(status);
    std::size_t index = 0;
    bool more = false;
    {
      const std::lock_guard<std::mutex> guard(lock);
      if (status.MPI_TAG == kTagError) {
        if (remote_error.empty()) remote_error = "rank " + std::to_string(worker) + ": " + text;
      } else if (!text.empty() && !error) {
        try {  // a record that does not parse, or on_done failing (a full disk): stop handing out work
          FlightOutcome outcome;
          outcome.record = FlightRecordFromJson(nlohmann::json::parse(text));
          deliver(std::move(outcome));
        } catch (...) {
          error = std::current_exception();
        }
      }
      more = take(&index);
    }
    if (more) {
      SendIndex(index, worker);
    } else {
      MPI_Send(nullptr, 0, MPI_CHAR, worker, end_tag, MPI_COMM_WORLD);
      --active;
    }
  }
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  if (!remote_error.empty()) throw std::runtime_error(remote_error);
}

// A worker's side of one batch: requests, flies and returns records until rank 0 answers stop or pause (returned).
int ServeBatch(const FlightFactory& make, const std::function<void(const FlightOutcome&)>& after_flight) {
  std::string reply;  // empty: the first request
  int tag = kTagResult;
  for (;;) {
    SendText(reply, 0, tag);
    MPI_Status status;
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
    if (status.MPI_TAG == kTagStop || status.MPI_TAG == kTagPause) {
      (void)ReceiveText(status);
      return status.MPI_TAG;
    }
    unsigned long long index = 0;
    MPI_Recv(&index, 1, MPI_UNSIGNED_LONG_LONG, 0, kTagWork, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    try {
      const FlightOutcome outcome = FlyFlight(make(index), index, static_cast<bool>(after_flight));
      if (after_flight) after_flight(outcome);
      reply = FlightRecordToJson(outcome.record).dump();
      tag = kTagResult;
    } catch (const std::exception& e) {
      reply = e.what();
      tag = kTagError;
    }
  }
}

}  // namespace

FlightExecutor CoordinatorExecutor() {
  return [](const FlightFactory& make, const std::vector<std::size_t>& todo, const RunnerOptions& options,
            const std::function<void(FlightOutcome&&)>& on_done) {
    CoordinateBatch(make, todo, options, on_done, kTagStop);
  };
}

void CoordinateContextBatch(const std::string& context, const FlightFactory& make, const std::vector<std::size_t>& todo,
                            const RunnerOptions& options, const std::function<void(FlightOutcome&&)>& on_done) {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  for (int r = 1; r < size; ++r) SendText(context, r, kTagContext);
  CoordinateBatch(make, todo, options, on_done, kTagPause);
}

void ServeContextBatches(const std::function<FlightFactory(const std::string& context)>& factory_of) {
  for (;;) {
    MPI_Status status;
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
    const std::string text = ReceiveText(status);
    if (status.MPI_TAG != kTagContext) return;  // kTagStop: no more batches
    FlightFactory make;
    std::string refused;
    try {
      make = factory_of(text);
    } catch (const std::exception& e) {
      refused = e.what();
    }
    if (!refused.empty()) {  // answer the batch's first request with the error, then wait for the pause
      SendText(refused, 0, kTagError);
      MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
      (void)ReceiveText(status);
      if (status.MPI_TAG == kTagStop) return;
      continue;
    }
    if (ServeBatch(make, nullptr) == kTagStop) return;
  }
}

void ReleaseContextWorkers() {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  for (int r = 1; r < size; ++r) SendStop(r);  // each worker waits for a context or a stop
}

void ServeFlights(const FlightFactory& make, const std::function<void(const FlightOutcome&)>& after_flight) {
  (void)ServeBatch(make, after_flight);
}

}  // namespace helitrack::study::mpi
