#include "learner/run_log.h"

#include <google/protobuf/text_format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/atomic_file.h"

namespace swarm {
namespace {

constexpr const char* kCsvHeader =
    "step,mcr,value_loss,policy_loss,entropy,kl,clip_fraction,explained_variance,"
    "samples_per_s,policy_lag,rejected,updates,actors,incarnations,alpha,rollback_fraction\n";

std::string Text(const google::protobuf::Message& m) {
  std::string text;
  google::protobuf::TextFormat::PrintToString(m, &text);
  return text;
}

std::string StatusJson(const RunStatus& s) {
  std::ostringstream o;
  o << "{\"steps\": " << s.steps << ", \"updates\": " << s.updates << ", \"version\": " << s.version
    << ", \"elapsed_s\": " << s.elapsed_s << ", \"live_actors\": " << s.live_actors
    << ", \"incarnations\": " << s.incarnations << ", \"sequence_gaps\": " << s.sequence_gaps
    << ", \"checkpoint\": \"" << std::filesystem::path(s.checkpoint).filename().string()
    << "\", \"checkpoint_failures\": " << s.checkpoint_failures
    << ", \"weights_finite\": " << (s.weights_finite ? "true" : "false") << ", \"rejected\": {";
  const char* sep = "";
  for (const auto& [why, n] : s.rejected) {
    o << sep << "\"" << why << "\": " << n;
    sep = ", ";
  }
  o << "}}\n";
  return o.str();
}

// Where the last whole row of `csv` (`size` bytes) ends: found in its last 64 KiB, since a
// long run's file is tens of MB and a row is a few hundred bytes. "" or what went wrong.
std::string WholeRowsEnd(const std::string& csv, uintmax_t size, uintmax_t* end) {
  constexpr uintmax_t kTail = 64 << 10;
  const uintmax_t from = size > kTail ? size - kTail : 0;
  std::ifstream in(csv, std::ios::binary);
  std::string tail(size - from, '\0');
  if (!in.seekg(static_cast<std::streamoff>(from)) ||
      !in.read(tail.data(), static_cast<std::streamsize>(tail.size())))
    return csv + ": cannot read its last rows";
  const size_t newline = tail.rfind('\n');
  if (newline == std::string::npos) return csv + ": no whole row in its last 64 KiB";
  *end = from + newline + 1;
  return "";
}

}  // namespace

RunLog::RunLog(const std::string& dir, const TrainConfig& config, const Scenario& scenario,
               bool resume)
    : dir_(dir) {
  if (!files()) return;
  std::filesystem::create_directories(dir_);
  Save("config.pbtxt", Text(config));
  Save("scenario.pbtxt", Text(scenario));
  const std::string csv = dir_ + "/metrics.csv";
  std::error_code ec;
  const uintmax_t size = std::filesystem::file_size(csv, ec);
  if (resume && !ec && size > 0) {
    // A crash can leave half a row at the end: the resumed run appends after the last whole one.
    uintmax_t end = size;
    if (const std::string error = WholeRowsEnd(csv, size, &end); !error.empty()) {
      spdlog::error("{}; metrics.csv starts again", error);
      Save("metrics.csv", kCsvHeader);
    } else if (end != size) {
      std::filesystem::resize_file(csv, end, ec);
      if (ec) spdlog::error("{}: cannot drop a partial last row: {}", csv, ec.message());
    }
  } else {
    Save("metrics.csv", kCsvHeader);
  }
}

void RunLog::Save(const std::string& name, const std::string& bytes) const {
  Report(name, WriteFileAtomically(dir_ + "/" + name, bytes));
}

// A file that cannot be written (a full disk) is an error once, not at every heartbeat, and
// news again when it can be.
void RunLog::Report(const std::string& name, const std::string& error) const {
  std::string& last = failing_[name];
  if (!error.empty() && error != last) spdlog::error("{}", error);
  if (error.empty() && !last.empty()) spdlog::info("{}/{} is written again", dir_, name);
  last = error;
}

// metrics.csv grows by appending: a long run's is tens of megabytes, neither held in memory
// nor rewritten. What could not be written yet stays pending (at most kMaxPendingBytes).
void RunLog::AppendMetrics() {
  size_t written = 0;
  std::string error = AppendToFile(dir_ + "/metrics.csv", pending_, &written);
  pending_.erase(0, written);
  if (pending_.size() > kMaxPendingBytes) {
    error += fmt::format("; {} bytes of rows dropped", pending_.size());
    pending_.clear();
  }
  Report("metrics.csv", error);
}

void RunLog::AddRow(const MetricsRow& r) {
  if (!files()) return;
  const UpdateStats& u = r.stats;
  std::ostringstream o;
  o << r.steps << "," << r.mcr << "," << u.value_loss << "," << u.policy_loss << "," << u.entropy
    << "," << u.approx_kl << "," << u.clip_fraction << "," << u.explained_variance << ","
    << r.samples_per_s << "," << r.policy_lag << "," << r.rejected << "," << r.updates << ","
    << r.actors << "," << r.incarnations << "," << u.alpha << "," << u.rollback_fraction << "\n";
  pending_ += o.str();
}

bool RunLog::ProgressDue(const MetricsRow& r) const {
  return std::chrono::steady_clock::now() - last_progress_ >= std::chrono::seconds(1) ||
         r.steps >= r.total_steps;
}

void RunLog::Progress(const MetricsRow& r) {
  const UpdateStats& u = r.stats;
  last_progress_ = std::chrono::steady_clock::now();
  const double eta = std::max<int64_t>(0, r.total_steps - r.steps) /
                     std::max(1.0, r.steps / std::max(r.elapsed_s, 1e-9));
  std::string reasons;
  for (const auto& [why, n] : r.rejected_by)
    reasons += fmt::format("{}{} {}", reasons.empty() ? " (" : ", ", why, n);
  if (!reasons.empty()) reasons += ")";
  spdlog::info(
      "update {}  steps {}/{}  {:.0f} samples/s  MCR {:.1f}  VL {:.3f}  PL {:.4f}  H {:.2f}  "
      "KL {:.4f}  clip {:.2f}  EV {:.2f}  lag {:.1f}  actors {}  rejected {}{}  ETA {:.0f}s",
      r.updates, r.steps, r.total_steps, r.samples_per_s, r.mcr, u.value_loss, u.policy_loss,
      u.entropy, u.approx_kl, u.clip_fraction, u.explained_variance, r.policy_lag, r.actors,
      r.rejected, reasons, eta);
}

void RunLog::Write(const RunStatus& status, bool all) {
  if (!files()) return;
  last_write_ = std::chrono::steady_clock::now();
  if (all || last_write_ - last_metrics_ >= kMetricsEvery) {
    AppendMetrics();
    last_metrics_ = last_write_;
  }
  Save("status.json", StatusJson(status));
}

void RunLog::DrawCurves() const {
  if (!files()) return;
  const std::string csv = dir_ + "/metrics.csv", png = dir_ + "/curves.png";
  std::ostringstream s;
  s << "set terminal pngcairo size 1400,900 font ',11' noenhanced\nset output '" << png << "'\n"
    << "set datafile separator ','\nset key off\nset grid\nset xlabel 'agent-steps (millions)'\n"
    << "set multiplot layout 2,2 title 'training curves (cf. the paper, Fig. 5)'\n";
  const char* panels[4][2] = {{"2", "mean cumulative reward (MCR)"},
                              {"3", "value loss"},
                              {"4", "policy loss"},
                              {"5", "entropy"}};
  for (auto& p : panels)
    s << "set title '" << p[1] << "'\nplot '" << csv << "' every ::1 u ($1/1e6):" << p[0]
      << " w l lw 2\n";
  s << "unset multiplot\n";
  const std::string gp = dir_ + "/curves.gp";
  std::ofstream(gp) << s.str();
  if (std::system(("gnuplot '" + gp + "' 2>/dev/null").c_str()) != 0)
    spdlog::warn("could not draw {} (is gnuplot-nox installed?)", png);
  std::filesystem::remove(gp);
}

}  // namespace swarm
