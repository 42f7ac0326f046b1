// Shared by the scenario load tests (test_scenario.cpp, test_scenario_bounds.cpp): the error a
// scenario JSON gets at load, and the check of a table of bad values, each of which must be refused
// with a message that names the file and holds the row's substrings (key, value, what was expected).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "drn/data/errors.hpp"
#include "drn/sim/scenario.hpp"

namespace drn::sim::test {

/// The message of the InputError that loading `j` as `file` throws ("" if it loads).
inline std::string scenario_load_error(const nlohmann::json& j, const std::string& file) {
  try {
    scenario_from_json(j, file);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

/// One bad value: how to edit the default scenario, and what the refusal must say.
struct RefusedRow {
  const char* what;
  std::function<void(nlohmann::json&)> edit;
  std::vector<std::string> said;  // substrings the message must hold (besides the file name)
};

/// Every row, applied to the default scenario on its own, is refused naming `file` and its substrings.
inline void expect_rows_refused(const std::vector<RefusedRow>& rows, const std::string& file) {
  for (const RefusedRow& row : rows) {
    nlohmann::json j = to_json(Scenario{});
    row.edit(j);
    const std::string e = scenario_load_error(j, file);
    if (e.empty()) {
      ADD_FAILURE() << row.what << ": accepted";
      continue;
    }
    EXPECT_NE(e.find(file), std::string::npos) << row.what << ": " << e;
    for (const std::string& part : row.said) EXPECT_NE(e.find(part), std::string::npos) << row.what << ": " << e;
  }
}

}  // namespace drn::sim::test
