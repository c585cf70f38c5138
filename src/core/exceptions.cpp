#include "coverpath/core/exceptions.h"

namespace coverpath {

const char* to_string(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kInternal: return "internal";
    case ErrorKind::kUsage: return "usage";
    case ErrorKind::kFileNotFound: return "file_not_found";
    case ErrorKind::kNotAFile: return "not_a_file";
    case ErrorKind::kFileUnreadable: return "file_unreadable";
    case ErrorKind::kUnsupportedFormat: return "unsupported_format";
    case ErrorKind::kMalformedFile: return "malformed_file";
    case ErrorKind::kSizeLimit: return "size_limit";
    case ErrorKind::kInvalidMesh: return "invalid_mesh";
    case ErrorKind::kEmptyMesh: return "empty_mesh";
    case ErrorKind::kOutputExists: return "output_exists";
    case ErrorKind::kOutputFailed: return "output_failed";
    case ErrorKind::kInvalidOption: return "invalid_option";
    case ErrorKind::kBadCell: return "bad_cell";
    case ErrorKind::kRefused: return "refused";
    case ErrorKind::kBadManifest: return "bad_manifest";
    case ErrorKind::kPartsNotPlanned: return "parts_not_planned";
  }
  return "unknown";
}

}  // namespace coverpath
