// The run log: what a training run leaves in its run directory besides checkpoints —
// config.pbtxt and scenario.pbtxt as run, metrics.csv (one row per update), status.json
// (what a healthcheck or a test reads) and curves.png — and the progress line on the console.
// Every file is replaced atomically (common/atomic_file.h).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <string>

#include "idl/scenario.pb.h"
#include "idl/train_config.pb.h"
#include "learner/trainer.h"

namespace swarm {

// One update's row of metrics.csv and of the progress line.
struct MetricsRow {
  int64_t steps = 0, total_steps = 0, updates = 0;
  double mcr = 0;  // mean return of the last 100 episodes (NaN before any ended)
  UpdateStats stats;
  double samples_per_s = 0, policy_lag = 0, elapsed_s = 0;
  int64_t rejected = 0;
  std::map<std::string, int64_t> rejected_by;  // the same by reason
  size_t actors = 0, incarnations = 0;
};

// status.json's fields.
struct RunStatus {
  int64_t steps = 0, updates = 0, version = 0;
  double elapsed_s = 0;
  size_t live_actors = 0, incarnations = 0;
  int64_t sequence_gaps = 0;
  std::string checkpoint;  // the newest written (or resumed from); empty: none yet
  int64_t checkpoint_failures = 0;
  bool weights_finite = true;
  std::map<std::string, int64_t> rejected;  // by reason
};

class RunLog {
 public:
  // `dir` empty: no files, only the console. On resume the existing metrics.csv is kept and
  // appended to.
  RunLog(const std::string& dir, const TrainConfig& config, const Scenario& scenario, bool resume);
  bool files() const { return !dir_.empty(); }
  const std::string& dir() const { return dir_; }

  // Adds a row to metrics.csv.
  void AddRow(const MetricsRow& row);
  // Whether a progress line is due: a second since the last, or the run's last update.
  bool ProgressDue(const MetricsRow& row) const;
  // Logs the progress line.
  void Progress(const MetricsRow& row);
  // Replaces status.json, and appends the new rows to metrics.csv when `all` or
  // kMetricsEvery has passed since they were last appended.
  void Write(const RunStatus& status, bool all = false);
  // Whether kWriteEvery has passed since the last Write.
  bool WriteDue() const {
    return files() && std::chrono::steady_clock::now() - last_write_ >= kWriteEvery;
  }
  // curves.png from metrics.csv (gnuplot), the cf. the paper's Fig. 5.
  void DrawCurves() const;

  static constexpr std::chrono::milliseconds kWriteEvery{500};
  static constexpr std::chrono::seconds kMetricsEvery{5};
  static constexpr size_t kMaxPendingBytes = 4 << 20;

 private:
  void Save(const std::string& name, const std::string& bytes) const;
  void Report(const std::string& name, const std::string& error) const;
  void AppendMetrics();

  std::string dir_;
  std::string pending_;  // metrics.csv rows not appended yet
  std::chrono::steady_clock::time_point last_write_{}, last_metrics_{}, last_progress_{};
  mutable std::map<std::string, std::string> failing_;  // file -> why its last write failed
};

}  // namespace swarm
