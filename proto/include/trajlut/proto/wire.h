#pragma once
// One frame = one serialized Envelope (see proto/PROTOCOL.md).  encode() stamps
// the protocol version; decode() is the single place incoming bytes are checked:
// size, parse, version, known body.  A daemon never trusts a peer's frame.
#include <cstddef>
#include <cstdint>
#include <string>

#include "trajlut/proto/messages.pb.h"

namespace trajlut::proto {

inline constexpr std::uint32_t kProtocolVersion = PROTOCOL_VERSION;
// Default cap on one payload: a scenario with its URDFs is well below this; a
// result with 100 via points x 7 joints is ~10 KiB.
inline constexpr std::size_t kDefaultMaxMessageBytes = 16u << 20;

enum class DecodeStatus { kOk, kOversized, kMalformed, kVersionMismatch, kUnknownCommand };

struct Decoded {
  DecodeStatus status = DecodeStatus::kMalformed;
  std::string reason;  // empty when kOk
  Envelope envelope;
};

// Sets envelope.protocol_version and serializes.
std::string encode(Envelope& envelope);
Decoded decode(const void* data, std::size_t size, std::size_t max_bytes);

// The ErrorCode a rejected decode is answered with.
ErrorCode error_code_for(DecodeStatus status);
Envelope make_error(ErrorCode code, const std::string& reason);

}  // namespace trajlut::proto
