// Bad-input corpus: each tests/bad_input/NN_name.toml opens with `# expect: <text>`, and loading it must throw an
// InputError containing "<file name><text>" (so the text starts with ":line:column: " where there is a position).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.hpp"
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
  for (const auto& file : files) {
    SCOPED_TRACE(file.filename().string());
    std::ifstream in(file);
    std::string first;
    std::getline(in, first);
    ASSERT_EQ(first.rfind(tag, 0), 0u) << "the first line must be '" << tag << "<expected text>'";
    const std::string expected = file.filename().string() + first.substr(tag.size());
    ASSERT_GT(expected.size(), file.filename().string().size() + 5);
    try {
      load_scenario(file.string());
      ADD_FAILURE() << "no InputError; expected: " << expected;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << "expected: " << expected << "\ngot:\n"
                                                                         << e.what();
    }
  }
}

}  // namespace
}  // namespace sedem
