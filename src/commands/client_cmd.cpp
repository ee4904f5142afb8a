#include "commands/client_cmd.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "base/json.h"
#include "cli/cli.h"
#include "cli/socket_flags.h"
#include "client/control_client.h"
#include "client/control_socket.h"
#include "protocol/client_messages.h"

namespace armctl {

namespace {
struct ClientFlags {
  std::optional<std::string> socket, config, file;
  std::optional<std::string> trajectory;  // start --trajectory FILE
  bool config_trajectory = false;         // start --config-trajectory
  bool json = false;
  bool release = false;  // stop --release
  bool force = false;    // reload --force
};

// The daemon reads FILE for its client: an absolute path, so that it names the same file.
std::string absolute_path(const std::string& file) {
  char* abs = realpath(file.c_str(), nullptr);
  if (!abs) throw UsageError(file + ": " + std::strerror(errno));
  std::string out(abs);
  std::free(abs);
  return out;
}

// A value as a person reads it: a string as is, a real number to 9 significant digits (the JSON
// carries every digit of the double), anything else as its JSON text.
std::string human_text(const Json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.9g", v.get<double>());
    return buf;
  }
  return v.dump();
}

// A reply's member as text ("-": absent).
std::string text_of(const Json& s, const char* key) {
  const auto it = s.find(key);
  return it == s.end() ? "-" : human_text(*it);
}

void print_human_status(const Json& s) {
  const auto get = [&](const char* k) { return text_of(s, k); };
  const auto pair = [&](const char* k) {
    const auto it = s.find(k);
    if (it == s.end() || !it->is_array() || it->size() != 2) return std::string("-");
    return "[" + human_text((*it)[0]) + ", " + human_text((*it)[1]) + "]";
  };
  const auto timing = [&](const char* k) {
    const auto it = s.find(k);
    if (it == s.end() || !it->is_object()) return std::string("-");
    const auto& n = *it;
    char buf[160];
    std::snprintf(buf, sizeof buf, "min %s  mean %s  p50 %s  p99 %s  p99.9 %s  max %s",
                  text_of(n, "min").c_str(), text_of(n, "mean").c_str(), text_of(n, "p50").c_str(),
                  text_of(n, "p99").c_str(), text_of(n, "p999").c_str(), text_of(n, "max").c_str());
    return std::string(buf);
  };
  std::printf("state        %s (fault: %s)\n", get("state").c_str(), get("fault").c_str());
  if (const std::string w = text_of(s, "warning"); !w.empty() && w != "-") {
    std::printf("warning      %s (reported, not latched: nothing is driven)\n", w.c_str());
  }
  if (const std::string why = text_of(s, "start_refusal"); !why.empty() && why != "-") {
    std::printf("last refusal %s\n", why.c_str());
  }
  std::printf("tick         %s   uptime %s s   trajectory t %s s\n", get("tick").c_str(),
              get("uptime_s").c_str(), get("t_s").c_str());
  const std::string traj_file = get("trajectory_file");
  std::printf("controller   %s on %s backend, trajectory %s%s%s, approach %s\n",
              get("controller").c_str(), get("hal").c_str(), get("trajectory").c_str(),
              traj_file.empty() || traj_file == "-" ? "" : " from ",
              traj_file.empty() || traj_file == "-" ? "" : traj_file.c_str(),
              get("approach").c_str());
  if (const auto g = s.find("gains"); g != s.end() && g->is_object()) {
    std::printf("gains       ");
    for (const auto& [key, value] : g->items()) {
      if (value.is_array() && value.size() == 2)
        std::printf(" %s=[%s, %s]", key.c_str(), human_text(value[0]).c_str(),
                    human_text(value[1]).c_str());
    }
    std::printf("\n");
  }
  std::printf("config       %s  hash %s  version %s (applied at tick %s)\n",
              get("config_file").c_str(), get("config_hash").c_str(), get("config_version").c_str(),
              get("config_applied_tick").c_str());
  std::printf("latency [us] %s\n", timing("wake_latency_us").c_str());
  std::printf("exec    [us] %s\n", timing("exec_us").c_str());
  std::printf("overruns     %s   missed periods %s   telemetry dropped %s   loop allocations %s\n",
              get("overruns").c_str(), get("missed_periods").c_str(),
              get("telemetry_dropped").c_str(), get("loop_allocations").c_str());
  std::printf("q [rad]      %s\n", pair("q").c_str());
  std::printf("y [m]        %s   y_d %s\n", pair("y").c_str(), pair("y_d").c_str());
  std::printf("u [V]        %s\n", pair("u").c_str());
  std::printf("contouring   e_c %s m   p-p %s m   rms %s m (after %s s)\n", get("ec_m").c_str(),
              get("contour_pp_m").c_str(), get("contour_rms_m").c_str(), get("settle_s").c_str());
  std::printf("tracking     |y_d - y| %s m   max %s m   rms %s m (after %s s)\n",
              get("etrack_m").c_str(), get("track_max_m").c_str(), get("track_rms_m").c_str(),
              get("settle_s").c_str());
}
int client_command(const std::string& cmd, RequestCommand command, const ClientFlags& f) {
  const std::string path = control_socket_path(f.socket, f.config);
  // stop --release is the daemon's release, which from a moving state stops first.
  ClientRequest req(command == RequestCommand::kStop && f.release ? RequestCommand::kRelease
                                                                  : command);
  if (f.file) req.file(absolute_path(*f.file));
  req.force(f.force);
  if (f.trajectory && f.config_trajectory) {
    throw UsageError("--trajectory and --config-trajectory: give one of them");
  }
  if (f.trajectory) req.trajectory(absolute_path(*f.trajectory));
  if (f.config_trajectory) req.trajectory("");
  std::string reply;
  try {
    reply = control_request(path, req.line());
  } catch (const UsageError&) {
    throw;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armctl %s: %s\n", cmd.c_str(), e.what());
    return 2;
  }
  // The daemon's gains keep its order (Json is ordered); a reply that is not one is named, not
  // guessed at.
  std::string unreadable;
  const std::optional<ControlReply> read = read_reply(reply, unreadable);
  if (!read) {
    std::fprintf(stderr, "armctl %s: %s\n", cmd.c_str(), unreadable.c_str());
    return 2;
  }
  const Json& r = read->body;
  const bool ok = read->ok;
  if (f.json) {
    std::printf("%s\n", reply.c_str());
  } else if (!ok) {
    std::fprintf(stderr, "armctl %s: %s\n", cmd.c_str(), read->error.c_str());
    if (const auto errs = r.find("errors"); errs != r.end() && errs->is_array()) {
      for (std::size_t i = 1; i < errs->size(); ++i) {
        const auto& e = (*errs)[i];
        std::fprintf(stderr, "%s\n", e.is_string() ? e.get<std::string>().c_str() : "?");
      }
    }
  } else if (cmd == "status") {
    print_human_status(r);
  } else if (cmd == "reload") {
    std::printf("%s\n", text_of(r, "message").c_str());
  } else if (cmd == "start" && r.find("trajectory_file") != r.end()) {
    const std::string file = text_of(r, "trajectory_file");
    std::printf("start: ok (trajectory %s from %s, config %s)\n", text_of(r, "trajectory").c_str(),
                file.empty() ? "the configuration file" : file.c_str(),
                text_of(r, "config_hash").c_str());
  } else {
    std::printf("%s: ok\n", cmd.c_str());
  }
  return ok ? 0 : 1;
}

}  // namespace

std::vector<cli::Command> add_client_commands(CLI::App& parent) {
  struct ClientCommand {
    const char* name;
    RequestCommand request;
    const char* help;
  };
  const std::vector<ClientCommand> commands{
      {"status", RequestCommand::kStatus,
       "The daemon's state, fault, gains, timing and config in force"},
      {"start", RequestCommand::kStart,
       "Ready or Holding -> Approaching -> Running: a smooth approach (run.approach), then the "
       "trajectory (--trajectory FILE: the trajectory: section of FILE, from now on)"},
      {"stop", RequestCommand::kStop,
       "Running -> Stopping -> Holding: slows to rest along the path (run.stop_time_s) and holds "
       "there; --release then ramps to 0 V"},
      {"release", RequestCommand::kRelease,
       "Holding -> Releasing -> Ready: the outputs ramp to 0 V (run.stop_ramp_s)"},
      {"clear-fault", RequestCommand::kClearFault, "Fault -> Ready, once the cause is gone"},
      {"reload", RequestCommand::kReload,
       "Validates FILE (default: the daemon's file) and applies it between two ticks"}};
  std::vector<cli::Command> out;
  for (const auto& [name, request, help] : commands) {
    auto f = std::make_shared<ClientFlags>();
    CLI::App* app = parent.add_subcommand(name, help);
    const std::string cmd = name;
    const RequestCommand kind = request;  // a structured binding cannot be captured (C++20)
    if (cmd == "reload") {
      cli::text(*app, "file", f->file, "the configuration file to apply", "FILE");
      cli::flag(*app, "--force", f->force,
                "while the arm is driven, let a gain step by more than "
                "limits.max_gain_step_factor (never to an unstable or out-of-range value)");
    }
    if (cmd == "start") {
      cli::text(*app, "--trajectory", f->trajectory,
                "run the trajectory: section of this file (validated like a reload; it stays in "
                "force across reloads until another start names one)",
                "FILE");
      cli::flag(*app, "--config-trajectory", f->config_trajectory,
                "run the configuration file's own trajectory again");
    }
    if (cmd == "stop") {
      cli::flag(*app, "--release", f->release,
                "after the controlled stop, ramp to 0 V and disable the amplifier (Ready)");
    }
    cli::socket_flags(*app, f->socket, f->config);
    cli::flag(*app, "--json", f->json, "print the daemon's reply as it came (one JSON object)");
    out.push_back({app, [cmd, kind, f] { return client_command(cmd, kind, *f); }});
  }
  return out;
}

}  // namespace armctl
