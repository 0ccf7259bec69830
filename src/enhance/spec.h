// Parsing of enhancer spec strings (see enhancer.h):
//   SPEC      = METHOD ("+" MODIFIER)*
//   METHOD    = NAME [":" ARG ("," ARG)*]
//   MODIFIER  = "denoise=" KIND ("," ARG)*
//   ARG       = VALUE | KEY "=" VALUE
// A value given without a key fills the method's positional parameters in order
// ("gamma:2" is "gamma:g=2"). Only "+denoise=" starts a modifier, so a path may contain '+'.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace darkslam::enhance {

struct SpecPart {
  std::string name;                                         // "gamma", "bilateral"
  std::vector<std::string> positional;                      // values given without a key
  std::vector<std::pair<std::string, std::string>> named;   // key=value, in order
};

struct ParsedSpec {
  std::string text;                 // the whole spec, for messages
  SpecPart method;
  std::vector<SpecPart> denoisers;  // in the order given
};

// Throws darkslam::Error for an empty spec, an empty name, key or value, or a malformed modifier.
ParsedSpec parse_spec(const std::string& spec);

// Reads the parameters of one part with validation; finish() rejects what was not read.
// Every error names the spec and the parameter and says what was expected.
class ParamReader {
 public:
  // `positional_keys` name the positional values in order ("g" for gamma).
  ParamReader(const SpecPart& part, std::string spec_text, std::vector<std::string> positional_keys = {});

  bool has(const std::string& key) const;
  std::string text(const std::string& key, const std::string& fallback);
  // Required text parameter (e.g. onnx's path).
  std::string required_text(const std::string& key);
  double number(const std::string& key, double fallback, double min, double max);
  int integer(const std::string& key, int fallback, int min, int max);
  std::string choice(const std::string& key, const std::string& fallback, const std::vector<std::string>& choices);
  // Error for any parameter that was given but not read (unknown to this method).
  void finish() const;

 private:
  const std::string* find(const std::string& key);
  [[noreturn]] void fail_param(const std::string& key, const std::string& value, const std::string& expected) const;

  std::string name_;
  std::string spec_;
  std::vector<std::pair<std::string, std::string>> values_;
  std::vector<bool> used_;
  std::vector<std::string> known_;  // keys asked for, for the unknown-parameter message
};

// Shortest text that parses back to the same double ("2", "0.5", "1e-05").
std::string format_number(double value);

}  // namespace darkslam::enhance
