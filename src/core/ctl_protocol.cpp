// parryd's reading of a control request, include/parry/ctl_protocol.hpp.
#include "parry/ctl_protocol.hpp"

#include <cstring>

namespace parry::ctl {

const char* result_name(Result r) {
    switch (r) {
        case Result::kOk: return "ok";
        case Result::kBadRequest: return "bad-request";
        case Result::kClearRefused: return "clear-refused";
        case Result::kNotInFault: return "not-in-fault";
        case Result::kNoAnswer: return "no-answer";
    }
    return "?";
}

Result parse_request(const void* bytes, std::size_t size, Request& out) {
    if (bytes == nullptr || size != sizeof(Request)) return Result::kBadRequest;
    Request request;
    std::memcpy(&request, bytes, sizeof request);
    if (request.magic != kMagic || request.version != kVersion) return Result::kBadRequest;
    switch (request.command) {
        case Command::kStatus:
        case Command::kStats:
        case Command::kClearFault: out = request; return Result::kOk;
    }
    return Result::kBadRequest;
}

}  // namespace parry::ctl
