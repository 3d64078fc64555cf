#pragma once
// Job ids on the command line: decimal digits, >= 1.  CLI11 alone would read "-1" as
// 2^64 - 1 and "0" as a valid id, while 0 means "no job given" internally.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <string>

namespace trajlut::cli {

inline CLI::Validator job_id_check() {
  return CLI::Validator(
      [](const std::string& text) -> std::string {
        const bool digits = !text.empty() && text.size() <= 19 &&
                            std::all_of(text.begin(), text.end(),
                                        [](unsigned char c) { return std::isdigit(c) != 0; });
        if (!digits || std::stoull(text) == 0) {
          return "job id '" + text + "': expected a positive integer (see trajlut status)";
        }
        return "";
      },
      "JOB_ID");
}

}  // namespace trajlut::cli
