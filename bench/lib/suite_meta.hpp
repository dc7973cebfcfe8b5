// meta.json of a suite folder: where and with what the numbers were measured.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "bench/lib/suite_matrix.hpp"

namespace tb::suite {

/// CPU model, logical cores, load averages at the start, OS (uname and /etc/os-release), compiler and
/// build type, library versions (compiled-in headers and the installed Debian packages), git commit (and
/// whether the tree was dirty), UTC date, the command line and the matrix (its file, text and parsed form).
nlohmann::json collect_meta(const Matrix& matrix, const std::string& command_line);

/// The BLAS library this process uses: the file that defines dgemm_ (dladdr), its real path through
/// /etc/alternatives, and which implementation that is (reference BLAS, OpenBLAS, ...); "unknown" without one.
std::string blas_library();

/// meta.json's `backends`: for each backend of the matrix, the solver and its version, its linear solver, the
/// BLAS it uses, the Hessian modes its runs use, its options as given and every setting that differs from the
/// solver's own default (for each tolerance and Hessian mode of its runs: values joined by " | ").
nlohmann::json backend_settings(const Matrix& matrix);

/// The current UTC time as meta.json writes it, e.g. 2026-12-18T15:04:05Z.
std::string utc_date();

/// Output of a shell command (its first line, trimmed; or every line), "" when it cannot run.
std::string command_output(const std::string& command, bool all_lines = false);

}  // namespace tb::suite
