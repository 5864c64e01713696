#pragma once
// The argument list of one pipeline step, `key=value` and bare words separated
// by commas, with typed getters whose errors name the step and the argument.
#include <optional>
#include <string>
#include <vector>

namespace multiscope::filter {

class StepArgs {
 public:
  // where: how errors name the step, e.g. "open (step 3)". text: what follows
  // the ':'. list_keys: keys whose values are lists that may hold commas
  // (`at=10,20;30,40`): bare words after such a key continue its value.
  StepArgs(std::string where, const std::string& text, const std::vector<std::string>& list_keys = {});

  const std::string& where() const { return where_; }
  const std::vector<std::string>& words() const { return words_; }
  bool has(const std::string& key) const;

  // The value of `key`, or the default when absent; range-checked (inclusive).
  double number(const std::string& key, double def, double lo, double hi) const;
  int integer(const std::string& key, int def, int lo, int hi) const;
  std::optional<std::string> text(const std::string& key) const;
  // One of `choices`, or the default when absent.
  std::string choice(const std::string& key, const std::string& def, const std::vector<std::string>& choices) const;

  // Parses a value as the getters do; `arg` names it in errors.
  double parse_number(const std::string& arg, const std::string& value) const;
  int parse_integer(const std::string& arg, const std::string& value) const;

  // Throws for any key not in `known` (words are checked by the step).
  void check_known(const std::vector<std::string>& known) const;
  [[noreturn]] void fail(const std::string& arg, const std::string& what) const;

 private:
  std::string where_;
  std::vector<std::pair<std::string, std::string>> values_;
  std::vector<std::string> words_;
};

// Trims ASCII blanks at both ends.
std::string trim(const std::string& s);
// Splits on `sep`, trimming each piece (empty pieces kept).
std::vector<std::string> split(const std::string& s, char sep);

}  // namespace multiscope::filter
