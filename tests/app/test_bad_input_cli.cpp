// The bad-input corpus through the command line: for every tests/bad_input/*.toml, `sedem run` exits with status 2,
// prints the file's `# expect:` text on stderr, creates neither its --output directory nor anything in the working
// directory or beside the scenario; `sedem check` exits with status 2 and the same text.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {
namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Result {
  int status;
  std::string out, err;
};

// Runs `sedem args` in the working directory `cwd`, capturing stdout and stderr apart.
Result sedem(const fs::path& cwd, const std::string& args, const fs::path& logs) {
  const fs::path out = logs / "stdout.log", err = logs / "stderr.log";
  const std::string cmd = "cd '" + cwd.string() + "' && '" + SEDEM_BINARY + "' " + args + " > '" + out.string() +
                          "' 2> '" + err.string() + "'";
  const int rc = std::system(cmd.c_str());
  Result r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, read(out), read(err)};
  fs::remove(out);
  fs::remove(err);
  return r;
}

// Every path under dir (relative), with its size, so that a new, removed or rewritten file shows.
std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    std::string name = fs::relative(e.path(), dir).string();
    if (e.is_regular_file())
      name.append(" ").append(std::to_string(e.file_size()));
    else
      name.append("/");
    names.insert(std::move(name));
  }
  return names;
}

TEST(BadInputCli, RunAndCheckExitTwoWithTheExpectedMessageAndWriteNothing) {
  const fs::path corpus = fs::path(SEDEM_SOURCE_DIR) / "tests" / "bad_input";
  const fs::path tmp = fs::temp_directory_path() / ("sedem_bad_input_cli_" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp / "cwd");
  fs::create_directories(tmp / "logs");

  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(corpus))
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 30u);

  const auto before = listing(corpus);
  const std::string tag = "# expect: ";
  int index = 0;
  for (const auto& file : files) {
    SCOPED_TRACE(file.filename().string());
    std::ifstream in(file);
    std::string first;
    std::getline(in, first);
    ASSERT_EQ(first.rfind(tag, 0), 0u);
    const std::string text = first.substr(tag.size());
    const std::string expected = text.front() == ':' ? file.filename().string() + text : text;
    const fs::path out = tmp / ("out_" + std::to_string(index++));
    ASSERT_FALSE(fs::exists(out));

    const auto r =
        sedem(tmp / "cwd", "run '" + file.string() + "' --output '" + out.string() + "' --quiet", tmp / "logs");
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << "expected on stderr: " << expected << "\ngot:\n" << r.err;
    EXPECT_FALSE(fs::exists(out)) << "the output directory was created";
    EXPECT_TRUE(fs::is_empty(tmp / "cwd")) << "something was written in the working directory";
    fs::remove_all(tmp / "cwd");
    fs::create_directories(tmp / "cwd");

    const auto c = sedem(tmp / "cwd", "check '" + file.string() + "'", tmp / "logs");
    EXPECT_EQ(c.status, 2) << c.out << c.err;
    EXPECT_NE(c.err.find(expected), std::string::npos) << "expected on stderr: " << expected << "\ngot:\n" << c.err;
    EXPECT_TRUE(fs::is_empty(tmp / "cwd")) << "check wrote in the working directory";
  }
  EXPECT_EQ(listing(corpus), before) << "files were written, removed or changed in tests/bad_input";
  fs::remove_all(tmp);
}

}  // namespace
