// The filter of the sqp backend's line search (Waechter & Biegler 2006): pairs (theta, f) that a trial
// point must improve on in theta or in f.
#pragma once

#include <utility>
#include <vector>

namespace tb::sqp {

/// The filter of (theta, f) pairs; the margins (1 - gamma_theta) theta, f - gamma_phi theta are applied by the caller.
class Filter {
 public:
  /// Whether (theta, f) is not dominated by an entry.
  bool acceptable(double theta, double f) const {
    for (const auto& e : entries_)
      if (theta >= e.first && f >= e.second) return false;
    return true;
  }
  /// Adds (theta, f) and drops the entries it dominates.
  void add(double theta, double f) {
    std::erase_if(entries_, [&](const auto& e) { return e.first >= theta && e.second >= f; });
    entries_.emplace_back(theta, f);
  }

 private:
  std::vector<std::pair<double, double>> entries_;
};

}  // namespace tb::sqp
