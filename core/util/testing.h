// Test helpers shared by the unit tests (gtest only; not part of the library).
#pragma once

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace procamsim {

// `f` throws std::invalid_argument whose message names `field` (an options
// struct's RequireValid: a bad option passed from C++).
template <class F>
void ExpectThrowsNaming(F f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "no throw for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

}  // namespace procamsim
