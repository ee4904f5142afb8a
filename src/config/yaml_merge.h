// The comment-keeping YAML merge: a configuration's text with some keys' values replaced or
// inserted and every other line (comments, blank lines, layout) as it was. A merge walks the
// block-mapping key lines and lets its edit replace a key line and its value; keys the file lacks
// are inserted under their section's header or appended as new sections. The result must load
// (parse_config) and carry the change; if it does not, a YAML round trip (which loses the
// comments) is tried for the layouts the walk does not follow (flow mappings, anchors).
#pragma once

#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "config/config.h"

namespace armctl::yaml_merge {

// ---- reading lines ----------------------------------------------------------------------------

// The number of leading spaces.
[[nodiscard]] int indent_of(const std::string& l);
[[nodiscard]] bool blank_or_comment(const std::string& l);
// "  key: rest" -> key, rest; false if the line is not a plain block-mapping key.
[[nodiscard]] bool split_key(const std::string& l, std::string& key, std::string& rest);
// Where a comment starts in s from column `from` (npos if none): a '#' at the start or after a
// blank, outside quotes.
[[nodiscard]] std::size_t comment_start(const std::string& s, std::size_t from = 0);
// n spaces (none if n < 0).
[[nodiscard]] std::string spaces(int n);
// line + comment, the comment at `column` if the line is shorter, else one space after it.
[[nodiscard]] std::string with_comment(std::string line, const std::string& comment,
                                       std::size_t column);

// A flow collection ([...] or {...}) that opens at lines[first][column], possibly over several
// lines: where it closes, and the comments met on the way.
struct FlowComment {
  std::size_t line = 0, column = 0;
  std::string text;  // from the '#'
};
struct FlowSpan {
  std::size_t last = 0;   // the line holding the closing bracket
  std::size_t after = 0;  // the column just after it
  std::vector<FlowComment> comments;
};
[[nodiscard]] std::optional<FlowSpan> flow_span(const std::vector<std::string>& lines,
                                                std::size_t first, std::size_t column);
// The lines after `key:` (at indent ind, line i) that belong to its block value: deeper-indented
// lines, or "- item" lines at the key's indent; blank and comment lines only between them.
// Returns the last such line (i if none).
[[nodiscard]] std::size_t end_of_block(const std::vector<std::string>& lines, std::size_t i,
                                       int ind);
// A block scalar (key: | or key: >) at line i: its lines are the blank or deeper-indented ones
// after it. Returns the last (i if none).
[[nodiscard]] std::size_t end_of_block_scalar(const std::vector<std::string>& lines, std::size_t i,
                                              int ind);

// ---- the walk ---------------------------------------------------------------------------------

// A block-mapping key line as the walk meets it.
struct KeyLine {
  std::size_t index = 0;  // its line in the input
  int indent = 0;
  std::string key;
  std::string rest;    // the text after the colon, comment included
  std::string parent;  // the enclosing keys, dotted ("controller.inverse_dynamics"); "" at the top
  std::size_t depth = 0;  // how many keys enclose it
};

// What replaces a key line and the lines of its value.
struct Replacement {
  std::size_t last = 0;  // the last input line replaced
  std::vector<std::string> lines;
};

// Where a key is in the output (its first occurrence): its line, its indent and its children's
// (-1 until one is seen).
struct Header {
  std::ptrdiff_t line = -1;
  int indent = 0, child_indent = -1;
};

class LineMerge {
 public:
  // The input's lines; a missing final newline is kept missing.
  explicit LineMerge(const std::string& text);

  // Copies every line to the output but those edit replaces; the lines a value of a key continues
  // on (a flow collection over several lines, a block scalar) are copied with it, never read as
  // keys. edit returns nullopt to keep a key line as it is.
  using Edit =
      std::function<std::optional<Replacement>(const std::vector<std::string>&, const KeyLine&)>;
  void walk(const Edit& edit);

  // The key at a dotted path ("controller", "controller.inverse_dynamics"); nullptr if absent.
  [[nodiscard]] const Header* header(const std::string& path) const;
  // The file's own indentation (its first nested key's, relative to the parent); -1 if none.
  [[nodiscard]] int indent_step() const { return indent_step_; }
  [[nodiscard]] std::size_t output_size() const { return out_.size(); }

  // block goes after output line `after` (-1: at the start); inserts at one line keep their order
  // of insertion bottom up (the last inserted ends up first).
  void insert_after(std::ptrdiff_t after, std::vector<std::string> block);
  // block goes at the end, after a blank line unless the text ends with one.
  void append(std::vector<std::string> block);

  // The output with the inserts made.
  [[nodiscard]] std::string text() const;

 private:
  std::vector<std::string> lines_, out_;
  bool trailing_newline_ = false;
  std::map<std::string, Header> headers_;
  int indent_step_ = -1;
  std::vector<std::pair<std::ptrdiff_t, std::vector<std::string>>> inserts_;
  std::vector<std::string> appended_;
};

// ---- the check and the fall-back ---------------------------------------------------------------

// A list to set in the YAML round trip: the key at path (created if absent) as a flow list.
struct TreeList {
  std::vector<std::string> path;  // {"model", "theta"}
  std::vector<double> values;
};
// How the round trip writes the numbers: the shortest text that reads back the same, or 17
// significant digits (yaml-cpp's own form of a double).
enum class TreeNumbers : std::uint8_t { kShortest, kSeventeenDigits };

// "" if text loads (parse_config, `name` naming it) and carries passes; else what is wrong: the
// loader's errors joined with "; ", or carries' answer.
using Carries = std::function<std::string(const Config&)>;
[[nodiscard]] std::string merge_problem(const std::string& text, const std::string& name,
                                        const Carries& carries);

// line_merged if it loads and carries the change; else config_text's YAML round trip with
// `lists` set, if that does (config_text must be a mapping, or nothing); else nullopt with why
// saying what was wrong with line_merged.
[[nodiscard]] std::optional<std::string> checked_merge(const std::string& config_text,
                                                       const std::string& line_merged,
                                                       const std::vector<TreeList>& lists,
                                                       TreeNumbers numbers, const std::string& name,
                                                       const Carries& carries, std::string& why);

}  // namespace armctl::yaml_merge
