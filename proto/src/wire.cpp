#include "trajlut/proto/wire.h"

namespace trajlut::proto {

std::string encode(Envelope& envelope) {
  envelope.set_protocol_version(kProtocolVersion);
  std::string bytes;
  envelope.SerializeToString(&bytes);
  return bytes;
}

Decoded decode(const void* data, std::size_t size, std::size_t max_bytes) {
  Decoded out;
  if (size > max_bytes) {
    out.status = DecodeStatus::kOversized;
    out.reason = "message of " + std::to_string(size) + " bytes exceeds the limit of " +
                 std::to_string(max_bytes) + " bytes";
    return out;
  }
  // The parser's own limit is INT_MAX; our cap above is far below it.
  if (!out.envelope.ParseFromArray(data, static_cast<int>(size))) {
    out.status = DecodeStatus::kMalformed;
    out.reason = "payload of " + std::to_string(size) + " bytes is not a valid Envelope";
    return out;
  }
  if (out.envelope.protocol_version() != kProtocolVersion) {
    out.status = DecodeStatus::kVersionMismatch;
    out.reason = "protocol version " + std::to_string(out.envelope.protocol_version()) +
                 " not supported; this peer speaks version " + std::to_string(kProtocolVersion);
    return out;
  }
  if (out.envelope.body_case() == Envelope::BODY_NOT_SET) {
    out.status = DecodeStatus::kUnknownCommand;
    out.reason = "envelope carries no known command (unknown or missing body)";
    return out;
  }
  out.status = DecodeStatus::kOk;
  return out;
}

ErrorCode error_code_for(DecodeStatus status) {
  switch (status) {
    case DecodeStatus::kOversized: return ERROR_OVERSIZED;
    case DecodeStatus::kMalformed: return ERROR_MALFORMED;
    case DecodeStatus::kVersionMismatch: return ERROR_VERSION_MISMATCH;
    case DecodeStatus::kUnknownCommand: return ERROR_UNKNOWN_COMMAND;
    case DecodeStatus::kOk: break;
  }
  return ERROR_UNSPECIFIED;
}

Envelope make_error(ErrorCode code, const std::string& reason) {
  Envelope env;
  env.mutable_error()->set_code(code);
  env.mutable_error()->set_reason(reason);
  return env;
}

}  // namespace trajlut::proto
