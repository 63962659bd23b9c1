// The procamsim command line: run | render | regress | list.
// Exit codes: 0 ok, 1 regression, 2 bad input.
#pragma once

namespace procamsim {

int RunCli(int argc, const char* const* argv);

}  // namespace procamsim
