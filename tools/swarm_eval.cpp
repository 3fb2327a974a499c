// swarm_eval: the one instrument that measures every experiment. Flies the scripted
// controller or a checkpoint's policy (or both, for a learned/scripted ratio) over a suite of
// scenarios and seeds, one World per job on all cores, and writes eval.json (every episode's
// metrics, each scenario's means), eval.md (a table, one row per scenario) and a picture per
// scenario.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/atomic_file.h"
#include "common/cli.h"
#include "common/json.h"
#include "learner/checkpoint.h"
#include "tools/controller.h"
#include "tools/replay.h"
#include "tools/viewer.h"
#include "world/metrics.h"
#include "world/scenario.h"
#include "world/world.h"

namespace {

namespace fs = std::filesystem;

constexpr const char* kUsage = R"(usage: swarm_eval [options]

Flies a controller over a suite of scenarios and seeds and reports how the swarm did:
OUT/eval.json (every episode's metrics, each scenario's mean, std, min and max), OUT/eval.md
(a table, one row per scenario: means over the episodes with their min-max range) and
OUT/NAME.png per scenario (the paths of the first seed seen from above, and the surround
fraction per step of every seed) with OUT/NAME.html, the 3D viewer playing that seed's first
episode (swarm_replay --html).

  --policy CHECKPOINT     fly a learner checkpoint's policy (deterministic actions) instead
                          of the scripted controller; a scenario whose observation differs
                          from the checkpoint's is refused (the rest still run)
  --baseline scripted     with --policy: fly the scripted controller too, and give the
                          learned/scripted ratio of the surround fraction
  --scenarios LIST        scenario files and folders (every *.pbtxt in one), comma-separated
                          (default: the Experiments and Tables 1-2, exp*.pbtxt, table1_*.pbtxt
                          and table2_*.pbtxt, of ./scenarios, else of the source tree's)
  --seeds SEEDS           N: seeds 1 to N; or a list of seeds and ranges, "1,4,7-9"; one seed
                          S alone is "S-S" (default 5)
  --episodes N            episodes per seed (default 1); episode i resets the world i times
  --episode-steps N       steps per episode instead of each scenario's episode_steps
  --set TEXT              scenario fields in protobuf text format merged into every
                          scenario, e.g. --set 'physics { linear_drag: 0.5 }' or
                          --set 'islands { assignment: CENTRAL }' (repeatable; the merged
                          scenario is checked again; repeated fields such as events are
                          appended to the scenario's own)
  --jobs N                worlds flown at once, one thread each (default: the cores)
  --out DIR               where the files go (default eval)
  --no-pictures           no gnuplot pictures and no viewer pages
  --log-level LEVEL       trace, debug, info (default), warn, error or off
  --help                  this text

Exit status: 0 when every run ran; 1 when a scenario was refused, a run failed or a file was
not written; 2 for bad options or input files.
)";

struct Options {
  std::string policy, baseline, out = "eval";
  std::vector<std::string> scenarios;  // as given; empty: the default suite
  std::vector<std::string> set;        // --set texts, in order
  std::vector<uint64_t> seeds;
  int episodes = 1, episode_steps = 0, jobs = 0;
  bool pictures = true;
};

std::vector<std::string> Split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string part; std::getline(in, part, sep);) out.push_back(part);
  if (!text.empty() && text.back() == sep) out.push_back("");
  return out;
}

// "5" is seeds 1 to 5; "1,4,7-9" those seeds. "" when it cannot be read, with `error` set.
std::vector<uint64_t> ParseSeeds(const std::string& text, std::string* error) {
  auto number = [](const std::string& s, uint64_t* v) {
    if (s.empty() || s.size() > 18 || s.find_first_not_of("0123456789") != std::string::npos)
      return false;
    *v = std::stoull(s);
    return true;
  };
  std::vector<uint64_t> seeds;
  uint64_t n = 0;
  if (number(text, &n)) {
    if (n == 0) *error = "--seeds: 0 seeds; give a count of at least 1 or a list";
    for (uint64_t s = 1; s <= n && n <= 100000; ++s) seeds.push_back(s);
    if (n > 100000) *error = "--seeds: " + text + " seeds are more than this tool runs";
    return error->empty() ? seeds : std::vector<uint64_t>{};
  }
  std::set<uint64_t> seen;
  for (const std::string& part : Split(text, ',')) {
    const size_t dash = part.find('-');
    uint64_t lo = 0, hi = 0;
    const bool ok = dash == std::string::npos
                        ? number(part, &lo) && (hi = lo, true)
                        : number(part.substr(0, dash), &lo) && number(part.substr(dash + 1), &hi);
    if (!ok || lo > hi || hi - lo >= 100000) {
      *error = "--seeds: '" + part + "' in '" + text +
               "' is not a seed or a range A-B of seeds (A <= B); --seeds takes N or a list "
               "like 1,4,7-9";
      return {};
    }
    for (uint64_t s = lo; s <= hi; ++s) {
      if (!seen.insert(s).second) {
        *error = "--seeds: seed " + std::to_string(s) + " is given twice in '" + text + "'";
        return {};
      }
      seeds.push_back(s);
    }
  }
  return seeds;
}

Options Parse(int argc, char** argv) {
  Options o;
  swarm::Args args(argc, argv, "swarm_eval", kUsage);
  std::string seeds = "5";
  while (args.Next()) {
    const std::string& arg = args.arg();
    if (arg == "--policy") {
      o.policy = args.Value();
    } else if (arg == "--baseline") {
      o.baseline = args.Value();
    } else if (arg == "--scenarios") {
      for (const std::string& s : Split(args.Value(), ','))
        if (!s.empty()) o.scenarios.push_back(s);
      if (o.scenarios.empty()) args.Usage("--scenarios: no scenario given");
    } else if (arg == "--seeds") {
      seeds = args.Value();
    } else if (arg == "--episodes") {
      o.episodes = static_cast<int>(std::min<long long>(args.Number(), 1 << 20));
    } else if (arg == "--episode-steps") {
      o.episode_steps = static_cast<int>(std::min<long long>(args.Number(), 1 << 30));
      if (o.episode_steps < 1) args.Usage("--episode-steps must be at least 1");
    } else if (arg == "--jobs") {
      o.jobs = static_cast<int>(std::min<long long>(args.Number(), 4096));
      if (o.jobs < 1) args.Usage("--jobs must be at least 1");
    } else if (arg == "--set") {
      o.set.push_back(args.Value());
      try {
        swarm::Scenario probe;
        swarm::TextProtoFile::Parse("--set", o.set.back(), &probe);
      } catch (const swarm::ConfigError& e) {
        args.Usage("--set: not a scenario in protobuf text format: '" + o.set.back() +
                   "': " + e.what());
      }
    } else if (arg == "--out") {
      o.out = args.Value();
    } else if (arg == "--no-pictures") {
      o.pictures = false;
    } else {
      args.Usage("unknown option " + arg);
    }
  }
  std::string error;
  o.seeds = ParseSeeds(seeds, &error);
  if (!error.empty()) args.Usage(error);
  if (o.episodes < 1) args.Usage("--episodes must be at least 1");
  if (!o.baseline.empty() && o.baseline != "scripted")
    args.Usage("--baseline takes only 'scripted', not '" + o.baseline + "'");
  if (!o.baseline.empty() && o.policy.empty())
    args.Usage(
        "--baseline scripted compares a --policy with the scripted controller; give "
        "--policy CHECKPOINT");
  if (o.jobs == 0) o.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return o;
}

// One scenario of the suite.
struct Entry {
  std::string file, name;  // name: the file's stem, unique in the suite
  swarm::Scenario scenario;
  std::string refused;  // why the policy cannot fly it; "" when it runs
};

bool InDefaultSuite(const fs::path& p) {
  const std::string stem = p.stem().string();
  return p.extension() == ".pbtxt" &&
         (stem.rfind("exp", 0) == 0 || stem.rfind("fig", 0) == 0 || stem.rfind("table1_", 0) == 0 ||
          stem.rfind("table2_", 0) == 0);
}

std::vector<std::string> PbtxtIn(const fs::path& dir, bool default_suite) {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".pbtxt" &&
        (!default_suite || InDefaultSuite(e.path())))
      files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

// The scenario files of the suite, loaded; exits 2 on anything unreadable.
std::vector<Entry> LoadSuite(const Options& opt) {
  std::vector<std::string> files;
  if (opt.scenarios.empty()) {
    fs::path dir = "scenarios";
    if (!fs::is_directory(dir) || PbtxtIn(dir, true).empty())
      dir = fs::path(SWARM_SOURCE_DIR) / "scenarios";
    files = fs::is_directory(dir) ? PbtxtIn(dir, true) : std::vector<std::string>{};
    if (files.empty()) {
      spdlog::error(
          "no default suite: neither ./scenarios nor {} holds exp*.pbtxt, "
          "table1_*.pbtxt or table2_*.pbtxt; give --scenarios",
          dir.string());
      std::exit(2);
    }
  }
  for (const std::string& s : opt.scenarios) {
    if (fs::is_directory(s)) {
      const std::vector<std::string> in = PbtxtIn(s, false);
      if (in.empty()) {
        spdlog::error("--scenarios: the folder {} holds no .pbtxt file", s);
        std::exit(2);
      }
      files.insert(files.end(), in.begin(), in.end());
    } else if (!fs::exists(s)) {
      spdlog::error("--scenarios: no such scenario file or folder: {}", s);
      std::exit(2);
    } else {
      files.push_back(s);
    }
  }
  std::vector<Entry> suite;
  std::map<std::string, std::string> by_name;
  for (const std::string& f : files) {
    Entry e{f, fs::path(f).stem().string(), {}, {}};
    if (const auto [it, added] = by_name.emplace(e.name, f); !added) {
      spdlog::error("--scenarios: two scenarios named {}: {} and {}", e.name, it->second, f);
      std::exit(2);
    }
    try {
      e.scenario = swarm::LoadScenario(f);
    } catch (const std::runtime_error& err) {  // ConfigError: file, line, field, reason
      spdlog::error("{}", err.what());
      std::exit(2);
    }
    for (const std::string& text : opt.set) {
      swarm::Scenario fields;
      swarm::TextProtoFile::Parse("--set", text, &fields);  // parsed in Parse() already
      e.scenario.MergeFrom(fields);
      try {
        swarm::ValidateScenario(e.scenario, nullptr);
      } catch (const std::runtime_error& err) {
        spdlog::error("{} with --set '{}': {}", f, text, err.what());
        std::exit(2);
      }
    }
    if (!e.scenario.has_name()) e.scenario.set_name(e.name);
    if (opt.episode_steps > 0) e.scenario.set_episode_steps(opt.episode_steps);
    suite.push_back(std::move(e));
  }
  return suite;
}

// What flies a run: the policy of --policy, or the scripted controller.
enum Flyer { kPolicy, kScripted };
const char* FlyerName(Flyer f) { return f == kPolicy ? "policy" : "scripted"; }

// One world flown with one controller from one seed, for --episodes episodes.
struct Run {
  int entry = 0;
  Flyer flyer = kScripted;
  size_t seed_index = 0;
  uint64_t seed = 0;
  double work = 0;       // agent-steps, for the ETA
  bool picture = false;  // record the first episode's paths
  std::vector<swarm::EpisodeResult> results;
  std::vector<float> surround;            // per step of the first episode
  std::vector<int> components, clusters;  // per step of the first episode, pictured runs only
  swarm::ReplayEpisode paths;
  std::string error;
};

void Fly(const Options& opt, const Entry& entry, const swarm::CheckpointPolicy* policy, Run* run) {
  swarm::Scenario s = entry.scenario;
  s.set_seed(run->seed);
  swarm::World world(s, run->seed);
  swarm::Controller controller(run->flyer == kPolicy ? policy : nullptr, world);
  for (int e = 0; e < opt.episodes; ++e) {
    if (e > 0) world.Reset();
    swarm::ReplayEpisode* ep = run->picture && e == 0 ? &run->paths : nullptr;
    if (ep != nullptr) {
      swarm::RecordGeometry(world, ep);
      swarm::RecordFrame(world, ep, /*edges=*/false);
    }
    run->results.push_back(swarm::PlayEpisode(&world, &controller, e, [&](const swarm::World& w) {
      if (e == 0) run->surround.push_back(static_cast<float>(swarm::SurroundFraction(w)));
      if (ep == nullptr) return;
      swarm::RecordFrame(w, ep, /*edges=*/false);
      run->components.push_back(w.num_components());
      run->clusters.push_back(w.num_clusters());
    }));
  }
}

// Runs done out of all, with the time since the start and the time left, estimated from the
// agent-steps done.
class Progress {
 public:
  Progress(size_t runs, double work) : runs_(runs), work_(work) {}

  void Done(const Run& run, const std::string& name, double seconds) {
    std::lock_guard<std::mutex> lock(mu_);
    ++done_;
    done_work_ += run.work;
    if (run.error.empty())
      spdlog::info("{}/{} runs done: {} seed {} {}, surround {:.2f}, {:.1f}s; {}", done_, runs_,
                   name, run.seed, FlyerName(run.flyer), run.results.front().surround_fraction,
                   seconds, Times());
    else
      spdlog::error("{}/{} runs done: {} seed {} {} failed: {}", done_, runs_, name, run.seed,
                    FlyerName(run.flyer), run.error);
    cv_.notify_all();
  }
  // Waits for every run, logging a progress line every 30 s besides the one per run.
  void Wait() {
    std::unique_lock<std::mutex> lock(mu_);
    while (done_ < runs_)
      if (!cv_.wait_for(lock, std::chrono::seconds(30), [this] { return done_ == runs_; }))
        spdlog::info("{}/{} runs done; {}", done_, runs_, Times());
  }
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::string Times() const {
    const double t = Seconds();
    if (done_work_ <= 0) return fmt::format("elapsed {:.0f}s", t);
    return fmt::format("elapsed {:.0f}s, ETA {:.0f}s", t, t * (work_ - done_work_) / done_work_);
  }

  const size_t runs_;
  const double work_;
  std::mutex mu_;
  std::condition_variable cv_;
  size_t done_ = 0;
  double done_work_ = 0;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// Flies every run on `jobs` threads, the largest first; each thread owns its World.
void FlyAll(const Options& opt, const std::vector<Entry>& suite,
            const swarm::CheckpointPolicy* policy, std::vector<Run>* runs, Progress* progress) {
  std::vector<size_t> order(runs->size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return (*runs)[a].work > (*runs)[b].work; });
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t k; (k = next++) < order.size();) {
      Run& run = (*runs)[order[k]];
      const auto start = std::chrono::steady_clock::now();
      try {
        Fly(opt, suite[run.entry], policy, &run);
      } catch (const std::exception& e) {
        run.error = e.what();
      }
      progress->Done(
          run, suite[run.entry].name,
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
  };
  std::vector<std::thread> threads;
  const size_t n = std::min<size_t>(opt.jobs, runs->size());
  for (size_t i = 0; i < n; ++i) threads.emplace_back(worker);
  progress->Wait();
  for (std::thread& t : threads) t.join();
}

// A table column: a number of each episode, summarised over the episodes.
struct Column {
  const char* key;     // the EpisodeResult field
  const char* header;  // in eval.md
  int decimals;
  double (*of)(const swarm::EpisodeResult&);
};

const Column kColumns[] = {
    {"surround_fraction", "surround", 3,
     [](const swarm::EpisodeResult& r) { return r.surround_fraction; }},
    {"first_surround_step", "first surround step", 0,
     [](const swarm::EpisodeResult& r) { return double(r.first_surround_step); }},
    {"too_close_fraction", "too close", 3,
     [](const swarm::EpisodeResult& r) { return r.too_close_fraction; }},
    {"too_far_fraction", "too far", 3,
     [](const swarm::EpisodeResult& r) { return r.too_far_fraction; }},
    {"obstacle_collisions_per_agent", "obstacle collisions / agent", 3,
     [](const swarm::EpisodeResult& r) { return r.obstacle_collisions_per_agent; }},
    {"agent_collisions_per_agent", "agent collisions / agent", 3,
     [](const swarm::EpisodeResult& r) { return r.agent_collisions_per_agent; }},
    {"exits", "exits", 1, [](const swarm::EpisodeResult& r) { return double(r.exits); }},
    {"components_last100", "components", 2,
     [](const swarm::EpisodeResult& r) { return r.components_last100; }},
    {"clusters_last100", "clusters", 2,
     [](const swarm::EpisodeResult& r) { return r.clusters_last100; }},
    {"components_match_fraction", "components = clusters", 3,
     [](const swarm::EpisodeResult& r) { return r.components_match_fraction; }},
    {"mean_speed", "mean speed", 2, [](const swarm::EpisodeResult& r) { return r.mean_speed; }},
    {"mean_target_distance", "target distance", 2,
     [](const swarm::EpisodeResult& r) { return r.mean_target_distance; }},
    {"mean_z_offset", "z offset", 2, [](const swarm::EpisodeResult& r) { return r.mean_z_offset; }},
};

// Mean, standard deviation, min and max of one column over a scenario's episodes; for the
// first surround step, over the episodes that reached it (`missing`: those that did not).
struct Stats {
  int count = 0, missing = 0;
  double mean = 0, std = 0, min = 0, max = 0;
};

// Mean, std, min and max of `v`; `missing` episodes had no value.
Stats Summarise(const std::vector<double>& v, int missing) {
  Stats s;
  s.missing = missing;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  for (double x : v) s.mean += x / v.size();
  for (double x : v) s.std += (x - s.mean) * (x - s.mean) / v.size();
  s.std = std::sqrt(s.std);
  return s;
}

Stats StatsOf(const Column& c, const std::vector<const swarm::EpisodeResult*>& episodes) {
  std::vector<double> v;
  int missing = 0;
  for (const swarm::EpisodeResult* r : episodes) {
    if (std::string(c.key) == "first_surround_step" && r->first_surround_step < 0)
      ++missing;
    else
      v.push_back(c.of(*r));
  }
  return Summarise(v, missing);
}

// One scenario's episodes for one controller, in seed order.
std::vector<const swarm::EpisodeResult*> EpisodesOf(const std::vector<Run>& runs, int entry,
                                                    Flyer flyer) {
  std::vector<const swarm::EpisodeResult*> out;
  for (const Run& r : runs)
    if (r.entry == entry && r.flyer == flyer && r.error.empty())
      for (const swarm::EpisodeResult& e : r.results) out.push_back(&e);
  return out;
}

using swarm::JsonString;

std::string JsonNumber(double x) { return std::isfinite(x) ? fmt::format("{}", x) : "null"; }

// The learned/scripted ratio of the mean surround fractions; NaN when scripted is 0.
double SurroundRatio(const std::vector<Run>& runs, int entry) {
  const Stats p = StatsOf(kColumns[0], EpisodesOf(runs, entry, kPolicy));
  const Stats s = StatsOf(kColumns[0], EpisodesOf(runs, entry, kScripted));
  return p.count > 0 && s.count > 0 && s.mean > 0 ? p.mean / s.mean : NAN;
}

// "seed 3", "seeds 1-5", "seeds 1, 4, 9".
std::string SeedsText(const std::vector<uint64_t>& seeds) {
  if (seeds.size() == 1) return fmt::format("seed {}", seeds[0]);
  bool consecutive = true;
  for (size_t i = 1; i < seeds.size(); ++i) consecutive &= seeds[i] == seeds[i - 1] + 1;
  if (consecutive) return fmt::format("seeds {}-{}", seeds.front(), seeds.back());
  return fmt::format("seeds {}", fmt::join(seeds, ", "));
}

struct Report {
  const Options& opt;
  const std::vector<Entry>& suite;
  const std::vector<Run>& runs;
  std::vector<Flyer> flyers;          // the main one first
  std::vector<std::string> pictures;  // per entry, "" when none
  std::vector<std::string> views;     // the 3D viewer's pages (tools/viewer.h), likewise
  double seconds = 0;
};

std::string EvalJson(const Report& rep) {
  std::ostringstream o;
  o << "{\n  \"controller\": " << JsonString(FlyerName(rep.flyers[0]))
    << ",\n  \"policy\": " << (rep.opt.policy.empty() ? "null" : JsonString(rep.opt.policy))
    << ",\n  \"baseline\": " << (rep.opt.baseline.empty() ? "null" : JsonString(rep.opt.baseline))
    << ",\n  \"seeds\": [" << fmt::format("{}", fmt::join(rep.opt.seeds, ", "))
    << "],\n  \"episodes\": " << rep.opt.episodes << ",\n  \"episode_steps\": "
    << (rep.opt.episode_steps > 0 ? std::to_string(rep.opt.episode_steps) : "null")
    << ",\n  \"wall_seconds\": " << JsonNumber(rep.seconds) << ",\n  \"scenarios\": [";
  for (size_t i = 0; i < rep.suite.size(); ++i) {
    const Entry& e = rep.suite[i];
    o << (i ? "," : "") << "\n    {\"name\": " << JsonString(e.name)
      << ", \"file\": " << JsonString(e.file);
    if (!e.refused.empty()) {
      o << ", \"status\": \"refused\", \"reason\": " << JsonString(e.refused) << "}";
      continue;
    }
    bool failed = false;
    for (const Run& r : rep.runs) failed |= r.entry == static_cast<int>(i) && !r.error.empty();
    o << ", \"status\": " << (failed ? "\"failed\"" : "\"ok\"")
      << ", \"picture\": " << (rep.pictures[i].empty() ? "null" : JsonString(rep.pictures[i]))
      << ", \"view\": " << (rep.views[i].empty() ? "null" : JsonString(rep.views[i]));
    if (rep.flyers.size() > 1)
      o << ", \"surround_ratio\": " << JsonNumber(SurroundRatio(rep.runs, i));
    o << ", \"controllers\": {";
    for (size_t f = 0; f < rep.flyers.size(); ++f) {
      const Flyer flyer = rep.flyers[f];
      o << (f ? "," : "") << "\n      " << JsonString(FlyerName(flyer)) << ": {\"episodes\": [";
      bool first = true;
      for (const Run& r : rep.runs) {
        if (r.entry != static_cast<int>(i) || r.flyer != flyer) continue;
        if (!r.error.empty()) {
          o << (first ? "" : ",") << "\n        {\"seed\": " << r.seed
            << ", \"error\": " << JsonString(r.error) << "}";
          first = false;
        }
        for (const swarm::EpisodeResult& res : r.results) {
          o << (first ? "" : ",") << "\n        {\"seed\": " << r.seed
            << ", \"result\": " << res.ToJson() << "}";
          first = false;
        }
      }
      o << "],\n        \"summary\": {";
      const auto episodes = EpisodesOf(rep.runs, i, flyer);
      for (size_t c = 0; c < std::size(kColumns); ++c) {
        const Stats s = StatsOf(kColumns[c], episodes);
        o << (c ? ", " : "") << JsonString(kColumns[c].key) << ": {\"episodes\": " << s.count;
        if (s.missing > 0) o << ", \"never\": " << s.missing;
        if (s.count > 0)
          o << ", \"mean\": " << JsonNumber(s.mean) << ", \"std\": " << JsonNumber(s.std)
            << ", \"min\": " << JsonNumber(s.min) << ", \"max\": " << JsonNumber(s.max);
        o << "}";
      }
      o << "}}";
    }
    o << "}}";
  }
  o << "\n  ]\n}\n";
  return o.str();
}

// "0.950 (0.900-1.000)": the mean and the range; one value alone when they agree.
std::string Cell(const Column& c, const Stats& s) {
  if (s.count == 0) return s.missing > 0 ? "never" : "-";
  std::string out = fmt::format("{:.{}f}", s.mean, c.decimals);
  const std::string lo = fmt::format("{:.{}f}", s.min, c.decimals);
  const std::string hi = fmt::format("{:.{}f}", s.max, c.decimals);
  if (lo != hi) out += " (" + lo + "-" + hi + ")";
  if (s.missing > 0) out += fmt::format(", {} never", s.missing);
  return out;
}

// The scenario events' table: per event, the means over the episodes of how the swarm
// answered it (EventResponse), "" when no scenario has events.
std::string EventsMarkdown(const Report& rep) {
  std::ostringstream o;
  for (size_t i = 0; i < rep.suite.size(); ++i) {
    const auto episodes = EpisodesOf(rep.runs, i, rep.flyers[0]);
    size_t events = 0;
    for (const swarm::EpisodeResult* r : episodes) events = std::max(events, r->events.size());
    if (events == 0) continue;
    if (o.tellp() == 0)
      o << "\n## Scenario events\n\nPer event (in the order they fired): steps after it until "
           "the swarm lost its targets (fewer than 80% surrounding; \"kept\": episodes where "
           "it did not) and until it surrounded them again (over the episodes that lost them; "
           "\"never\": not regained before the next event), the same for the components "
           "against the target clusters, and the surround fraction and target distance from it "
           "to the next event. Means over the episodes, min-max in brackets.\n\n"
           "| scenario | event | fired at step | lost after | re-surrounded after | "
           "ungrouped after | regrouped after | surround | target distance |\n"
           "|---|---|---|---|---|---|---|---|---|\n";
    for (size_t k = 0; k < events; ++k) {
      // Over the episodes where `applies` holds; -1 counts as `never` (e.g. "kept": the
      // swarm never lost its targets), other values go into the mean.
      auto column = [&](auto get, int decimals, const char* never, auto applies) {
        std::vector<double> v;
        int missing = 0;
        for (const swarm::EpisodeResult* r : episodes) {
          if (k >= r->events.size() || !applies(r->events[k])) continue;
          const double x = get(r->events[k]);
          if (never != nullptr && x < 0)
            ++missing;
          else
            v.push_back(x);
        }
        std::string cell = Cell(Column{"", "", decimals, nullptr}, Summarise(v, missing));
        if (never != nullptr && cell.size() >= 5 && cell.compare(cell.size() - 5, 5, "never") == 0)
          cell.replace(cell.size() - 5, 5, never);
        return cell;
      };
      using E = swarm::EventResponse;
      const auto all = [](const E&) { return true; };
      const auto lost = [](const E& e) { return e.lost_steps >= 0; };
      const auto ungrouped = [](const E& e) { return e.ungrouped_steps >= 0; };
      o << "| " << rep.suite[i].name << " | " << k + 1 << " | "
        << column([](const E& e) { return e.step; }, 0, nullptr, all) << " | "
        << column([](const E& e) { return e.lost_steps; }, 0, "kept", all) << " | "
        << column([](const E& e) { return e.resurround_steps; }, 0, "never", lost) << " | "
        << column([](const E& e) { return e.ungrouped_steps; }, 0, "kept", all) << " | "
        << column([](const E& e) { return e.regroup_steps; }, 0, "never", ungrouped) << " | "
        << column([](const E& e) { return e.surround; }, 3, nullptr, all) << " | "
        << column([](const E& e) { return e.target_distance; }, 2, nullptr, all) << " |\n";
    }
  }
  return o.str();
}

std::string EvalMarkdown(const Report& rep) {
  const Options& opt = rep.opt;
  const bool both = rep.flyers.size() > 1;
  std::ostringstream o;
  o << "# swarm eval\n\n"
    << (opt.policy.empty() ? std::string("The scripted controller")
                           : "The policy of `" + opt.policy + "` (deterministic actions)" +
                                 (both ? ", and the scripted controller as the baseline" : ""))
    << "; " << SeedsText(opt.seeds) << ", " << opt.episodes << " episode"
    << (opt.episodes > 1 ? "s" : "") << " each"
    << (opt.episode_steps > 0 ? fmt::format(" of {} steps", opt.episode_steps) : "")
    << ". Each cell: the mean over the episodes, with the min-max range in brackets when the "
       "episodes differ.\n\n| scenario | surround |";
  if (both) o << " scripted surround | learned / scripted |";
  for (size_t c = 1; c < std::size(kColumns); ++c) o << " " << kColumns[c].header << " |";
  o << " picture |\n|---|---|";
  if (both) o << "---|---|";
  for (size_t c = 1; c < std::size(kColumns); ++c) o << "---|";
  o << "---|\n";
  const size_t cells = std::size(kColumns) + 1 + (both ? 2 : 0);
  std::vector<std::string> refused;
  for (size_t i = 0; i < rep.suite.size(); ++i) {
    const Entry& e = rep.suite[i];
    o << "| " << e.name << " |";
    if (!e.refused.empty()) {
      o << " **refused** |";
      for (size_t k = 1; k < cells; ++k) o << " |";
      o << "\n";
      refused.push_back("- " + e.name + ": " + e.refused);
      continue;
    }
    const auto main = EpisodesOf(rep.runs, i, rep.flyers[0]);
    o << " " << Cell(kColumns[0], StatsOf(kColumns[0], main)) << " |";
    if (both) {
      const double ratio = SurroundRatio(rep.runs, i);
      o << " " << Cell(kColumns[0], StatsOf(kColumns[0], EpisodesOf(rep.runs, i, kScripted)))
        << " | " << (std::isfinite(ratio) ? fmt::format("{:.2f}", ratio) : "-") << " |";
    }
    for (size_t c = 1; c < std::size(kColumns); ++c)
      o << " " << Cell(kColumns[c], StatsOf(kColumns[c], main)) << " |";
    o << " " << (rep.pictures[i].empty() ? "-" : "[png](" + rep.pictures[i] + ")")
      << (rep.views[i].empty() ? "" : " [3D](" + rep.views[i] + ")") << " |\n";
    for (const Run& r : rep.runs)
      if (r.entry == static_cast<int>(i) && !r.error.empty())
        refused.push_back(fmt::format("- {}: seed {} {} failed: {}", e.name, r.seed,
                                      FlyerName(r.flyer), r.error));
  }
  o << "\nsurround, too close, too far: fractions of the agents within [D_s, D_c] of their "
       "assigned target, closer than D_s, farther than D_c, over the last 100 steps. First "
       "surround step: the first with 80% surrounding (\"never\": episodes that did not). "
       "Collisions per agent and episode (an obstacle collision every step of touching, an "
       "agent collision each time two start touching); exits per episode. Components of the "
       "communication graph and target clusters over the last 100 steps, and the fraction "
       "of all steps with as many components as clusters. Mean speed |v|, Euclidean "
       "distance to the assigned target and height above it (z offset) over agents and steps. "
       "Every episode's metrics are "
       "in eval.json.\n";
  o << EventsMarkdown(rep);
  if (!refused.empty()) {
    o << "\n## Refused or failed\n\n";
    for (const std::string& r : refused) o << r << "\n";
  }
  bool any = false;
  for (size_t i = 0; i < rep.suite.size(); ++i) {
    if (rep.pictures[i].empty()) continue;
    if (!any) o << "\n## Pictures\n";
    any = true;
    o << "\n### " << rep.suite[i].name << "\n\n![" << rep.suite[i].name << "](" << rep.pictures[i]
      << ")\n";
  }
  return o.str();
}

// Writes OUT/NAME.html for `entry`: the 3D viewer playing the first seed's first episode. ""
// when it cannot (logged), or when no run of the entry was recorded.
std::string View(const Options& opt, const Entry& entry, int index, const std::vector<Run>& runs) {
  for (const Run& r : runs) {
    if (r.entry != index || !r.picture || !r.error.empty()) continue;
    swarm::Replay replay;
    *replay.mutable_scenario() = entry.scenario;
    *replay.add_episodes() = r.paths;
    const std::string page = entry.name + ".html";
    return swarm::WriteViewer(replay, (fs::path(opt.out) / page).string()) ? page : "";
  }
  return "";
}

// Draws OUT/NAME.png for `entry`: the first seed's paths from above, the surround fraction
// per step of every seed (the baseline's dashed), and the first seed's components of the
// communication graph against the target clusters per step. "" when gnuplot fails.
std::string Draw(const Options& opt, const Entry& entry, int index, const std::vector<Run>& runs,
                 const std::vector<Flyer>& flyers) {
  const swarm::PlotFolder dir("swarm_eval");
  const Run* pictured = nullptr;
  for (const Run& r : runs)
    if (r.entry == index && r.picture && r.error.empty()) pictured = &r;
  std::ofstream gp(dir.path() / "plot.gp");
  const std::string png = entry.name + ".png";
  gp << "set terminal pngcairo size 1950,640 font ',11' noenhanced\nset output '"
     << (fs::path(opt.out) / png).string() << "'\nset multiplot layout 1,3 title '" << entry.name
     << ": " << (opt.policy.empty() ? "scripted" : "policy") << ", " << SeedsText(opt.seeds)
     << "'\n";
  if (pictured != nullptr) {
    swarm::Replay replay;
    *replay.mutable_scenario() = entry.scenario;
    swarm::WritePaths(replay, pictured->paths, dir.path());
    swarm::PlotPaths(gp, replay, pictured->paths, swarm::View::kTop, dir.path(),
                     fmt::format("top view, seed {}, episode 0", pictured->seed));
  }
  std::ofstream data(dir.path() / "surround.dat");
  std::vector<std::string> plots;
  int block = 0;
  for (Flyer flyer : flyers)
    for (const Run& r : runs) {
      if (r.entry != index || r.flyer != flyer || !r.error.empty()) continue;
      for (size_t t = 0; t < r.surround.size(); ++t) data << t + 1 << " " << r.surround[t] << "\n";
      data << "\n\n";
      const bool baseline = flyer != flyers[0];
      plots.push_back(fmt::format("'{}' index {} w l lw {} {} t '{}'",
                                  (dir.path() / "surround.dat").string(), block++, baseline ? 1 : 2,
                                  baseline ? "dt 2 lc rgb '#808080'" : "",
                                  baseline ? (r.seed_index == 0 ? "scripted (all seeds)" : "")
                                           : fmt::format("seed {}", r.seed)));
      if (baseline && r.seed_index > 0)
        plots.back().replace(plots.back().rfind(" t ''"), 5, " notitle");
    }
  data.close();
  gp << "set size noratio\nset key bottom right\nset title 'agents within [D_s, D_c] of their "
        "target'\nset xlabel 'step'\nset ylabel 'surround fraction'\nset xrange [0:"
     << entry.scenario.episode_steps() << "]\nset yrange [0:1.05]\n";
  if (!plots.empty()) gp << "plot " << fmt::format("{}", fmt::join(plots, ", ")) << "\n";
  if (pictured != nullptr) {
    std::ofstream graph(dir.path() / "graph.dat");
    for (size_t t = 0; t < pictured->components.size(); ++t)
      graph << t + 1 << " " << pictured->components[t] << " " << pictured->clusters[t] << "\n";
    graph.close();
    const std::string file = (dir.path() / "graph.dat").string();
    int top = 1;
    for (size_t t = 0; t < pictured->components.size(); ++t)
      top = std::max({top, pictured->components[t], pictured->clusters[t]});
    gp << "set title 'communication graph, seed " << pictured->seed
       << "'\nset key top right\nset ylabel 'number'\nset yrange [0:" << 1.25 * top + 1
       << "]\nplot '" << file << "' u 1:2 w l lw 2 lc rgb '#206020' t 'components', '" << file
       << "' u 1:3 w l lw 2 dt 2 lc rgb 'black' t 'target clusters'\n";
  }
  gp << "unset multiplot\n";
  gp.close();
  return swarm::RunGnuplot(dir.path() / "plot.gp") ? png : "";
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = Parse(argc, argv);
  std::vector<Entry> suite = LoadSuite(opt);
  std::optional<swarm::CheckpointPolicy> policy;
  if (!opt.policy.empty()) {
    try {
      policy = swarm::ReadCheckpointPolicy(opt.policy);
    } catch (const swarm::CheckpointError& e) {
      spdlog::error("{}", e.what());
      return 2;
    }
  }
  std::vector<Flyer> flyers = {policy ? kPolicy : kScripted};
  if (!opt.baseline.empty()) flyers.push_back(kScripted);
  std::vector<Run> runs;
  double work = 0;
  for (size_t i = 0; i < suite.size(); ++i) {
    Entry& e = suite[i];
    if (policy) e.refused = swarm::ObservationMismatch(*policy, e.scenario);
    if (!e.refused.empty()) {
      spdlog::error("{} refused: {}", e.name, e.refused);
      continue;
    }
    for (Flyer flyer : flyers)
      for (size_t k = 0; k < opt.seeds.size(); ++k) {
        Run r;
        r.entry = static_cast<int>(i), r.flyer = flyer, r.seed_index = k, r.seed = opt.seeds[k];
        r.work = static_cast<double>(e.scenario.agents().count()) * e.scenario.episode_steps() *
                 opt.episodes;
        r.picture = opt.pictures && flyer == flyers[0] && k == 0;
        work += r.work;
        runs.push_back(std::move(r));
      }
  }
  const int jobs = static_cast<int>(std::min<size_t>(opt.jobs, std::max<size_t>(runs.size(), 1)));
  spdlog::info("{} scenarios x {} seeds x {} episode(s), {}{}: {} runs on {} thread(s), into {}",
               suite.size(), opt.seeds.size(), opt.episodes, FlyerName(flyers[0]),
               flyers.size() > 1 ? " and scripted" : "", runs.size(), jobs, opt.out);
  Progress progress(runs.size(), work);
  FlyAll(opt, suite, policy ? &*policy : nullptr, &runs, &progress);
  bool ok = true;
  for (const Entry& e : suite) ok &= e.refused.empty();
  for (const Run& r : runs) ok &= r.error.empty();
  std::error_code ec;
  fs::create_directories(opt.out, ec);
  if (ec) {
    spdlog::error("{}: {}", opt.out, ec.message());
    return 1;
  }
  Report rep{opt,
             suite,
             runs,
             flyers,
             std::vector<std::string>(suite.size()),
             std::vector<std::string>(suite.size()),
             0};
  int drawn = 0, pages = 0;
  for (size_t i = 0; opt.pictures && i < suite.size(); ++i) {
    if (!suite[i].refused.empty()) continue;
    rep.pictures[i] = Draw(opt, suite[i], static_cast<int>(i), runs, flyers);
    rep.views[i] = View(opt, suite[i], static_cast<int>(i), runs);
    ok &= !rep.pictures[i].empty() && !rep.views[i].empty();
    drawn += !rep.pictures[i].empty();
    pages += !rep.views[i].empty();
  }
  rep.seconds = progress.Seconds();
  ok &= swarm::WriteFileAtomicallyOrLog((fs::path(opt.out) / "eval.json").string(), EvalJson(rep));
  ok &=
      swarm::WriteFileAtomicallyOrLog((fs::path(opt.out) / "eval.md").string(), EvalMarkdown(rep));
  spdlog::info("{} runs in {:.1f}s; wrote {}/eval.json, {}/eval.md, {} pictures and {} 3D pages{}",
               runs.size(), rep.seconds, opt.out, opt.out, drawn, pages,
               ok ? "" : "; some scenarios were refused or failed (see above)");
  return ok ? 0 : 1;
}
