#pragma once
// Recoverable failures as values. An Error carries a code that decides the exit status at the CLI and a readable
// reason that names the file, the line or the parameter at fault.

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace host {

enum class ErrorCode {
    BadInput,  ///< the user's file, parameter or query is wrong (CLI exit code 2)
    Runtime,   ///< the machine or a library failed (CLI exit code 1)
    Cancelled, ///< the caller asked the stage to stop (CLI exit code 1)
};

struct Error {
    ErrorCode code = ErrorCode::Runtime;
    std::string message;

    static Error badInput(std::string msg) { return {ErrorCode::BadInput, std::move(msg)}; }
    static Error runtime(std::string msg) { return {ErrorCode::Runtime, std::move(msg)}; }
    static Error cancelled(std::string msg = "cancelled") { return {ErrorCode::Cancelled, std::move(msg)}; }

    /// The same error with a context prefix, e.g. the file name: "scan.ply: line 12: ...".
    Error withContext(const std::string& where) const { return {code, where + ": " + message}; }
};

/// A value or an error, never both and never neither.
template <class T> class [[nodiscard]] Result {
  public:
    Result(T value) : m_v(std::move(value)) {}
    Result(Error error) : m_v(std::move(error)) {}

    bool ok() const { return std::holds_alternative<T>(m_v); }
    explicit operator bool() const { return ok(); }

    T& value() & {
        assert(ok());
        return std::get<T>(m_v);
    }
    const T& value() const& {
        assert(ok());
        return std::get<T>(m_v);
    }
    T&& value() && {
        assert(ok());
        return std::get<T>(std::move(m_v));
    }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }

    const Error& error() const {
        assert(!ok());
        return std::get<Error>(m_v);
    }

  private:
    std::variant<T, Error> m_v;
};

/// Result of a stage that returns nothing but can fail.
struct Ok {};
using Status = Result<Ok>;

} // namespace host

/// Propagates an error from an expression returning Result<...>: WS_TRY(status_expression);
#define WS_TRY(expr)                                                                                                   \
    do {                                                                                                               \
        auto ws_try_result_ = (expr);                                                                                  \
        if (!ws_try_result_.ok()) return ws_try_result_.error();                                                       \
    } while (0)
