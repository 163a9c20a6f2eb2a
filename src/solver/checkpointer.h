// The seam between a solver's run loop and where its checkpoints go
// (hrad solve --store; StoreCheckpointer writes them to a page store).
// The solver knows only this interface and byte streams
// (util/state_archive.h): no store, file or format.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>

#include "hrad/solver.h"
#include "hrad/status.h"
#include "util/state_archive.h"

namespace hrad {

// Where a solve stands between iterations, saved with the solver's state.
struct RunProgress {
  int32_t iterations = 0;   // completed
  uint8_t converged = 0;    // the stopping test passed
  uint8_t finished = 0;     // converged, or the iteration limit reached: nothing left to do
  double previous = 0.0;    // the last iteration's change, as power (shooting: the power it shot)
  // Its ratio to the change before (HUGE_VAL: not known yet): RemainingChange.
  double previous_ratio = HUGE_VAL;
  // Consecutive iterations whose change did not fall (RemainingChange):
  // kDivergingAfter of them end the solve as diverging.
  int32_t rising = 0;
  double total = 0.0;       // shooting: the power shot so far, the emission included
  double residual = 0.0;    // the last estimated remaining relative change
  // The solve's time up to now, over every process that ran it (recorded
  // in the checkpoint's header, not in the solver's state stream).
  double elapsed_s = 0.0;
};

// Both solvers (HrcSolver, ShootingSolver) offer the same checkpoint
// contract:
//   Status Run(stats, callbacks, Checkpointer*): runs iterations until
//     converged or the iteration limit from where the solver stands (after
//     LoadState: where the checkpoint left it), offering the state to the
//     checkpointer after each; its errors stop the solve (the last
//     checkpoint stays whole).
//   Status SaveState(ByteSink&), LoadState(ByteSource&): the whole state
//     between iterations (solver_state.cpp). LoadState REQUIRES a solver
//     just constructed with the scene and options of the one that saved it
//     (the checkpoint's identity says so); on error the solver must not be
//     used.
//   Archive(ar): every member that outlives an iteration, listed once for
//     StateWriter and StateReader (util/state_archive.h).
//   progress(), set_elapsed_s(): where the run stands; a resumed run's
//     time so far (the checkpoint's header records it).
class Checkpointer {
 public:
  virtual ~Checkpointer() = default;
  // Called after each iteration. Commits the state that `write` streams as
  // the checkpoint of progress.iterations, or skips this iteration (a
  // checkpoint policy may bound its time overhead); a finished run is
  // always committed. `write` may be called more than once (a store that
  // had to grow redoes the transaction). On error the previous checkpoint
  // stays whole and the solve stops with the error.
  virtual Status AfterIteration(const RunProgress& progress, uint64_t expected_bytes,
                                const std::function<Status(ByteSink&)>& write) = 0;
  virtual uint64_t store_bytes() const = 0;  // what the store occupies now
  // The store's figures so far, for progress reports.
  virtual void ReportIo(IterationReport& report) const = 0;
};

}  // namespace hrad
