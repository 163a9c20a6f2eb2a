// Status and Expected<T>: hrad's one error model for everything that can fail
// for reasons outside the program (bad input, I/O, corrupt data). Program
// invariants are checked with assert/HRAD_CHECK instead. No exception crosses
// a module boundary.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace hrad {

enum class StatusCode {
  kOk = 0,
  kInvalidInput,  // malformed or out-of-range user data (file, option)
  kIoError,       // the operating system refused a read or write
  kCorrupt,       // stored data failed a check (magic, checksum, size)
  kUnsupported,   // valid input that hrad does not handle
  kNoSpace,       // a store or disk is full (the data committed before is intact)
  kRetry,         // a transient condition was repaired (a store's map grown): redo the whole transaction
  kInternal,      // a bug: should never be seen by a user
};

// A cheap value: ok, or a code with a message meant for the user. Messages
// name the file and the problem ("scene.glb: accessor 3: ...").
class [[nodiscard]] Status {
 public:
  Status() = default;
  static Status Ok() { return Status(); }
  static Status InvalidInput(std::string msg) { return {StatusCode::kInvalidInput, std::move(msg)}; }
  static Status IoError(std::string msg) { return {StatusCode::kIoError, std::move(msg)}; }
  static Status Corrupt(std::string msg) { return {StatusCode::kCorrupt, std::move(msg)}; }
  static Status Unsupported(std::string msg) { return {StatusCode::kUnsupported, std::move(msg)}; }
  static Status NoSpace(std::string msg) { return {StatusCode::kNoSpace, std::move(msg)}; }
  static Status Retry(std::string msg) { return {StatusCode::kRetry, std::move(msg)}; }
  static Status Internal(std::string msg) { return {StatusCode::kInternal, std::move(msg)}; }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // Returns a copy whose message is "prefix: message" (adds context such as a file name).
  Status WithPrefix(const std::string& prefix) const {
    return ok() ? *this : Status(code_, prefix + ": " + message_);
  }
  // Returns a copy of the same code with another message.
  Status WithMessage(std::string msg) const { return ok() ? *this : Status(code_, std::move(msg)); }

 private:
  Status(StatusCode code, std::string msg) : code_(code), message_(std::move(msg)) {}
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

// Either a value or a non-ok Status. REQUIRES: constructed from a non-ok Status
// only; value() only when ok().
template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : data_(std::move(value)) {}  // NOLINT: implicit on purpose
  Expected(Status status) : data_(std::move(status)) {  // NOLINT
    assert(!std::get<Status>(data_).ok());
  }
  bool ok() const { return std::holds_alternative<T>(data_); }
  explicit operator bool() const { return ok(); }
  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(data_);
  }
  T& value() & { return std::get<T>(data_); }
  const T& value() const& { return std::get<T>(data_); }
  T&& value() && { return std::get<T>(std::move(data_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<T, Status> data_;
};

}  // namespace hrad

// Returns early from a function returning Status or Expected<T>.
#define HRAD_RETURN_IF_ERROR(expr)         \
  do {                                     \
    ::hrad::Status _hrad_st = (expr);      \
    if (!_hrad_st.ok()) return _hrad_st;   \
  } while (0)
