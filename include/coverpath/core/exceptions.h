#pragma once
//! \file exceptions.h
//! The one place where coverpath's exceptions live.
//!
//! Bad input and broken invariants throw a coverpath::Error whose message a user
//! can act on: it names the file or option, says what is wrong and what to do.
//! Expected failures (an unreachable pose, a planner timeout) are status values
//! in result structs, never exceptions. Every kind maps to one documented exit
//! code of the `coverpath` tool (docs/cli.md).

#include <stdexcept>
#include <string>

namespace coverpath {

//! What went wrong, coarse enough to pick an exit code from.
enum class ErrorKind : int {
  kInternal = 1,          //!< a bug: an invariant of ours broke
  kUsage = 2,             //!< bad command line or option value
  kFileNotFound = 10,     //!< the input path does not exist
  kNotAFile = 11,         //!< the input path is a directory or a special file
  kFileUnreadable = 12,   //!< the file exists but cannot be opened or read
  kUnsupportedFormat = 13,//!< not a mesh format we read, or not a mesh at all
  kMalformedFile = 14,    //!< a mesh format, but truncated or syntactically broken
  kSizeLimit = 15,        //!< the file claims more data than it holds or than we accept
  kInvalidMesh = 16,      //!< parsed, but the data is unusable (NaN, index out of range)
  kEmptyMesh = 17,        //!< no triangles at all
  kOutputExists = 20,     //!< the output folder is not empty and --force was not given
  kOutputFailed = 21,     //!< an output could not be written
  kInvalidOption = 22,    //!< an algorithm option is out of its range
  kBadCell = 23,          //!< the robot cell file is unreadable, malformed or has a bad key
  kRefused = 24,          //!< the job cannot make sense for this part as given (coarser than the nozzle, beyond the arm's reach)
  kBadManifest = 25,      //!< a batch's manifest is unreadable or has a bad line or key
  kPartsNotPlanned = 26,  //!< a batch finished, but some of its parts were refused or failed (batch.json says why)
};

//! Exit code of the command-line tool for an error kind.
constexpr int exit_code(ErrorKind kind) { return static_cast<int>(kind); }

//! Short stable name of an error kind, used in JSON error output.
const char* to_string(ErrorKind kind);

//! Base of every exception coverpath throws on purpose.
class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message)
      : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const noexcept { return kind_; }

 private:
  ErrorKind kind_;
};

//! Thrown for problems with an input file: missing, unreadable, malformed.
class InputError : public Error {
 public:
  using Error::Error;
};

//! Thrown when an output cannot be written or would overwrite something.
class OutputError : public Error {
 public:
  using Error::Error;
};

//! Thrown for a robot cell file that cannot be used; names the key.
class CellError : public Error {
 public:
  explicit CellError(const std::string& message) : Error(ErrorKind::kBadCell, message) {}
};

//! Thrown before any expensive stage for a job that cannot make sense: the
//! message names the reason and the fix.
class RefusedError : public Error {
 public:
  explicit RefusedError(const std::string& message) : Error(ErrorKind::kRefused, message) {}
};

//! Thrown for an option value outside its documented range.
class OptionError : public Error {
 public:
  explicit OptionError(const std::string& message) : Error(ErrorKind::kInvalidOption, message) {}
};

}  // namespace coverpath
