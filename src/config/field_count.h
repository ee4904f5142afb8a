// The number of members of an aggregate (a config section), at compile time: the largest n for
// which T{x1, ..., xn} compiles with placeholders convertible to anything. Used where code must
// name every field of a section (the reload classification): a static_assert on the count
// breaks the build when a field is added and not yet classified, instead of letting it through
// silently.
#pragma once

#include <cstddef>

namespace armctl {

namespace field_count_detail {
struct AnyField {
  template <class T>
  operator T() const;  // NOLINT(google-explicit-constructor): only ever in unevaluated contexts
};
}  // namespace field_count_detail

template <class T, class... Fields>
[[nodiscard]] constexpr std::size_t field_count() {
  using field_count_detail::AnyField;
  if constexpr (requires { T{Fields{}..., AnyField{}}; }) {
    return field_count<T, Fields..., AnyField>();
  } else {
    return sizeof...(Fields);
  }
}

}  // namespace armctl
