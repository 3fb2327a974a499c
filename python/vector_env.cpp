#include "python/vector_env.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <system_error>

#include "common/text_proto.h"
#include "world/scenario.h"

namespace swarm::python {
namespace {

// "(92, 3)"
std::string ShapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d > 0 ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// A view of `data` with `shape` whose base holds `owner`, so the memory outlives the batch's
// replacement by a reset.
py::array ViewOf(const std::shared_ptr<WorldBatch>& owner, const py::dtype& dtype,
                 std::vector<py::ssize_t> shape, const void* data) {
  auto* keep = new std::shared_ptr<WorldBatch>(owner);
  py::capsule base(keep, [](void* p) { delete static_cast<std::shared_ptr<WorldBatch>*>(p); });
  return py::array(dtype, std::move(shape), {}, data, base);
}

// Marks the env busy for its scope (another thread may run Python meanwhile).
class BusyScope {
 public:
  explicit BusyScope(bool* busy) : busy_(busy) { *busy_ = true; }
  ~BusyScope() { *busy_ = false; }
  BusyScope(const BusyScope&) = delete;
  BusyScope& operator=(const BusyScope&) = delete;

 private:
  bool* busy_;
};

}  // namespace

void RethrowAsFileNotFound(const std::string& path) {
  std::error_code error;
  if (std::filesystem::exists(path, error) || error) throw;
  try {
    throw;
  } catch (const std::exception& e) {
    PyErr_SetString(PyExc_FileNotFoundError, e.what());
  }
  throw py::error_already_set();
}

PyVectorEnv::PyVectorEnv(const std::string& path, int num_envs, uint64_t seed, bool training)
    : path_(path), num_envs_(num_envs), training_(training) {
  if (num_envs < 1)
    throw py::value_error("VectorEnv: num_envs is " + std::to_string(num_envs) +
                          "; it must be at least 1");
  Scenario loaded;
  try {
    loaded = LoadScenario(path);  // ConfigError "FILE:LINE: FIELD: REASON"
  } catch (const ConfigError&) {
    RethrowAsFileNotFound(path);
  }
  if (training) {
    scenario_ = TrainingScenario(loaded);
  } else {
    // Evaluation flies the scenario without its training overlay and mixture.
    scenario_ = loaded;
    scenario_.clear_training();
    scenario_.clear_mixture();
  }
  Build(seed);
}

PyVectorEnv::~PyVectorEnv() {
  if (batch_) batch_->set_step_observer(nullptr);
}

void PyVectorEnv::Build(uint64_t seed) {
  std::shared_ptr<WorldBatch> batch;
  {
    py::gil_scoped_release release;
    batch = std::make_shared<WorldBatch>(scenario_, num_envs_, seed);
    if (progress_ > 0) batch->SetProgress(progress_);
  }
  built_progress_ = progress_;
  if (batch_) batch_->set_step_observer(nullptr);  // views may keep the old batch alive
  batch_ = std::move(batch);
  seed_ = seed;
  ++generation_;
  steps_ = 0;
  metrics_.assign(num_envs_, EpisodeMetrics{});
  episodes_.assign(num_envs_, 0);
  surround_.assign(num_envs_, 0.0);
  components_.assign(num_envs_, 0);
  for (int w = 0; w < num_envs_; ++w) {
    const World& world = batch_->world(w);
    metrics_[w].Begin(world, 0);
    surround_[w] = SurroundFraction(world);
    components_[w] = world.num_components();
  }
  ended_.clear();
  batch_->set_step_observer(
      [this](int w, const World& world, bool done) { Observe(w, world, done); });
  MakeViews();
}

void PyVectorEnv::MakeViews() {
  const py::ssize_t rows = batch_->total_agents(), cols = batch_->obs_size();
  const py::dtype f32 = py::dtype::of<float>();
  obs_ = ViewOf(batch_, f32, {rows, cols}, batch_->observations().data());
  final_obs_ = ViewOf(batch_, f32, {rows, cols}, batch_->final_observations().data());
  rewards_ = ViewOf(batch_, f32, {rows}, batch_->rewards().data());
  // uint8 0 / 1 read as NumPy booleans: the same bytes.
  dones_ = ViewOf(batch_, py::dtype::of<bool>(), {num_envs_}, batch_->dones().data());
  for (py::array* view : {&obs_, &final_obs_, &rewards_, &dones_})
    view->attr("setflags")(py::arg("write") = false);
  // Episodes end only at their time limit (truncated), never terminated.
  terminated_ = py::array_t<bool>(num_envs_);
  std::fill_n(static_cast<bool*>(terminated_.mutable_data()), num_envs_, false);
  terminated_.attr("setflags")(py::arg("write") = false);
}

void PyVectorEnv::Observe(int w, const World& world, bool done) {
  metrics_[w].Record(world);
  surround_[w] = SurroundFraction(world);
  components_[w] = world.num_components();
  if (done) ended_.emplace_back(w, metrics_[w].Finish(world));
}

void PyVectorEnv::CheckIdle(const char* what) const {
  if (busy_)
    throw std::runtime_error(std::string(what) +
                             ": another thread is inside this VectorEnv's step() or reset()");
}

py::tuple PyVectorEnv::Reset(std::optional<uint64_t> seed) {
  CheckIdle("VectorEnv.reset");
  const uint64_t s = seed.value_or(seed_);
  if (steps_ > 0 || s != seed_ || progress_ != built_progress_) {
    const BusyScope busy(&busy_);
    Build(s);
  }
  return py::make_tuple(obs_, Info());
}

std::span<const float> PyVectorEnv::CheckedActions(const py::handle& actions) const {
  if (!py::isinstance<py::array>(actions))
    throw py::type_error("VectorEnv.step: actions must be a numpy.ndarray of float32, not " +
                         std::string(py::str(py::type::of(actions).attr("__name__"))));
  const auto a = py::reinterpret_borrow<py::array>(actions);
  const py::ssize_t rows = num_agents();
  if (!py::isinstance<py::array_t<float>>(actions))
    throw py::value_error("VectorEnv.step: actions have dtype " + std::string(py::str(a.dtype())) +
                          "; they must be float32 (numpy.float32, native byte order)");
  if (a.ndim() != 2 || a.shape(0) != rows || a.shape(1) != act_size())
    throw py::value_error("VectorEnv.step: actions have shape " + ShapeText(a) +
                          "; this env takes (" + std::to_string(rows) + ", " +
                          std::to_string(act_size()) + "): " + std::to_string(num_envs_) +
                          " worlds x " + std::to_string(agents_per_world()) +
                          " agents, one row each");
  const auto* data = static_cast<const float*>(a.data());
  if (!(a.flags() & py::array::c_style) || reinterpret_cast<uintptr_t>(data) % alignof(float) != 0)
    throw py::value_error(
        "VectorEnv.step: actions are not a C-contiguous, aligned array; pass "
        "numpy.ascontiguousarray(actions, dtype=numpy.float32)");
  const std::span<const float> values(data, static_cast<size_t>(rows) * act_size());
  for (size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      throw py::value_error("VectorEnv.step: action [" + std::to_string(i / act_size()) + ", " +
                            std::to_string(i % act_size()) + "] is " + std::to_string(values[i]) +
                            "; actions must be finite (the world clamps them to [-1, 1])");
  return values;
}

py::tuple PyVectorEnv::Step(const py::handle& actions) {
  CheckIdle("VectorEnv.step");
  const std::span<const float> a = CheckedActions(actions);
  ended_.clear();
  {
    const BusyScope busy(&busy_);
    py::gil_scoped_release release;
    batch_->Step(a);
  }
  ++steps_;
  for (const auto& [w, result] : ended_) metrics_[w].Begin(batch_->world(w), ++episodes_[w]);
  return py::make_tuple(obs_, rewards_, terminated_, dones_, Info());
}

py::dict PyVectorEnv::Info() const {
  py::dict info;
  info["surround"] = py::array_t<double>(num_envs_, surround_.data());
  info["components"] = py::array_t<int32_t>(num_envs_, components_.data());
  py::dict episodes;
  for (const auto& [w, result] : ended_) episodes[py::int_(w)] = py::cast(result);
  info["episodes"] = episodes;
  if (!ended_.empty()) info["final_observation"] = final_obs_;
  return info;
}

void PyVectorEnv::SetProgress(float progress) {
  CheckIdle("VectorEnv.set_progress");
  if (!(progress >= 0 && progress <= 1))
    throw py::value_error("VectorEnv.set_progress: progress is " + std::to_string(progress) +
                          "; it must be in [0, 1]");
  progress_ = progress;
  batch_->SetProgress(progress);
  // A world that had not stepped may now fly another member: its metrics start there.
  for (int w = 0; w < num_envs_; ++w)
    if (batch_->world(w).step() == 0) metrics_[w].Begin(batch_->world(w), episodes_[w]);
}

}  // namespace swarm::python
