#pragma once
// Whether a reconstruction is running away from its coarse depth. When the BSE term enters
// (train.bse_start_step) the depth loss steps up, as the surface leaves the coarse depth's
// noise for the detail the BSE images show (the demo's: 0.0056 before, 0.022 a hundred steps
// on), then stays or falls. A BSE term that pulls the surface off the coarse depth shows as
// the depth loss rising on from there while the BSE loss falls (a single-axis series of thin
// tubes: 0.014 at step 1000, 0.038 at 1550, 0.178 at 2500, the mesh a 2–3 µm envelope around
// the truth). The trainer logs it when it is seen and the run's record keeps it, so that such
// a run does not end silently with a bad mesh.
#include <deque>
#include <optional>
#include <string>

namespace semfield {

struct LossHistoryTable;

struct DepthLossDrift {
  static constexpr double kDivergingRatio = 2;  // the depth loss at twice its settled value

  int before_step = 0;     // the last step before the BSE term entered
  double before = 0;       // median depth loss over the window ending there
  int settled_step = 0;    // the last step of the BSE term's second window
  double settled = 0;      // median depth loss over it: the reference
  int step = 0;            // the last step measured
  double now = 0;          // median depth loss over the last window
  double bse_entered = 0;  // median BSE loss over the first window with it
  double bse_now = 0;      // over the last window

  bool Diverging() const { return now > kDivergingRatio * settled; }
  std::string Describe() const;  // "the depth loss went from … at step … to …", in words
};

// Fed every step's depth and BSE losses in order (and, for a resumed run, the earlier steps
// from loss_history.csv), it measures the drift over windows of `window` steps.
class DepthLossWatch {
 public:
  explicit DepthLossWatch(int bse_start_step, int window = 100);

  void Add(int step, double depth, double bse);
  void AddHistory(const LossHistoryTable& history);  // its rows in step order

  // None until a whole window before the BSE term and three with it are seen.
  std::optional<DepthLossDrift> Drift() const;

 private:
  struct Losses {
    int step;
    double depth, bse;
  };
  int bse_start_step_, window_;
  std::deque<Losses> before_;   // the last window before the BSE term
  std::deque<Losses> first_;    // the first window with it
  std::deque<Losses> settled_;  // the second
  std::deque<Losses> last_;     // the last window
  int steps_with_bse_ = 0;
};

}  // namespace semfield
