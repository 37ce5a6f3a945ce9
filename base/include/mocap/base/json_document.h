// SPDX-License-Identifier: MIT
// JSON inputs of the suite (MakeHuman .mhskel/.mhw, retarget and diff maps, VAT sidecars) are
// parsed here, so that every one of them reports a syntax error the same way: at the byte where
// the parser stopped (the last byte it read: the offending byte, or the last byte of the
// offending token; a number too large for a double at its first byte), as a 0-based byte offset
// and as line:column, with nlohmann-json's reason.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string_view>

#include "mocap/base/diagnostics.h"

namespace mocap {

// Members keep their file order (bones, joint pairs and weights are read in the order written).
using JsonDocument = nlohmann::ordered_json;

// The document in `text`, or nullopt with an error `code` located in `file_name`: at the byte of
// a syntax error (above), or at the root ("") when the top level is not an object.
std::optional<JsonDocument> ParseJsonObject(std::string_view text, std::string_view file_name, DiagCode code,
                                            Diagnostics& diagnostics);

}  // namespace mocap
