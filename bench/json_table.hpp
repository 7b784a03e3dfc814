// The benchmarks' JSON tables (--out, under bench/results/ by default, which a clean clone
// does not have): the directory is made and the file tried before any measurement, so that
// a path that cannot be written fails at once, not after minutes of rounds; the table is
// written whole at the end, under a temporary name renamed into place.
#pragma once

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <phongcl/error.hpp>
#include <string>
#include <system_error>

namespace phongcl::bench {

inline void prepare_json_table(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  std::error_code error;
  if (!parent.empty()) std::filesystem::create_directories(parent, error);
  if (error) throw Error(path + ": cannot make its directory (" + error.message() + ")");
  const std::string trial = path + ".tmp";
  if (!std::ofstream(trial)) throw Error(path + ": cannot write the JSON table there");
  std::filesystem::remove(trial, error);
}

inline void write_json_table(const std::string& path, const nlohmann::json& table) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream file(temporary);
    file << table.dump(2) << "\n";
    if (!file) throw Error(path + ": cannot write the JSON table");
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) throw Error(path + ": cannot write the JSON table (" + error.message() + ")");
}

}  // namespace phongcl::bench
