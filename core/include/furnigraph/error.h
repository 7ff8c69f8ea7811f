// FurniGraph core: the one error policy (docs/ARCHITECTURE.md, "Errors").
//
// Core reports failures only by throwing these types; it never prints, aborts or exits.
// Every message names the file (or parameter) and the problem on one line, so that the
// applications can show it as it is. app/ maps the kinds to exit codes:
//   InputError -> 2 (bad input file, bad parameter, output exists without --force)
//   OutputError -> 3 (an output could not be written; the previous file is intact)
//   CancelledError -> 130, anything else -> 1.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

#include "furnigraph/text.h"

namespace fg {

class Error : public std::runtime_error {
 public:
  /// `subject` is the file path or parameter name the message is about (may be empty). Both are kept
  /// printable (fg::printable): a file name or a file's bytes cannot put a control character or
  /// broken UTF-8 on the terminal, nor split the one-line message.
  Error(const std::string& subject, const std::string& problem) : Error(printable(subject), printable(problem), 0) {}
  const std::string& subject() const noexcept { return subject_; }
  const std::string& problem() const noexcept { return problem_; }

 private:
  Error(std::string subject, std::string problem, int)
      : std::runtime_error(subject.empty() ? problem : subject + ": " + problem),
        subject_(std::move(subject)),
        problem_(std::move(problem)) {}
  std::string subject_;
  std::string problem_;
};

/// The input (a file, its contents, or a parameter value) is unusable. Exit code 2.
class InputError : public Error {
 public:
  using Error::Error;
};

/// An output could not be written. Exit code 3.
class OutputError : public Error {
 public:
  using Error::Error;
};

/// The user cancelled a long operation through its Progress. Exit code 130.
class CancelledError : public Error {
 public:
  CancelledError() : Error("", "cancelled") {}
};

}  // namespace fg
