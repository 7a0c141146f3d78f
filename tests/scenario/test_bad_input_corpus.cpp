// Bad-input corpus: each tests/bad_input/NN_name.toml opens with `# expect: <text>`, and loading it, building its
// particles, its sanity checks (app/check.hpp) and its System must throw an InputError containing the expected text. Text that starts with ':' follows the
// scenario's file name ("<file name>:line:column: ..."); other text is matched as given, e.g.
// "csv/bad_radius.csv:3: ..." for errors in an insertion CSV (tests/bad_input/csv/), which name that file.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "app/check.hpp"
#include "core/error.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"

namespace sedem {
namespace {

namespace fs = std::filesystem;

TEST(BadInputCorpus, EveryFileFailsWithItsExpectedMessage) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(fs::path(SEDEM_SOURCE_DIR) / "tests" / "bad_input"))
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 30u);
  const std::string tag = "# expect: ";
  std::set<std::string> seen;
  for (const auto& file : files) {
    SCOPED_TRACE(file.filename().string());
    std::ifstream in(file);
    std::string first;
    std::getline(in, first);
    ASSERT_EQ(first.rfind(tag, 0), 0u) << "the first line must be '" << tag << "<expected text>'";
    const std::string text = first.substr(tag.size());
    ASSERT_GT(text.size(), 5u);
    EXPECT_TRUE(seen.insert(text).second) << "another file already expects: " << text;
    const std::string expected = text.front() == ':' ? file.filename().string() + text : text;
    // Errors in the scenario come from the loader; errors in an insertion file's rows from build_particles.
    try {
      const Scenario scenario = load_scenario(file.string()).scenario;
      Particles particles = build_particles(scenario);
      app::sanity_warnings(scenario, particles);
      build_system(scenario, std::move(particles));
      ADD_FAILURE() << "no InputError; expected: " << expected;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << "expected: " << expected << "\ngot:\n"
                                                                         << e.what();
    }
  }
}

}  // namespace
}  // namespace sedem
