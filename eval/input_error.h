// Bad user input (scenario typos, wrong types, out-of-range values, missing or
// corrupt files). The CLI prints what() as one line and exits with code 2.
#pragma once

#include <stdexcept>
#include <string>

namespace procamsim {

struct InputError : std::runtime_error {
  // `where` is "file:line:column" (1-based) or just a file name.
  // what() reads like a compiler diagnostic: "file:line:col: error: message".
  InputError(const std::string& where, const std::string& message)
      : std::runtime_error(where + ": error: " + message), where(where), message(message) {}
  // Its parts, for a message that quotes it inside another ("point 3: <where>: <message>").
  std::string where, message;
};

}  // namespace procamsim
