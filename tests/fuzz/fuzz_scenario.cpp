// libFuzzer target: the input bytes are a scenario TOML for load_scenario_string. Loading must return or throw
// InputError; any other exception, a crash or a sanitizer report is a finding. A scenario that loads must also
// survive its documented round trip (loader.hpp): to_resolved_toml loads back without error and resolves to the
// same text. Leading lines "#set dotted.key=value" (TOML comments, so seeds stay valid scenarios) are also passed
// as --set overrides. The scenario is named as if it were tests/fuzz/corpus_csv/fuzz.toml, so that
// `[insertion] file = "particles_4.csv"` finds a real insertion file.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "scenario/loader.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_scenario: %s\n%s\n", what, detail.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string source = std::string(SEDEM_SOURCE_DIR) + "/tests/fuzz/corpus_csv/fuzz.toml";
  const std::string_view text(reinterpret_cast<const char*>(data), size);

  std::vector<std::string> overrides;
  for (std::string_view rest = text; rest.starts_with("#set ");) {
    const auto eol = rest.find('\n');
    overrides.emplace_back(rest.substr(5, eol == std::string_view::npos ? std::string_view::npos : eol - 5));
    rest = eol == std::string_view::npos ? std::string_view{} : rest.substr(eol + 1);
  }

  sedem::LoadResult first;
  try {
    first = sedem::load_scenario_string(text, source, overrides);
  } catch (const sedem::InputError&) {
    return 0;  // the expected way to reject input
  } catch (const std::exception& e) {
    finding("load_scenario_string threw an exception other than InputError:", e.what());
  }

  const std::string resolved = sedem::to_resolved_toml(first.scenario);
  std::string again;
  try {
    again = sedem::to_resolved_toml(sedem::load_scenario_string(resolved, source).scenario);
  } catch (const std::exception& e) {
    finding("the resolved TOML of a loaded scenario does not load back:", resolved + "\n--- error:\n" + e.what());
  }
  if (again != resolved) finding("the resolved TOML changes when loaded back:", resolved + "\n--- became:\n" + again);
  return 0;
}
