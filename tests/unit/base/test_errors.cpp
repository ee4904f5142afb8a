// The project's one error root (base/error.h): every room's class is an armctl::Error, a catch
// of a room's refusal does not take another room's error or a failure of the system beneath,
// and the analysis room's reader refuses a foreign file with its own class.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>

#include "analysis/errors.h"
#include "analysis/report.h"
#include "analysis/telemetry_read.h"
#include "base/error.h"
#include "cli/errors.h"
#include "client/errors.h"
#include "commands/errors.h"
#include "hal/errors.h"
#include "identification/errors.h"
#include "runtime/errors.h"
#include "scope/errors.h"
#include "tuning/errors.h"

namespace armctl {
namespace errors_test {

static_assert(std::is_base_of_v<std::runtime_error, Error>);
static_assert(std::is_base_of_v<Error, AnalysisError> && std::is_base_of_v<Error, TuneError> &&
              std::is_base_of_v<Error, IdentifyError> && std::is_base_of_v<Error, UsageError> &&
              std::is_base_of_v<Error, ClientError> && std::is_base_of_v<Error, CommandError> &&
              std::is_base_of_v<Error, TelemetryError> && std::is_base_of_v<Error, HalError> &&
              std::is_base_of_v<Error, scope::ScopeError>);
static_assert(std::is_base_of_v<scope::ScopeError, scope::GainsError>);

TEST(Errors, ARoomsErrorKeepsItsTextUnderTheRoot) {
  try {
    throw IdentifyError("joint 1 does not move enough");
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "joint 1 does not move enough");
  }
}

TEST(Errors, TheScopesStreamFailureIsNotARefusedApply) {
  // The page's apply answers a GainsError to the page and anything else as a failure.
  bool refused = false, failed = false;
  try {
    throw scope::ScopeError("the daemon closed the stream");
  } catch (const scope::GainsError&) {
    refused = true;
  } catch (const std::exception&) {
    failed = true;
  }
  EXPECT_FALSE(refused);
  EXPECT_TRUE(failed);
}

TEST(Errors, AForeignTelemetryFileIsAnAnalysisError) {
  std::istringstream not_ours("a,b,c\n1,2,3\n");
  EXPECT_THROW((void)parse_telemetry_csv(not_ours, "other.csv"), AnalysisError);
  std::istringstream empty("");
  EXPECT_THROW((void)parse_telemetry_csv(empty, "empty.csv"), AnalysisError);
}

TEST(Errors, GnuplotsFailureIsSaidAndItsSuccessIsNothing) {
  const char* before = std::getenv("ARMCTL_GNUPLOT");
  const std::string saved = before ? before : "";
  char dir[] = "/tmp/armctl-errors-XXXXXX";
  ASSERT_NE(::mkdtemp(dir), nullptr);
  ::setenv("ARMCTL_GNUPLOT", "/nonexistent/gnuplot", 1);
  const std::optional<std::string> missing = run_gnuplot(dir);
  ::setenv("ARMCTL_GNUPLOT", "true", 1);
  const std::optional<std::string> ran = run_gnuplot(dir);
  std::filesystem::remove_all(dir);
  if (before) {
    ::setenv("ARMCTL_GNUPLOT", saved.c_str(), 1);
  } else {
    ::unsetenv("ARMCTL_GNUPLOT");
  }
  ASSERT_TRUE(missing.has_value());
  EXPECT_NE(missing->find("/nonexistent/gnuplot: not found"), std::string::npos) << *missing;
  EXPECT_FALSE(ran.has_value()) << *ran;
}

}  // namespace errors_test
}  // namespace armctl
