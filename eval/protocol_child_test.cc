#include "eval/protocol_child.h"

#include <filesystem>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>

#include "eval/input_error.h"

namespace procamsim {
namespace {

std::string Thrown(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// A round trip through /bin/cat (echoes its input), the timeout message naming the option in
// force, and the exit report.
TEST(ProtocolChildTest, RoundTripTimeoutAndExit) {
  const StderrFile file;
  const std::string err = file.path();
  // Unlinked at once: nothing named procamsim-external-* is left if procamsim is killed.
  EXPECT_EQ(err.rfind("/proc/self/fd/", 0), 0u) << err;
  {
    ProtocolChild cat({"/bin/cat"}, "s.yaml:2:3", err);
    cat.WriteLine({{"type", "ready"}, {"n", 7}}, 5);
    const nlohmann::json j = cat.ReadJson(5, "ready");
    EXPECT_EQ(j["n"], 7);
    const std::string bytes = "raw\nbytes\n";
    cat.Write(bytes.data(), bytes.size(), 5);
    EXPECT_EQ(cat.ReadLine(5), "raw");
    EXPECT_EQ(cat.ReadLine(5), "bytes");
    cat.SetContext("frame 3: ");
    cat.SetTimeoutOption("ready_timeout_s");
    const std::string e = Thrown([&] { cat.ReadLine(0.2); });
    EXPECT_NE(e.find("s.yaml:2:3: error: external detector '/bin/cat': frame 3: no answer within "
                     "0.2 s (the ready_timeout_s option)"),
              std::string::npos)
        << e;
    cat.WriteLine({{"type", "other"}}, 5);
    EXPECT_NE(Thrown([&] { cat.ReadJson(5, "ready"); }).find("expected a \"ready\" message"),
              std::string::npos);
    EXPECT_EQ(cat.Close(5), "");  // EOF on its stdin: cat exits 0
  }
  {
    // An answer nested deeper than any message is refused before it is parsed.
    ProtocolChild deep({"/bin/sh", "-c",
                        "head -c 100000 /dev/zero | tr '\\0' '['; "
                        "head -c 100000 /dev/zero | tr '\\0' ']'; echo; sleep 5"},
                       "s.yaml:1:1", err);
    const std::string e = Thrown([&] { deep.ReadJson(5, "ready"); });
    EXPECT_NE(e.find("printed JSON nested more than 64 deep"), std::string::npos) << e;
  }
  {
    // A flat answer of 100000 values: refused before its tree is built.
    ProtocolChild wide({"/bin/sh", "-c",
                        "printf '{\"junk\": ['; head -c 100000 /dev/zero | tr '\\0' '1' | "
                        "sed 's/1/0,/g'; echo '0]}'; sleep 5"},
                       "s.yaml:1:1", err);
    const std::string e = Thrown([&] { wide.ReadJson(5, "ready"); });
    EXPECT_NE(e.find("printed JSON of more than 65536 values"), std::string::npos) << e;
  }
  {
    ProtocolChild sh({"/bin/sh", "-c", "echo broken >&2; exit 3"}, "s.yaml:1:1", err);
    const std::string e = Thrown([&] { sh.ReadLine(5); });
    EXPECT_NE(e.find("exited with status 3"), std::string::npos) << e;
    EXPECT_NE(e.find("its stderr ends: 'broken'"), std::string::npos) << e;
  }
}

TEST(ProtocolChildTest, ValidateCommandAndPrintable) {
  EXPECT_EQ(ValidateCommand({"prog", "arg"}), "");
  EXPECT_NE(ValidateCommand({}), "");
  EXPECT_NE(ValidateCommand({""}), "");
  EXPECT_NE(ValidateCommand({std::string("a\0b", 3)}).find("NUL"), std::string::npos);
  EXPECT_NE(ValidateCommand({std::string(5000, 'a')}).find("4096"), std::string::npos);
  EXPECT_NE(ValidateCommand(std::vector<std::string>(300, "a")).find("256"), std::string::npos);
  EXPECT_EQ(Printable("ok\x1b[31m\xff"), "ok?[31m?");
  EXPECT_EQ(Joined({"a", "b c"}), "a b c");
}

}  // namespace
}  // namespace procamsim
