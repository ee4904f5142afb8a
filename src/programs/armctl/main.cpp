// armctl: the command-line tool. Offline studies (simulate, compare) and the client of the
// daemon's control socket (status, start, stop, clear-fault, reload).
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "config/schema.h"
#include "programs/armctl/client_cmd.h"
#include "programs/armctl/report_cmd.h"
#include "programs/armctl/simulate_cmd.h"
#include "programs/armctl/tune_cmd.h"
#include "programs/cli.h"

namespace {

void usage(std::FILE* f) {
  std::fputs(
      "usage: armctl simulate --config FILE [--controller synthetic-velocity|inverse-dynamics]\n"
      "                       [--duration S] [--settle S] [--counts-per-rev N]\n"
      "                       [--encoder-phase P] [--exact-velocity] [--telemetry FILE.csv] "
      "[--json]\n"
      "       armctl compare [--config FILE] [--duration S] [--settle S] [--json]\n"
      "       armctl report RUN.csv [RUN2.csv ...] --out DIR [--settle S] [--u-limit V]\n"
      "                     [--labels A,B,...] [--summary S.json,...] [--period S]\n"
      "                     [--overlay NAME:A,B[;NAME:...]] [--size WxH] [--no-plots] [--json]\n"
      "       armctl tune --config FILE --grid \"Ko=4:16:4,Ki=2:16:4,...\" [--controller NAME]\n"
      "                   [--samples N [--seed S]] [--jobs N] [--top K] [--mismatch M]\n"
      "                   [--duration S] [--settle S] [--out best.yaml] [--merge-into FILE]\n"
      "                   [--json] [--quiet]\n"
      "       armctl tune --fragment best.yaml --merge-into FILE --out NEW.yaml\n"
      "       armctl status [--json] [--socket PATH | --config FILE]\n"
      "       armctl start | stop | clear-fault [--socket PATH | --config FILE]\n"
      "       armctl reload [FILE] [--socket PATH | --config FILE]\n"
      "       armctl config-reference   (every configuration key, as a Markdown table)\n"
      "The socket is --socket, else the --config file's socket.path, else $ARMCTL_SOCKET,\n"
      "else /run/armctl/armctl.sock.\n",
      f);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  const std::string cmd = argv[1];
  const std::vector<std::string> rest(argv + 2, argv + argc);
  try {
    if (cmd == "simulate") return armctl::simulate_main(rest);
    if (cmd == "compare") return armctl::compare_main(rest);
    if (cmd == "report") return armctl::report_main(rest);
    if (cmd == "tune") return armctl::tune_main(rest);
    if (cmd == "status" || cmd == "start" || cmd == "stop" || cmd == "clear-fault" ||
        cmd == "reload") {
      return armctl::client_main(cmd, rest);
    }
    if (cmd == "config-reference" && rest.empty()) {
      std::fputs(armctl::config_reference_markdown().c_str(), stdout);
      return 0;
    }
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      usage(stdout);
      return 0;
    }
    std::fprintf(stderr, "armctl: %s: unknown command (try armctl --help)\n", cmd.c_str());
    return 2;
  } catch (const armctl::UsageError& e) {
    std::fprintf(stderr, "armctl %s: %s\n", cmd.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armctl %s: %s\n", cmd.c_str(), e.what());
    return 2;
  }
}
