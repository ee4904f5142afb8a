// The loop's commands and the states that allow them (daemon/commands.h).
#include <gtest/gtest.h>

#include "daemon/commands.h"

namespace armctl {
namespace daemon_commands_test {

TEST(DaemonCommands, EachCommandOnlyFromItsState) {
  EXPECT_EQ(check_command(RequestCommand::kStart, LoopState::kReady).command, Command::kStart);
  EXPECT_EQ(check_command(RequestCommand::kStart, LoopState::kReady).refusal, std::nullopt);
  EXPECT_EQ(check_command(RequestCommand::kStop, LoopState::kRunning).command, Command::kStop);
  EXPECT_EQ(check_command(RequestCommand::kClearFault, LoopState::kFault).command,
            Command::kClearFault);

  const CommandCheck from_fault = check_command(RequestCommand::kStart, LoopState::kFault);
  EXPECT_EQ(from_fault.command, Command::kNone);
  EXPECT_EQ(from_fault.refusal, "cannot start in state Fault (clear-fault first)");
  EXPECT_EQ(check_command(RequestCommand::kStart, LoopState::kRunning).refusal,
            "cannot start in state Running");
  EXPECT_EQ(check_command(RequestCommand::kStop, LoopState::kReady).refusal,
            "nothing to stop in state Ready");
  EXPECT_EQ(check_command(RequestCommand::kClearFault, LoopState::kReady).refusal,
            "no fault to clear");
}

TEST(DaemonCommands, OtherRequestsAreNoCommandToTheLoop) {
  const CommandCheck c = check_command(RequestCommand::kStatus, LoopState::kRunning);
  EXPECT_EQ(c.command, Command::kNone);
  EXPECT_EQ(c.refusal, std::nullopt);
}

}  // namespace daemon_commands_test
}  // namespace armctl
