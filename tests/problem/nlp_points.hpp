// Points of a transcribed NLP at which the derivative tests evaluate, shared by the test files of problem/.
#pragma once

#include <Eigen/Core>
#include <random>

#include "problem/ocp/transcription.hpp"

namespace tb::test_points {

/// A point near the default guess, away from rest: configurations moved by up to 0.1, velocities up to 0.5,
/// inputs up to 20 % of their bounds (6 N m, 39 N m).
inline Eigen::VectorXd near_guess(const MultipleShootingNlp& nlp, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Eigen::VectorXd w(nlp.num_variables());
  nlp.initial_point(w);
  for (int i = 0; i <= nlp.num_intervals(); ++i) {
    for (int j = 0; j < 3; ++j) w(nlp.x_index(i) + j) += 0.1 * U(gen);
    for (int j = 3; j < 6; ++j) w(nlp.x_index(i) + j) += 0.5 * U(gen);
    if (i < nlp.num_intervals()) {
      w(nlp.u_index(i)) = 1.2 * U(gen);
      w(nlp.u_index(i) + 1) = 8.0 * U(gen);
      w(nlp.u_index(i) + 2) = 8.0 * U(gen);
    }
  }
  return w;
}

}  // namespace tb::test_points
