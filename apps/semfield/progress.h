#pragma once
// What `semfield reconstruct` and `semfield run` print while they work, and how Ctrl-C or
// SIGTERM asks them to stop at the next checkpoint.
#include "semfield/workflow/run.h"

namespace semfield::cli {

// Progress lines (step, losses, ETA) and each stage of a run; asks to stop on SIGINT or
// SIGTERM, which it catches while the reconstruction trains (from its construction when
// `catch_signals`, else from the reconstruct stage of a run) until its destruction: before
// that, and in the stages that cannot stop at a checkpoint, a signal ends the process.
class ProgressLog : public RunObserver {
 public:
  explicit ProgressLog(bool catch_signals);
  ~ProgressLog() override;
  ProgressLog(const ProgressLog&) = delete;
  ProgressLog& operator=(const ProgressLog&) = delete;

  void OnProgress(const ReconstructionProgress& p) override;
  bool StopRequested() override;
  void OnStage(RunStage stage, std::optional<double> done_seconds) override;

  int signal() const;  // the signal that stopped the run, or 0
};

}  // namespace semfield::cli
