// Small text facts every layer shares: how a number is written, which built-in files a folder holds.
#pragma once

#include <string>
#include <vector>

namespace tb {

/// The shortest text that reads back as v (std::to_chars' round trip: 13, 0.004, 1e-06), "nan", "inf",
/// "-inf": how every CSV, option and message of the project writes a number.
std::string format_number(double v);

/// The stems of the .toml files in `folder`, sorted (the built-in robots, scenarios, matrices); empty when
/// the folder cannot be read.
std::vector<std::string> toml_stems(const std::string& folder);

}  // namespace tb
