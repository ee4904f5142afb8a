// The comment-keeping YAML merge (config/yaml_merge.h): the walk, the layout it records, the
// inserts, and the check with its YAML round trip.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "config/yaml_merge.h"
#include "support/test_support.h"

namespace armctl {
namespace {

using yaml_merge::KeyLine;
using yaml_merge::LineMerge;
using yaml_merge::Replacement;

const auto kKeep = [](const std::vector<std::string>&, const KeyLine&) {
  return std::optional<Replacement>();
};

TEST(YamlMerge, AWalkWithoutEditsGivesTheTextBack) {
  for (const std::string& text :
       {std::string("a: 1  # one\n\n# alone\nb:\n  c: [1,\n      2]\n"), std::string("a: 1"),
        std::string(""), std::string("a: 1\r\nb: 2\r\n"), std::string("- x\n- y\n")}) {
    LineMerge merge(text);
    merge.walk(kKeep);
    EXPECT_EQ(merge.text(), text);
  }
}

TEST(YamlMerge, TheEditSeesEachKeyWithItsParentsAndReplacesItsValue) {
  const std::string text =
      "top:   # the section\n"
      "  mid:\n"
      "    leaf: [1, 2]   # keep me\n"
      "    list:\n"
      "      - 1\n"
      "      - 2\n"
      "  other: 3\n";
  std::vector<std::string> seen;
  LineMerge merge(text);
  merge.walk([&](const std::vector<std::string>& lines,
                 const KeyLine& k) -> std::optional<Replacement> {
    seen.push_back(k.parent + "|" + k.key + "|" + std::to_string(k.depth));
    if (k.key == "leaf") {
      return Replacement{k.index, {yaml_merge::with_comment("    leaf: [3, 4]", "# keep me", 19)}};
    }
    if (k.key == "list") {
      return Replacement{yaml_merge::end_of_block(lines, k.index, k.indent), {"    list: [5]"}};
    }
    return std::nullopt;
  });
  EXPECT_EQ(seen, (std::vector<std::string>{"|top|0", "top|mid|1", "top.mid|leaf|2",
                                            "top.mid|list|2", "top|other|1"}));
  EXPECT_EQ(merge.text(),
            "top:   # the section\n"
            "  mid:\n"
            "    leaf: [3, 4]   # keep me\n"
            "    list: [5]\n"
            "  other: 3\n");
}

TEST(YamlMerge, LinesInsideAFlowCollectionOrABlockScalarAreNotKeys) {
  const std::string text =
      "a: {x: 1,\n"
      "    y: 2}\n"
      "b: |\n"
      "  z: 3\n"
      "\n"
      "  w: 4\n"
      "c: 5\n";
  std::vector<std::string> keys;
  LineMerge merge(text);
  merge.walk([&](const std::vector<std::string>&, const KeyLine& k) {
    keys.push_back(k.key);
    return std::optional<Replacement>();
  });
  EXPECT_EQ(keys, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(merge.text(), text);
}

TEST(YamlMerge, RecordsEachHeaderItsChildrensIndentAndTheFilesStep) {
  LineMerge merge("# head\nouter:\n    inner:\n        k: 1\nlast: 2\n");
  merge.walk(kKeep);
  const yaml_merge::Header* outer = merge.header("outer");
  ASSERT_NE(outer, nullptr);
  EXPECT_EQ(outer->line, 1);
  EXPECT_EQ(outer->indent, 0);
  EXPECT_EQ(outer->child_indent, 4);
  const yaml_merge::Header* inner = merge.header("outer.inner");
  ASSERT_NE(inner, nullptr);
  EXPECT_EQ(inner->line, 2);
  EXPECT_EQ(inner->child_indent, 8);
  EXPECT_EQ(merge.header("last")->child_indent, -1);
  EXPECT_EQ(merge.header("inner"), nullptr);
  EXPECT_EQ(merge.indent_step(), 4);
}

TEST(YamlMerge, InsertsGoAfterTheirLineAndAppendsAfterABlankLine) {
  LineMerge merge("a:\n  x: 1\nb: 2");
  merge.walk(kKeep);
  merge.insert_after(0, {"  first"});
  merge.insert_after(0, {"  second"});  // at the same line: ends up before the first
  merge.insert_after(-1, {"# start"});
  merge.append({"c:", "  y: 3"});
  EXPECT_EQ(merge.text(), "# start\na:\n  second\n  first\n  x: 1\nb: 2\n\nc:\n  y: 3");
}

std::string sim_yaml() { return test::file_text(ARMCTL_SOURCE_DIR "/config/sim.yaml"); }

// Carries a period of 0.002 s.
std::string period_problem(const Config& c) {
  return c.loop.period_s == 0.002 ? "" : "loop.period_s did not take";
}

TEST(YamlMerge, CheckedMergeTakesTheLineMergeWhenItLoadsAndCarriesTheChange) {
  std::string text = sim_yaml();
  const std::string line_merged = text.replace(text.find("0.001 "), 6, "0.002 ");
  std::string why = "stale";
  const auto merged =
      yaml_merge::checked_merge(sim_yaml(), line_merged, {}, yaml_merge::TreeNumbers::kShortest,
                                "m.yaml", period_problem, why);
  ASSERT_TRUE(merged);
  EXPECT_EQ(*merged, line_merged);
  EXPECT_EQ(why, "");
}

TEST(YamlMerge, CheckedMergeFallsBackToTheRoundTripAndElseSaysWhy) {
  const std::vector<yaml_merge::TreeList> lists = {{{"loop", "period_s"}, {0.002}}};
  std::string why;
  // A line merge that does not carry the change: the round trip sets the list (a list where a
  // number belongs does not load either, so nothing is merged, and why is the first's problem).
  EXPECT_FALSE(yaml_merge::checked_merge(sim_yaml(), sim_yaml(), lists,
                                         yaml_merge::TreeNumbers::kShortest, "m.yaml",
                                         period_problem, why));
  EXPECT_EQ(why, "loop.period_s did not take");
  // The round trip carries the change: it is taken, comments lost.
  const auto carries_list = [](const Config& c) {
    return c.model.theta[0] == 0.05 ? std::string() : std::string("model.theta did not take");
  };
  const std::string theta =
      "[0.05, 0.0037, 0.0033, 0.0161, 0.022, 0.0162, 0.007, 0.0071, "
      "0.0571, 0.0067, 0.0554, 0.0105]";
  const std::vector<yaml_merge::TreeList> theta_list = {
      {{"model", "theta"},
       {0.05, 0.0037, 0.0033, 0.0161, 0.022, 0.0162, 0.007, 0.0071, 0.0571, 0.0067, 0.0554,
        0.0105}}};
  const auto merged =
      yaml_merge::checked_merge(sim_yaml(), "not: [valid", theta_list,
                                yaml_merge::TreeNumbers::kShortest, "m.yaml", carries_list, why);
  ASSERT_TRUE(merged) << why;
  EXPECT_NE(merged->find("theta: " + theta), std::string::npos) << *merged;
  EXPECT_EQ(merged->find('#'), std::string::npos) << "a round trip loses the comments";
  // Text that is no mapping: no round trip.
  EXPECT_FALSE(yaml_merge::checked_merge("- a\n- b\n", "- a\n", theta_list,
                                         yaml_merge::TreeNumbers::kShortest, "m.yaml", carries_list,
                                         why));
  EXPECT_FALSE(why.empty());
}

}  // namespace
}  // namespace armctl
