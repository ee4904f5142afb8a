// armctl: the command-line tool. Offline studies (simulate, compare, tune, report), the client
// of the daemon's control socket (status, start, stop, clear-fault, reload, stream) and its live
// web page (scope). `armctl --help` and `armctl COMMAND --help` list every flag.
#include <cstdio>
#include <string>
#include <vector>

#include "base/guarded_main.h"
#include "cli/cli.h"
#include "commands/client_cmd.h"
#include "commands/identify_cmd.h"
#include "commands/report_cmd.h"
#include "commands/scope_cmd.h"
#include "commands/simulate_cmd.h"
#include "commands/stream_cmd.h"
#include "commands/tune_cmd.h"
#include "config/schema.h"

namespace {

int program(int argc, char** argv) {
  using namespace armctl;
  CLI::App app(
      "armctl: offline studies of the arm's controllers and the client of armctld's control "
      "socket.\nThe socket is --socket, else the --config file's socket.path, else "
      "$ARMCTL_SOCKET, else /run/armctl/armctl.sock.",
      "armctl");
  app.require_subcommand(1);
  std::vector<cli::Command> commands{add_simulate_command(app), add_compare_command(app),
                                     add_report_command(app), add_tune_command(app),
                                     add_identify_command(app)};
  for (const cli::Command& c : add_client_commands(app)) commands.push_back(c);
  commands.push_back(add_stream_command(app));
  commands.push_back(add_scope_command(app));
  CLI::App* reference = app.add_subcommand(
      "config-reference", "Every configuration key, as the README's Markdown table");
  commands.push_back({reference, [] {
                        std::fputs(config_reference_markdown().c_str(), stdout);
                        return 0;
                      }});
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && args[0].rfind('-', 0) != 0) {
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) known = known || sub->get_name() == args[0];
    if (!known) {
      std::fprintf(stderr, "armctl: %s: unknown command (try armctl --help)\n", args[0].c_str());
      return 2;
    }
  }
  return cli::run(app, args, "armctl", [&] {
    for (const cli::Command& c : commands) {
      if (c.app->parsed()) return c.run();
    }
    return 2;  // require_subcommand(1) leaves no way here
  });
}

}  // namespace

int main(int argc, char** argv) {
  return armctl::guarded_main("armctl", [&] { return program(argc, argv); });
}
