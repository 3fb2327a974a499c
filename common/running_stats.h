// Running mean and variance per feature (Welford, with Chan's merge for batches): the
// observation normaliser whose statistics travel with the policy weights.
#pragma once

#include <cmath>
#include <span>
#include <utility>
#include <vector>

namespace swarm {

class RunningStats {
 public:
  explicit RunningStats(int size = 0) : mean_(size, 0.0), m2_(size, 0.0) {}

  int size() const { return static_cast<int>(mean_.size()); }
  void Set(double count, std::vector<double> mean, std::vector<double> m2) {
    count_ = count, mean_ = std::move(mean), m2_ = std::move(m2);
  }

  // Adds `rows` samples stored row after row (each `size()` floats).
  void Add(std::span<const float> samples, int rows) {
    const int n = size();
    for (int r = 0; r < rows; ++r) {
      count_ += 1;
      const float* x = &samples[static_cast<size_t>(r) * n];
      for (int k = 0; k < n; ++k) {
        const double d = x[k] - mean_[k];
        mean_[k] += d / count_;
        m2_[k] += d * (x[k] - mean_[k]);
      }
    }
  }

  double Variance(int k) const { return count_ > 1 ? m2_[k] / count_ : 1.0; }

  // The normaliser as actors apply it: mean and 1 / sqrt(var + 1e-8), as floats.
  void Normalizer(std::vector<float>* mean, std::vector<float>* inv_std) const {
    mean->resize(size());
    inv_std->resize(size());
    for (int k = 0; k < size(); ++k) {
      (*mean)[k] = static_cast<float>(mean_[k]);
      (*inv_std)[k] = static_cast<float>(1.0 / std::sqrt(Variance(k) + 1e-8));
    }
  }

  // To and from a checkpoint's ObservationStats; Load is false when the size differs.
  template <class Proto>
  void Save(Proto* p) const {
    p->set_count(count_);
    *p->mutable_mean() = {mean_.begin(), mean_.end()};
    *p->mutable_m2() = {m2_.begin(), m2_.end()};
  }
  template <class Proto>
  bool Load(const Proto& p) {
    if (p.mean_size() != size() || p.m2_size() != size()) return false;
    Set(p.count(), {p.mean().begin(), p.mean().end()}, {p.m2().begin(), p.m2().end()});
    return true;
  }

 private:
  double count_ = 0;
  std::vector<double> mean_, m2_;
};

}  // namespace swarm
