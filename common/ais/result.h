#pragma once
// Typed results for the AIS adapter's hot paths (validate, decode, encode): a bad field is a
// value, not an exception, so a service drops the one sample, counts it and goes on
// (style.md "Two kinds of check"). FieldError names the field and the value; building its
// message is the only part that allocates, and only when asked for.

#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace alongside::ais {

/// One rejected field. `field` and `expected` point at string literals (static storage).
struct FieldError {
  std::string_view field;     ///< "Type.field", e.g. "PositionReport.latitude_deg"
  double value = 0.0;         ///< the offending value (a string's length or character code)
  std::string_view expected;  ///< e.g. "[-90, 90], or 91 (n/a)"

  /// "PositionReport.latitude_deg = 95.5: expected [-90, 90], or 91 (n/a)".
  std::string message() const;
  bool operator==(const FieldError&) const = default;
};

/// Either a T or the FieldError that prevented it (std::expected is C++23).
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}           // NOLINT(google-explicit-constructor)
  Result(FieldError error) : v_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  /// Precondition ok() (std::bad_variant_access otherwise: a caller bug, not bad data).
  const T& value() const& { return std::get<0>(v_); }
  T& value() & { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  /// Precondition !ok().
  const FieldError& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, FieldError> v_;
};

/// validate(): std::nullopt-like success for functions with nothing to return.
struct Valid {
  bool operator==(const Valid&) const = default;
};
using Validation = Result<Valid>;

}  // namespace alongside::ais
