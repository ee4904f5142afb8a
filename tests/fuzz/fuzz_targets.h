// The bodies of the libFuzzer targets, as plain functions so that two callers share them: the
// libFuzzer entry points (tests/fuzz/*_fuzzer.cpp, built by scripts/fuzz with ASan and UBSan)
// trap on a broken contract, and the unit suite (tests/unit/fuzz/test_fuzz_regressions.cpp) runs
// them over the seed corpus and tests/fuzz/regressions/ and fails the test instead. Each feeds
// one input to the code under test and checks that code's contract, not only that it returns.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace armctl::fuzz {

// Each returns "" when the contract held for this input, else what was broken.

// parse_config: exactly one of a Config and a list of errors; every error names the file. The
// same text read as an identified-theta fragment (parse_theta_fragment) and merged into
// (merge_theta): IdentifyError naming the file, or a result that holds (positive theta; a
// merged file that loads with exactly the merged theta).
[[nodiscard]] std::string fuzz_config(const std::uint8_t* data, std::size_t size);

// parse_request on one line as the daemon receives it: either a Request with a known command
// (and a file only for reload) that survives the client's own encoding, or an error message,
// never both or neither; the error's reply is one line of valid JSON that decodes back to the
// message.
[[nodiscard]] std::string fuzz_request(const std::uint8_t* data, std::size_t size);

// parse_telemetry_csv, then the figures of merit of `armctl report` (compute_run_metrics) on
// what it returned: either rows with known states and fault codes, or a std::runtime_error
// naming the file (and a line that exists); the metrics' counts agree with the rows.
[[nodiscard]] std::string fuzz_telemetry(const std::uint8_t* data, std::size_t size);

// RequestFramer, as the daemon feeds it from recv(): the input's first byte sets the line limit
// (1..32 bytes, so that short inputs reach it), the second the chunk sizes, the rest is the
// stream. The items must equal those of a plain split of the whole stream at '\n' (a line within
// the limit as itself, a longer one, finished or not, as one refusal), whatever the chunking;
// the framer never holds more than the limit.
[[nodiscard]] std::string fuzz_framer(const std::uint8_t* data, std::size_t size);

// The contract checks, exposed for the unit suite's tests of the checks themselves.
// RFC 3629: no overlong forms, no surrogates, nothing beyond U+10FFFF.
[[nodiscard]] bool fz_is_utf8(std::string_view s);
// "" if `what` is a telemetry error of the right form for `text`: "fuzz.csv: ..." (the file
// as a whole) or "fuzz.csv:N: ..." with a line N that exists and is not the header.
[[nodiscard]] std::string fz_check_telemetry_error(const std::string& what,
                                                   const std::string& text);

struct Target {
  const char* name;  // the directory under tests/fuzz/corpus/ and tests/fuzz/regressions/
  std::string (*run)(const std::uint8_t* data, std::size_t size);
};
inline constexpr Target kTargets[] = {{"config", fuzz_config},
                                      {"request", fuzz_request},
                                      {"framer", fuzz_framer},
                                      {"telemetry", fuzz_telemetry}};

// For the libFuzzer entry points: a broken contract is a crash, so libFuzzer saves the input.
inline void trap_on_violation(const std::string& violation) {
  if (violation.empty()) return;
  std::fprintf(stderr, "contract violated: %s\n", violation.c_str());
  __builtin_trap();
}

}  // namespace armctl::fuzz
