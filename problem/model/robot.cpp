#include "problem/model/robot.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "problem/common/text.hpp"
#include "problem/common/toml_reader.hpp"

namespace tb {

namespace {

struct Field {
  const char* name;
  double RobotParams::*member;
  enum Kind { kPositive, kNonNegative, kAny, kNegative } kind;
};

// The spec's keys (section 6), in the spec's order, with the check each must pass.
const Field kFields[] = {
    {"r_w", &RobotParams::r_w, Field::kPositive},   {"m_b", &RobotParams::m_b, Field::kPositive},
    {"c_bx", &RobotParams::c_bx, Field::kAny},      {"c_bz", &RobotParams::c_bz, Field::kAny},
    {"I_b", &RobotParams::I_b, Field::kNonNegative}, {"d_b", &RobotParams::d_b, Field::kPositive},
    {"p_r", &RobotParams::p_r, Field::kAny},        {"p_f", &RobotParams::p_f, Field::kAny},
    {"a3", &RobotParams::a3, Field::kNonNegative},   {"psi", &RobotParams::psi, Field::kAny},
    {"h1", &RobotParams::h1, Field::kPositive},     {"m1", &RobotParams::m1, Field::kPositive},
    {"c1", &RobotParams::c1, Field::kNonNegative},   {"I1", &RobotParams::I1, Field::kNonNegative},
    {"h2", &RobotParams::h2, Field::kPositive},     {"m2", &RobotParams::m2, Field::kPositive},
    {"c2", &RobotParams::c2, Field::kNonNegative},   {"I2", &RobotParams::I2, Field::kNonNegative},
    {"m_p", &RobotParams::m_p, Field::kNonNegative}, {"g", &RobotParams::g, Field::kPositive},
};

}  // namespace

const std::vector<std::string>& robot_param_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const Field& f : kFields) v.emplace_back(f.name);
    return v;
  }();
  return names;
}

double& robot_param(RobotParams& p, std::string_view name) {
  for (const Field& f : kFields)
    if (name == f.name) return p.*(f.member);
  throw std::invalid_argument("unknown robot parameter '" + std::string(name) + "'");
}

double robot_param(const RobotParams& p, std::string_view name) {
  return robot_param(const_cast<RobotParams&>(p), name);
}

RobotParams parse_robot(std::string_view toml_text, const std::string& source) {
  const toml::table tbl = parse_toml(toml_text, source);
  const TomlReader r(tbl, source);
  RobotParams p;
  p.name = std::filesystem::path(source).stem().string();
  std::set<std::string> known = {"name"};
  for (const Field& f : kFields) known.insert(f.name);
  r.only(known, "unknown key (expected one of the spec's symbols: r_w, m_b, ..., m_p, g)");
  if (r.has("name")) p.name = r.string("name");
  for (const Field& f : kFields) {
    if (std::string(f.name) == "g" && !r.has(f.name)) continue;  // default 9.81
    const double v = r.number(f.name);
    if (!std::isfinite(v)) r.fail(f.name, "must be finite");
    switch (f.kind) {
      case Field::kPositive:
        if (!(v > 0)) r.fail(f.name, "must be > 0 (got " + format_number(v) + ")");
        break;
      case Field::kNonNegative:
        if (!(v >= 0)) r.fail(f.name, "must be >= 0 (got " + format_number(v) + ")");
        break;
      default:
        break;
    }
    p.*(f.member) = v;
  }
  if (!(p.p_r < p.p_f)) r.fail("p_r", "rear caster must lie behind the front one (p_r < p_f)");
  if (!(p.c1 <= p.h1)) r.fail("c1", "link-1 CoM must lie on the link (c1 <= h1)");
  if (!(p.c2 <= p.h2)) r.fail("c2", "link-2 CoM must lie on the link (c2 <= h2)");
  return p;
}

RobotParams load_robot(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open robot file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_robot(ss.str(), path);
}

std::string source_dir() { return THROWBENCH_SOURCE_DIR; }

std::string resolve_robot_path(const std::string& name_or_path) {
  if (std::filesystem::is_regular_file(name_or_path)) return name_or_path;
  const std::string builtin = source_dir() + "/problem/robots/" + name_or_path + ".toml";
  if (std::filesystem::exists(builtin)) return builtin;
  std::string known;
  for (const std::string& n : robot_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument(name_or_path + ": no such robot file or built-in robot (built-in: " + known + ")");
}

std::vector<std::string> robot_names() { return toml_stems(source_dir() + "/problem/robots"); }

RobotParams paper_robot() { return load_robot(resolve_robot_path("paper-mm")); }

}  // namespace tb
