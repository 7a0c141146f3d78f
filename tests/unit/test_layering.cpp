// The architecture's rules (docs/ARCHITECTURE.md, "Rules"), checked on the sources: include directions, no friend,
// the MPI domain and the checkpoint working through the field lists, file sizes and opening comments, formulas once.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Source {
  std::string path;   // relative to src/, e.g. "integrate/system.cpp"
  std::string layer;  // its first folder, e.g. "integrate" ("parallel/ranks" for the domain over ranks)
  std::string text;
  std::vector<std::string> includes;  // the project's own includes ("core/box.hpp")
  std::size_t lines = 0;
};

std::vector<Source> sources() {
  const fs::path root = fs::path(SEDEM_SOURCE_DIR) / "src";
  std::vector<Source> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (!e.is_regular_file() || (e.path().extension() != ".cpp" && e.path().extension() != ".hpp")) continue;
    Source s;
    s.path = fs::relative(e.path(), root).generic_string();
    s.layer = s.path.substr(0, s.path.find('/'));
    if (s.path.starts_with("parallel/ranks/")) s.layer = "parallel/ranks";
    std::ifstream in(e.path());
    std::stringstream buffer;
    buffer << in.rdbuf();
    s.text = buffer.str();
    static const std::regex include(R"(#include\s+"([^"]+)\")");
    for (std::sregex_iterator it(s.text.begin(), s.text.end(), include), end; it != end; ++it)
      s.includes.push_back((*it)[1].str());
    std::istringstream lines(s.text);
    for (std::string line; std::getline(lines, line);) ++s.lines;
    out.push_back(std::move(s));
  }
  return out;
}

std::string layer_of(const std::string& include) {
  if (include.starts_with("parallel/ranks/")) return "parallel/ranks";
  return include.substr(0, include.find('/'));
}

TEST(Layering, IncludesPointDownwards) {
  // What each layer may include besides itself (rules 1 and 2). analysis/ sees core/ only; the engine's layers never
  // see scenario/, io/ or app/.
  const std::map<std::string, std::set<std::string>> allowed = {
      {"core", {}},
      {"parallel", {"core"}},
      {"neighbor", {"core", "parallel"}},
      {"physics", {"core", "parallel"}},
      {"analysis", {"core"}},
      {"walls", {"core", "physics", "analysis"}},
      {"integrate", {"core", "parallel", "neighbor", "physics", "walls", "analysis"}},
      {"parallel/ranks", {"core", "parallel", "neighbor", "physics", "integrate"}},
      {"scenario", {"core", "parallel", "neighbor", "physics", "walls", "integrate", "analysis", "io"}},
      {"io", {"core", "parallel", "neighbor", "physics", "walls", "integrate", "analysis"}},
      {"validation", {"core", "parallel", "neighbor", "physics", "walls", "integrate", "analysis", "scenario"}},
      {"app",
       {"core", "parallel", "neighbor", "physics", "walls", "integrate", "analysis", "scenario", "io", "validation",
        "parallel/ranks"}},
  };
  int files = 0;
  for (const Source& s : sources()) {
    ++files;
    ASSERT_TRUE(allowed.count(s.layer)) << s.path << ": a folder without a layer; add it to ARCHITECTURE.md and here";
    for (const std::string& inc : s.includes) {
      const std::string to = layer_of(inc);
      if (to == s.layer) continue;
      EXPECT_TRUE(allowed.at(s.layer).count(to))
          << "src/" << s.path << " includes \"" << inc << "\": " << s.layer << "/ must not include " << to << "/";
    }
  }
  EXPECT_GT(files, 40);
}

TEST(Layering, NoFriendAndTheRankDomainSeesOnlyTheState) {
  for (const Source& s : sources()) {
    EXPECT_EQ(s.text.find("friend "), std::string::npos) << "src/" << s.path << ": no friend (rule 3)";
    if (s.layer != "parallel/ranks") continue;
    for (const std::string& inc : s.includes) EXPECT_NE(inc, "integrate/system.hpp") << "src/" << s.path;
    std::istringstream lines(s.text);
    static const std::regex system(R"(\bSystem\b)");
    for (std::string line; std::getline(lines, line);) {
      const std::string code = line.substr(0, line.find("//"));
      EXPECT_FALSE(std::regex_search(code, system))
          << "src/" << s.path << ": works on the State, not a System: " << line;
    }
  }
}

TEST(Layering, CheckpointsAndMigrationIterateTheFieldLists) {
  // Rule 3: the history fields are named in physics/contact (the law, the history and its field list) and used by
  // the force pass; the particle fields are listed once in core/particles.hpp. The checkpoint (both readers) and the
  // MPI domain name neither: they iterate for_each_field. io/checkpoint_fields.cpp gives each name its unit for the
  // checkpoint's attributes (and throws on a name it lacks), so it is the one file that may name them.
  const std::regex history_field(R"(\b(xi_[xyz]|unloading)\b)"), particle_member(R"(&Particles::)");
  for (const Source& s : sources()) {
    if (s.layer != "parallel/ranks" && s.path != "io/checkpoint.cpp" && s.path != "io/checkpoint_legacy.cpp") continue;
    EXPECT_FALSE(std::regex_search(s.text, history_field)) << "src/" << s.path << " names a history field";
    EXPECT_FALSE(std::regex_search(s.text, particle_member)) << "src/" << s.path << " names a particle field";
  }
}

TEST(Layering, HotPathsKeepTheirShape) {
  // Rule 4: no virtual call, std::function or container lookup in the force kernel, the law or the plane geometry.
  for (const Source& s : sources()) {
    std::string text = s.text;
    if (s.path == "integrate/force_pass.cpp") {  // the pass and the piston sums (the visitors live elsewhere)
      const auto begin = text.find("PassMaxima ForcePass::compute(");
      ASSERT_NE(begin, std::string::npos);
      text = text.substr(begin);
    } else if (s.path != "physics/contact/contact_law.hpp" && s.path != "walls/planes.hpp" &&
               s.path != "physics/contact/contact_batch.cpp" && s.path != "physics/contact/material_tables.hpp" &&
               s.path != "physics/contact/rolling_resistance.hpp" && s.path != "integrate/force_pass_rotation.cpp") {
      continue;
    }
    for (const char* banned : {"virtual", "std::function", "std::map", "unordered_map", ".find(", ".at("})
      EXPECT_EQ(text.find(banned), std::string::npos) << "src/" << s.path << " uses " << banned << " in a kernel";
  }
}

TEST(Layering, FilesAreSmallAndSayWhatLivesThere) {
  for (const Source& s : sources()) {
    EXPECT_LE(s.lines, 500u) << "src/" << s.path << " has " << s.lines << " lines (rule 5: at most 500)";
    EXPECT_TRUE(s.text.starts_with("// ")) << "src/" << s.path << " must open with a comment saying what lives there";
  }
}

TEST(Layering, EachFormulaOnce) {
  // Rule 6: the constants that mark a formula appear in one file each.
  const std::map<std::string, std::string> home = {
      {"2.9432", "physics/contact/effective.hpp"},          // Hertz contact time
      {"37.5", "physics/body/drag.hpp"},                    // Kozeny–Carman
      {"/ (4 * kPi * r * r)", "analysis/diagnostics.cpp"},  // the paper's layer pressure p_i
  };
  std::map<std::string, int> found;
  for (const Source& s : sources()) {
    std::istringstream lines(s.text);
    for (std::string line; std::getline(lines, line);)
      for (const auto& [mark, file] : home) {
        const auto at = line.find(mark);
        if (at == std::string::npos || line.substr(0, at).find("//") != std::string::npos) continue;  // a comment
        ++found[mark];
        EXPECT_EQ(s.path, file) << "src/" << s.path << " writes the formula marked by " << mark << " again";
      }
  }
  for (const auto& [mark, file] : home) EXPECT_EQ(found[mark], 1) << mark << " in src/" << file;
}

}  // namespace
