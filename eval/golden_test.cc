#include "eval/golden.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "eval/input_error.h"

namespace procamsim {
namespace {

Golden MakeGolden() {
  Golden g;
  g.scenario = "s";
  g.metrics["err_mm"] = {2.0, 0.3, "lower"};
  g.metrics["rate"] = {0.9, 0.02, "higher"};
  g.metrics["bias"] = {0.0, 0.1, "either"};
  return g;
}

std::map<std::string, std::string> VerdictsOf(const std::vector<Verdict>& vs) {
  std::map<std::string, std::string> m;
  for (const auto& v : vs) m[v.metric] = v.verdict;
  return m;
}

TEST(GoldenTest, DirectionAwareVerdicts) {
  const Golden g = MakeGolden();
  auto v = VerdictsOf(Compare(g, {{"err_mm", 2.29}, {"rate", 0.881}, {"bias", -0.1}}));
  EXPECT_EQ(v["err_mm"], "ok");
  EXPECT_EQ(v["rate"], "ok");
  EXPECT_EQ(v["bias"], "ok");
  v = VerdictsOf(Compare(g, {{"err_mm", 2.31}, {"rate", 0.95}, {"bias", 0.11}}));
  EXPECT_EQ(v["err_mm"], "REGRESSED");
  EXPECT_EQ(v["rate"], "improved");
  EXPECT_EQ(v["bias"], "REGRESSED");
  v = VerdictsOf(Compare(g, {{"err_mm", 1.0}, {"rate", 0.85}}));
  EXPECT_EQ(v["err_mm"], "improved");
  EXPECT_EQ(v["rate"], "REGRESSED");
  EXPECT_EQ(v["bias"], "MISSING");
}

TEST(GoldenTest, JunitCountsFailures) {
  const auto vs = Compare(MakeGolden(), {{"err_mm", 9.0}, {"rate", 0.9}, {"bias", 0}});
  const std::string xml = JunitXml(vs, {{"s", 1.5}});
  EXPECT_NE(xml.find("<testsuites name=\"procamsim regress\" tests=\"3\" failures=\"1\">"),
            std::string::npos);
  EXPECT_NE(xml.find("<testcase classname=\"s\" name=\"err_mm\">"), std::string::npos);
  EXPECT_NE(xml.find("<failure message=\"REGRESSED: golden 2, got 9, tolerance 0.3\"/>"),
            std::string::npos);
  EXPECT_NE(xml.find("<testcase classname=\"s\" name=\"rate\"/>"), std::string::npos);
  const std::string table = FormatVerdictTable(vs);
  EXPECT_NE(table.find("s/err_mm"), std::string::npos);
  EXPECT_NE(table.find("REGRESSED"), std::string::npos);
}

TEST(GoldenTest, LoadValidatesShape) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "procamsim_golden_test.json").string();
  std::ofstream(path)
      << R"({"scenario": "s", "metrics": {"a": {"value": 1.5, "tol_abs": 0.1, "better": "lower"}}})";
  const Golden g = LoadGolden(path);
  EXPECT_EQ(g.scenario, "s");
  EXPECT_EQ(g.metrics.at("a").value, 1.5);
  EXPECT_EQ(g.metrics.at("a").better, "lower");
  std::ofstream(path)
      << R"({"scenario": "s", "metrics": {"a": {"value": 1.5, "tol_abs": 0.1, "better": "smaller"}}})";
  EXPECT_THROW(LoadGolden(path), InputError);
  std::ofstream(path) << R"({"scenario": "s", "metrics": {"a": {"value": 1.5}}})";
  EXPECT_THROW(LoadGolden(path), InputError);
  std::ofstream(path) << "{not json";
  EXPECT_THROW(LoadGolden(path), InputError);
  std::filesystem::remove(path);
}

TEST(GoldenTest, DuplicateKeysAndEmptyGoldensAreRefused) {
  const std::string path = ::testing::TempDir() + "/golden_test_dup.json";
  auto error_of = [&](const std::string& text) {
    std::ofstream(path) << text;
    try {
      LoadGolden(path);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(
      error_of(
          R"({"scenario": "s", "metrics": {"a": {"value": 1, "tol_abs": 1}, "a": {"value": 2, "tol_abs": 1}}})")
          .find("duplicate key 'a'"),
      std::string::npos);
  EXPECT_NE(
      error_of(
          R"({"scenario": "s", "scenario": "t", "metrics": {"a": {"value": 1, "tol_abs": 1}}})")
          .find("duplicate key"),
      std::string::npos);
  EXPECT_NE(error_of(R"({"scenario": "s", "metrics": {}})").find("no metrics"), std::string::npos);
  // The same key in different objects is fine.
  EXPECT_EQ(
      error_of(
          R"({"scenario": "s", "metrics": {"a": {"value": 1, "tol_abs": 1}, "b": {"value": 1, "tol_abs": 1}}})"),
      "");
  std::remove(path.c_str());
}

// Fuzz finding (golden_fuzz): a number beyond double made nlohmann throw
// out_of_range (not parse_error), which escaped LoadGolden.
TEST(GoldenTest, LoadRejectsNumberOverflow) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "procamsim_golden_overflow_test.json").string();
  for (const char* text :
       {"3e400", R"({"scenario": "s", "metrics": {"a": {"value": 1e400, "tol_abs": 0.1}}})"}) {
    std::ofstream(path) << text;
    try {
      LoadGolden(path);
      ADD_FAILURE() << "accepted " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("number overflow"), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove(path);
}

// 150000 nested arrays overflowed the stack of the report's parser; goldens
// are bounded the same way before they are parsed.
TEST(GoldenTest, DeepNestingIsRefusedBeforeParsing) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "procamsim_golden_nesting_test.json").string();
  std::ofstream(path) << std::string(150000, '[') + std::string(150000, ']');
  try {
    LoadGolden(path);
    ADD_FAILURE() << "accepted 150000 nested arrays";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nested more than 64"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace procamsim
