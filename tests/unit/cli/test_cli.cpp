// The command-line layer (programs/cli.h): each flag's own check and unit in its error, the
// values parsed, and cli::run's exit statuses.
#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include "cli/cli.h"

namespace armctl {
namespace {

// Parses args into app; the CLI11 error's text, or "" if it parsed.
std::string parse_error(CLI::App& app, std::vector<std::string> args) {
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    return e.what();
  }
  return "";
}

TEST(Cli, NumbersAreDecimalPositiveAndNameTheirUnit) {
  const auto error_of = [](const std::string& value, cli::Unit unit, bool allow_zero) {
    CLI::App app;
    std::optional<double> v;
    cli::number(app, "--x", v, "", unit, allow_zero);
    return parse_error(app, {"--x", value});
  };
  EXPECT_EQ(error_of("0x10", cli::kSeconds, false),
            "--x: expected a positive number of seconds, got '0x10'");
  EXPECT_EQ(error_of("inf", cli::kSeconds, false),
            "--x: expected a positive number of seconds, got 'inf'");
  EXPECT_EQ(error_of("-3", cli::kVolts, false),
            "--x: expected a positive number of volts, got '-3'");
  EXPECT_EQ(error_of("0", cli::kHertz, false), "--x: expected a positive number of Hz, got '0'");
  EXPECT_EQ(error_of("0", cli::kSeconds, true), "") << "allow_zero takes 0";
  EXPECT_EQ(error_of("-1", cli::kSeconds, true),
            "--x: expected a non-negative number of seconds, got '-1'");

  CLI::App app;
  std::optional<double> v;
  cli::number(app, "--x", v, "", cli::kSeconds);
  EXPECT_EQ(parse_error(app, {}), "");
  EXPECT_FALSE(v.has_value()) << "absent stays absent";
  EXPECT_EQ(parse_error(app, {"--x=2.5e-1"}), "");
  ASSERT_TRUE(v.has_value());
  EXPECT_DOUBLE_EQ(*v, 0.25);
}

TEST(Cli, IntegersAreDecimalWithinTheirBounds) {
  CLI::App app;
  std::optional<long long> n;
  cli::integer(app, "--jobs", n, "", 1, 1024);
  EXPECT_EQ(parse_error(app, {"--jobs", "0x10"}),
            "--jobs: expected an integer in [1, 1024], got '0x10'");
  CLI::App app2;
  cli::integer(app2, "--jobs", n, "", 1, 1024);
  EXPECT_EQ(parse_error(app2, {"--jobs", "1025"}),
            "--jobs: expected an integer in [1, 1024], got '1025'");
  CLI::App app3;
  cli::integer(app3, "--jobs", n, "", 1, 1024);
  EXPECT_EQ(parse_error(app3, {"--jobs", "12"}), "");
  EXPECT_EQ(n, 12);
}

TEST(Cli, RunGivesTwoForEveryMistakeZeroForHelpAndTheBodysStatus) {
  const auto status = [](const std::vector<std::string>& args, const std::function<int()>& body) {
    CLI::App app("test");
    std::optional<double> d;
    cli::number(app, "--duration", d, "", cli::kSeconds);
    return cli::run(app, args, "test", body);
  };
  const auto seven = [] { return 7; };
  EXPECT_EQ(status({"--duration", "1"}, seven), 7);
  EXPECT_EQ(status({"--duration", "soon"}, seven), 2);
  EXPECT_EQ(status({"--bogus"}, seven), 2);
  EXPECT_EQ(status({"--duration"}, seven), 2) << "a flag without its value";
  EXPECT_EQ(status({"--help"}, seven), 0);
  EXPECT_EQ(status({}, []() -> int { throw UsageError("bad combination"); }), 2);
  EXPECT_EQ(status({}, []() -> int { throw std::runtime_error("disk"); }), 2)
      << "other errors: the default status";
}

TEST(Cli, UnsignedArgumentsAreDecimalOrHexWithinTheirBound) {
  EXPECT_EQ(cli::unsigned_argument("CHAN", "7", 65535), 7u);
  EXPECT_EQ(cli::unsigned_argument("CODE", "0x1fff", 0xffffffffu), 0x1fffu);
  EXPECT_EQ(cli::unsigned_argument("SUBDEV", "255", 255), 255u);
  for (const char* bad : {"256", "", "7x", "-1"}) {
    try {
      (void)cli::unsigned_argument("SUBDEV", bad, 255);
      ADD_FAILURE() << bad << " was taken";
    } catch (const UsageError& e) {
      EXPECT_EQ(std::string(e.what()),
                std::string("SUBDEV: expected an integer 0..255, got ") + bad);
    }
  }
}

}  // namespace
}  // namespace armctl
