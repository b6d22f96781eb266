#include "progress.h"

#include <atomic>
#include <csignal>

#include <spdlog/spdlog.h>

namespace semfield::cli {
namespace {

std::atomic<int> g_signal{0};
extern "C" void OnSignal(int signal) { g_signal = signal; }
bool g_catching = false;
void (*g_previous_int)(int) = SIG_DFL;
void (*g_previous_term)(int) = SIG_DFL;

void CatchSignals() {
  if (g_catching) return;
  g_catching = true;
  g_previous_int = std::signal(SIGINT, OnSignal);
  g_previous_term = std::signal(SIGTERM, OnSignal);
}

}  // namespace

ProgressLog::ProgressLog(bool catch_signals) {
  g_signal = 0;
  if (catch_signals) CatchSignals();
}

ProgressLog::~ProgressLog() {
  if (!g_catching) return;
  std::signal(SIGINT, g_previous_int);
  std::signal(SIGTERM, g_previous_term);
  g_catching = false;
}

void ProgressLog::OnProgress(const ReconstructionProgress& p) {
  const StepStats& s = *p.last;
  spdlog::info(
      "step {:>5}/{}  loss {:.4f}  depth {:.4f}  eik {:.4f}  bse {:.4f}  s {:.1f}  rays {}  "
      "{:.0f} k samples/s  ETA {:.0f} s",
      p.step, p.total_steps, s.loss, s.depth, s.eikonal, s.bse, s.s, s.rays,
      p.samples_per_second / 1e3, p.eta_seconds);
}

bool ProgressLog::StopRequested() { return g_signal != 0; }

void ProgressLog::OnStage(RunStage stage, std::optional<double> done_seconds) {
  if (stage == RunStage::kReconstruct && !done_seconds) CatchSignals();
  const int number = static_cast<int>(stage) + 1;
  if (done_seconds)
    spdlog::info("stage {}/3 {}: done ({:.0f} s)", number, ToString(stage), *done_seconds);
  else
    spdlog::info("stage {}/3 {}", number, ToString(stage));
}

int ProgressLog::signal() const { return g_signal; }

}  // namespace semfield::cli
