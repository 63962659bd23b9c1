// Options structs validate themselves (`std::string Validate() const`, empty
// if valid, else a message that starts with the field's name). Every
// algorithm entry point calls RequireValid, so a bad option passed from C++
// throws std::invalid_argument naming the struct and the field.
#pragma once

#include <stdexcept>
#include <string>

namespace procamsim {

template <class Options>
void RequireValid(const Options& options, const char* struct_name) {
  const std::string why = options.Validate();
  if (!why.empty()) throw std::invalid_argument(std::string(struct_name) + ": " + why);
}

}  // namespace procamsim
