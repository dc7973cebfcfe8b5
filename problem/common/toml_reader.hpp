// The TOML reading every input file shares (robot files, scenarios, suite matrices): one parse and one
// set of checks, each error reading "<file>: <key>: <reason>".
#pragma once

#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

namespace tb {

/// Throws std::invalid_argument("<source>: <key>: <reason>").
[[noreturn]] void toml_error(const std::string& source, const std::string& key, const std::string& reason);

/// Parses TOML text; throws std::invalid_argument("<source>:<line>: TOML syntax error: <description>").
toml::table parse_toml(std::string_view text, const std::string& source);

/// Reads the keys of one table of a file, naming each as "<prefix><key>" in errors (e.g. "bounds.u_max").
/// The table is borrowed: it must outlive the reader. Every typed read of an absent key throws
/// "<source>: <prefix><key>: missing"; a wrong type throws the reason stated at the read.
class TomlReader {
 public:
  TomlReader(const toml::table& table, std::string source, std::string prefix = "");

  const toml::table& table() const { return table_; }
  const std::string& source() const { return source_; }
  /// Throws std::invalid_argument("<source>: <prefix><key>: <reason>").
  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;

  /// Every key of the table must be one of `allowed`, else "unknown key (expected one of: <allowed>)"
  /// (the first unknown key in the table's order, `allowed` listed sorted).
  void only(const std::set<std::string>& allowed) const;
  /// Same, with the reason given for an unknown key.
  void only(const std::set<std::string>& allowed, const std::string& reason) const;

  bool has(const std::string& key) const;
  const toml::node& node(const std::string& key) const;

  /// An integer or a float ("must be a number"); inf and nan pass.
  double number(const std::string& key) const;
  /// `node` read as number() reads it, named `key` (for the entries of an array).
  double as_number(const toml::node& node, const std::string& key) const;
  /// A number that is neither nan ("must not be nan") nor infinite ("must be finite").
  double finite(const std::string& key) const;
  /// An integer ("must be an integer", or `reason`).
  long integer(const std::string& key, const std::string& reason = "must be an integer") const;
  /// true or false ("must be true or false").
  bool boolean(const std::string& key) const;
  /// A string ("must be a string", or `reason`).
  std::string string(const std::string& key, const std::string& reason = "must be a string") const;
  /// An array of exactly `size` numbers ("must be an array of <size> numbers"), inf allowed, nan not
  /// ("must not contain nan").
  std::vector<double> numbers(const std::string& key, std::size_t size) const;
  /// An array of numbers ("must be an array of numbers"; an entry that is none: "must be a number").
  std::vector<double> numbers(const std::string& key) const;
  /// A non-empty array of strings ("must be an array of strings", "must not be empty").
  std::vector<std::string> strings(const std::string& key) const;
  /// The sub-table `key` ("must be a table ([<prefix><key>])", or `reason`), its keys named
  /// "<prefix><key>.<subkey>".
  TomlReader table(const std::string& key) const;
  TomlReader table(const std::string& key, const std::string& reason) const;

 private:
  const toml::table& table_;
  std::string source_, prefix_;
};

}  // namespace tb
