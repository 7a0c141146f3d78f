// Error types: InputError for user-facing problems (exit status 2), RuntimeError for run-time faults.
#pragma once
#include <stdexcept>
#include <string>
#include <vector>

namespace sedem {

// One or more problems with user input. Each message already names file:line:column, key, value and range.
class InputError : public std::runtime_error {
 public:
  explicit InputError(std::vector<std::string> messages)
      : std::runtime_error(join(messages)), messages_(std::move(messages)) {}
  explicit InputError(const std::string& message) : InputError(std::vector<std::string>{message}) {}
  const std::vector<std::string>& messages() const { return messages_; }

 private:
  static std::string join(const std::vector<std::string>& m) {
    std::string s;
    for (const auto& line : m) s += (s.empty() ? "" : "\n") + line;
    return s;
  }
  std::vector<std::string> messages_;
};

// A fault during a run (numerical blow-up, unwritable output).
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace sedem
