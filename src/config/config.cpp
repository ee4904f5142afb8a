#include "config/config.h"

#include <grp.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstring>
#include <set>
#include <sstream>
#include <type_traits>

#include "config/config_checks.h"
#include "config/config_custom.h"
#include "config/input_file.h"
#include "config/schema.h"
#include "config/theta_checks.h"
#include "config/trajectory_file.h"
#include "config/yaml_reader.h"

namespace armctl {

std::string fnv1a_hex(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

namespace {

using config_yaml::check_physical_theta;
using config_yaml::check_socket_path;
using config_yaml::Reader;
using config_yaml::render;
using config_yaml::validate_whole;

// Counts the documents a parser step sees, and where the second begins; builds nothing.
struct DocumentCounter final : YAML::EventHandler {
  int documents = 0;
  YAML::Mark second_start;
  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents == 2) second_start = mark;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

// The keys a section admits: its schema's.
struct KeyCollector {
  std::set<std::string> keys;
  template <class S, class T, class R>
  void real(T S::*, const FieldDoc& d, R) {
    keys.insert(d.key);
  }
  template <class S, class T, class R>
  void integer(T S::*, const FieldDoc& d, R) {
    keys.insert(d.key);
  }
  template <class S>
  void boolean(bool S::*, const FieldDoc& d) {
    keys.insert(d.key);
  }
  template <class S>
  void text(std::string S::*, const FieldDoc& d) {
    keys.insert(d.key);
  }
  template <class S, class E>
  void choice(E S::*, const FieldDoc& d, std::span<const Word<E>>) {
    keys.insert(d.key);
  }
  template <class S, class T>
  void custom(T S::*, const FieldDoc& d, Custom) {
    keys.insert(d.key);
  }
  template <class S, class T>
  void section(T S::*, const char* key) {
    keys.insert(key);
  }
};
template <class S>
std::set<std::string> schema_keys() {
  KeyCollector c;
  Schema<S>::visit(c);
  return c.keys;
}

// What the reading of one section learns for later ones.
struct ReadContext {
  std::array<bool, 2> q0_given{false, false};  // hal.comedi.encoders[i].q0_deg was given
  const ConfigReadOptions* options = nullptr;
  // The file whose directory a trajectory.file CSV is found in ("": the configuration's).
  std::string trajectory_beside;
};

// A path named in the configuration, relative to the configuration file's directory.
std::string resolve_beside(const std::string& config_path, const std::string& path) {
  if (path.empty() || path.front() == '/') return path;
  const std::size_t slash = config_path.rfind('/');
  return slash == std::string::npos ? path : config_path.substr(0, slash + 1) + path;
}

// Reads one section's keys into `out` by its schema; `whole` is the configuration being built
// (the custom fields read earlier sections: loop.period_s, hal.backend, plant.counts_per_rev).
template <class S>
class SchemaReader {
 public:
  SchemaReader(Reader& r, const YAML::Node& n, std::string path, S& out, Config& whole,
               ReadContext* context = nullptr)
      : r_(r), n_(n), path_(std::move(path)), out_(out), whole_(whole), context_(context) {
    if (context_ == nullptr) context_ = &own_context_;
  }
  [[nodiscard]] const ReadContext& context() const { return *context_; }

  template <class T, class R>
  void real(T S::*m, const FieldDoc& d, R rule) {
    if constexpr (std::is_same_v<T, double>) {
      r_.number(n_, path_, d.key, out_.*m, rule, d.accepts);
    } else if constexpr (std::is_same_v<T, Vec2>) {
      r_.vec2(n_, path_, d.key, out_.*m, rule, d.accepts);
    } else {
      r_.numbers<std::tuple_size_v<T>>(n_, path_, d.key, out_.*m, rule, d.accepts);
    }
  }
  template <class T, class R>
  void integer(T S::*m, const FieldDoc& d, R rule) {
    r_.integer(n_, path_, d.key, out_.*m, rule, d.accepts);
  }
  void boolean(bool S::*m, const FieldDoc& d) { r_.boolean(n_, path_, d.key, out_.*m); }
  void text(std::string S::*m, const FieldDoc& d) { r_.string(n_, path_, d.key, out_.*m); }
  template <class E>
  void choice(E S::*m, const FieldDoc& d, std::span<const Word<E>> words) {
    r_.choice<E>(n_, path_, d.key, words, out_.*m);
  }
  template <class T>
  void custom(T S::*m, const FieldDoc& d, Custom kind) {
    T& out = out_.*m;
    const YAML::Node n = n_[d.key];
    if (!n.IsDefined()) return;
    const std::string path = Reader::join(path_, d.key);
    if constexpr (std::is_same_v<T, int>) {
      if (kind == Custom::kLoopCpu) config_yaml::read_loop_cpu(r_, n_, path_, out);
    } else if constexpr (std::is_same_v<T, unsigned>) {
      if (kind == Custom::kSocketMode) config_yaml::read_socket_mode(r_, n_, path_, out);
    } else if constexpr (std::is_same_v<T, Vec2>) {
      if (kind == Custom::kFilterPole)
        config_yaml::read_filter_pole(r_, n_, path_, out, whole_.loop.period_s);
    } else if constexpr (std::is_same_v<T, ComediConfig>) {
      if (kind == Custom::kComedi) config_yaml::read_comedi(r_, n, path, out, context_->q0_given);
    } else if constexpr (std::is_same_v<T, std::vector<InjectedFault>>) {
      if (kind == Custom::kFaults)
        config_yaml::read_faults(r_, n, path, whole_.hal, whole_.plant.counts_per_rev, out);
    } else if constexpr (std::is_same_v<T, std::vector<Vec2>>) {
      if (kind == Custom::kWaypoints) config_yaml::read_waypoints(r_, n, path, out);
    } else if constexpr (std::is_same_v<T, JointFourierParams>) {
      if (kind == Custom::kJointFourier) config_yaml::read_joint_fourier(r_, n, path, out);
    } else if constexpr (std::is_same_v<T, FileTrajectoryParams>) {
      if (kind == Custom::kTrajectoryFile) read_trajectory_file(n, path, out);
    } else {
      static_assert(!sizeof(T), "a Custom field of a type no reader takes");
    }
  }
  template <class T>
  void section(T S::*m, const char* key) {
    if constexpr (std::is_same_v<T, PlantConfig>) {
      // plant.theta defaults to the model's (no mismatch unless the file asks for one).
      whole_.plant.theta = whole_.model.theta;
    }
    const YAML::Node n = n_[key];
    if (!n.IsDefined()) return;
    const std::string path = Reader::join(path_, key);
    if (!r_.section(n, path, schema_keys<T>())) return;
    SchemaReader<T> sub(r_, n, path, out_.*m, whole_, context_);
    Schema<T>::visit(sub);
  }

 private:
  // trajectory.file: the CSV's rows, read now (a configuration is whole once read).
  void read_trajectory_file(const YAML::Node& n, const std::string& path,
                            FileTrajectoryParams& out) {
    std::string name;
    r_.string(n_, path_, "file", name);
    if (name.empty()) return;
    const std::string resolved = resolve_beside(
        context_->trajectory_beside.empty() ? whole_.source_path : context_->trajectory_beside,
        name);
    const ConfigReadOptions* o = context_->options;
    if (o != nullptr && o->referenced_file_refusal) {
      if (const auto why = o->referenced_file_refusal(resolved)) {
        r_.error(n.Mark(), path, *why);
        return;
      }
    }
    std::string error;
    const std::optional<std::string> text =
        read_input_file(resolved, kMaxTrajectoryFileBytes, "trajectory file", error);
    if (!text) {
      r_.error(n.Mark(), path, error);
      return;
    }
    std::vector<TrajectorySample> samples;
    std::vector<int> lines;
    if (!parse_trajectory_csv(*text, samples, error, &lines)) {
      r_.error(n.Mark(), path, resolved + ": " + error);
      return;
    }
    out.path = name;
    out.samples = std::move(samples);
    out.lines = std::move(lines);
  }

  Reader& r_;
  const YAML::Node& n_;
  std::string path_;
  S& out_;
  Config& whole_;
  ReadContext own_context_;
  ReadContext* context_;
};

// The one YAML document in text, or nothing (the error reported).
std::optional<YAML::Node> load_document(const std::string& text, Reader& r) {
  YAML::Node root;
  try {
    // A second document is an error: yaml-cpp's Load() would silently ignore it. Counted with
    // at most two parser steps, not LoadAll(), which loops forever on some malformed inputs
    // (found by the config fuzzer).
    std::istringstream stream(text);
    YAML::Parser parser(stream);
    DocumentCounter counter;
    if (parser.HandleNextDocument(counter) && parser.HandleNextDocument(counter) &&
        counter.documents > 1) {
      r.error(counter.second_start, "(document)",
              "a second YAML document (after ---); a config file holds exactly one");
      return std::nullopt;
    }
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    r.error(e.mark, "(document)", "YAML syntax error: " + e.msg);
    return std::nullopt;
  }
  if (!root.IsDefined() || root.IsNull()) {
    r.error(YAML::Mark(), "(document)", "the file is empty; expected a mapping of sections");
    return std::nullopt;
  }
  return root;
}

// cfg.trajectory from the override file's `trajectory:` section, its only key. False if the
// file is not that (the errors reported through tr).
bool read_trajectory_section(Reader& tr, const YAML::Node& troot, Config& cfg,
                             const ConfigReadOptions& options, const std::string& beside) {
  if (!tr.section(troot, "(document)", {"trajectory"})) return false;
  const YAML::Node n = troot["trajectory"];
  if (!n.IsDefined()) {
    tr.error(troot.Mark(), "trajectory",
             "missing: a trajectory file holds one section, trajectory: (as in a config file)");
    return false;
  }
  if (!tr.section(n, "trajectory", schema_keys<TrajectoryConfig>())) return false;
  cfg.trajectory = TrajectoryConfig{};
  ReadContext context;
  context.options = &options;
  context.trajectory_beside = beside;
  SchemaReader<TrajectoryConfig> reader(tr, n, "trajectory", cfg.trajectory, cfg, &context);
  Schema<TrajectoryConfig>::visit(reader);
  return true;
}

}  // namespace

ConfigResult parse_config(const std::string& text, const std::string& name,
                          const ConfigReadOptions& options) {
  return parse_config(text, name, options, nullptr);
}

ConfigResult parse_config(const std::string& text, const std::string& name,
                          const ConfigReadOptions& options, const TrajectoryOverride* trajectory) {
  ConfigResult result;
  Reader r(name, result.errors);
  const std::optional<YAML::Node> root = load_document(text, r);
  if (!root) return result;
  auto cfg = std::make_shared<Config>();
  cfg->source_path = name;
  cfg->hash = fnv1a_hex(text);
  cfg->text = text;
  Reader tr(trajectory != nullptr ? trajectory->path : name, result.errors);
  std::optional<YAML::Node> troot;
  try {
    ReadContext context;
    context.options = &options;
    SchemaReader<Config> reader(r, *root, "(document)", *cfg, *cfg, &context);
    if (!r.section(*root, "(document)", schema_keys<Config>())) return result;
    Schema<Config>::visit(reader);
    for (int i = 0; i < 2; ++i) {
      if (!reader.context().q0_given[static_cast<std::size_t>(i)])
        cfg->hal.comedi.encoder_q0_deg[static_cast<std::size_t>(i)] = cfg->plant.q0_deg(i);
    }
    check_socket_path(r, *root, *cfg);
    check_physical_theta(r, *root, *cfg);
    if (trajectory != nullptr && result.errors.empty()) {
      troot = load_document(trajectory->text, tr);
      if (!troot || !read_trajectory_section(tr, *troot, *cfg, options, trajectory->path))
        return result;
      cfg->trajectory_source = trajectory->path;
      cfg->trajectory_text = trajectory->text;
      cfg->hash = fnv1a_hex(text + '\0' + trajectory->text);
    }
    if (result.errors.empty()) {
      validate_whole(r, *root, troot ? tr : r, troot ? *troot : *root, *cfg);
    }
  } catch (const YAML::Exception& e) {
    (troot ? tr : r).error(e.mark, "(document)", std::string("unreadable: ") + e.what());
  }
  if (result.errors.empty()) result.config = std::move(cfg);
  return result;
}

std::optional<TrajectoryOverride> read_trajectory_override(const std::string& path,
                                                           std::string& error) {
  std::optional<std::string> text =
      read_input_file(path, kMaxConfigBytes, "trajectory file", error);
  if (!text) return std::nullopt;
  return TrajectoryOverride{path, std::move(*text)};
}

std::vector<std::string> check_on_this_host(const Config& c) {
  std::vector<std::string> errors;
  if (!c.socket.group.empty()) {
    group entry{};
    group* g = nullptr;
    std::vector<char> buf(16384);
    const int lookup = getgrnam_r(c.socket.group.c_str(), &entry, buf.data(), buf.size(), &g);
    if (g == nullptr) {
      errors.push_back(printable(
          c.source_path + ": socket.group: no such group on this host: " + c.socket.group +
          (lookup != 0 ? std::string(" (") + std::strerror(lookup) + ")" : std::string()) +
          " (the armctl package creates 'armctl')"));
    }
  }
  return errors;
}

ConfigResult load_config(const std::string& path, const ConfigReadOptions& options) {
  return load_config(path, options, nullptr);
}

ConfigResult load_config(const std::string& path, const ConfigReadOptions& options,
                         const TrajectoryOverride* trajectory) {
  // A configuration is a few kilobytes. A huge file (a wrong path, a log, an attack through
  // `armctl reload FILE`) would stall the supervisor while it parses and, under mlockall,
  // leave its memory locked for good; a FIFO or a device would block or never end: only a
  // regular file of at most kMaxConfigBytes is read (config/input_file.h).
  std::string error;
  const std::optional<std::string> text =
      read_input_file(path, kMaxConfigBytes, "config file", error);
  if (!text) {
    ConfigResult r;
    r.errors.push_back(error);
    return r;
  }
  return parse_config(*text, path, options, trajectory);
}

}  // namespace armctl
