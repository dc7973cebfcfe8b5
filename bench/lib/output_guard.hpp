// Earlier results are never overwritten or deleted by accident: an output (a run folder, a suite folder, a
// max-range CSV) that already holds something is refused, naming it, unless the command was told to replace
// it (--force; a suite also continues a folder with --resume).
#pragma once

#include <string>
#include <vector>

namespace tb {

/// Throws std::invalid_argument("<option>: <path> already holds <entry> (<advice>)") when `path` is a file
/// that is not empty, or a folder holding an entry other than the `ignored` names (an ignored file may hold
/// anything, an ignored folder must be empty). Nothing there, an empty file or an empty folder pass.
void refuse_earlier_results(const std::string& path, const std::string& option, const std::string& advice,
                            const std::vector<std::string>& ignored = {});

/// Throws std::invalid_argument("<option>: <path> is a file, not a folder") when `path` exists and is not a
/// folder (or the other way round with want_folder = false).
void require_kind(const std::string& path, bool want_folder, const std::string& option);

/// Removes the entries of folder `dir` that are named (files or whole folders); the others stay. Throws
/// std::runtime_error naming the entry and the OS's reason when one cannot be removed.
void remove_entries(const std::string& dir, const std::vector<std::string>& names);

}  // namespace tb
