// Text that reaches a terminal or a JSON document: file names, PCD keywords and model names come
// from outside and may hold any bytes (docs/RELIABILITY.md, "Text from outside").
#pragma once

#include <string>
#include <string_view>

namespace fg {

/// True when `s` is well-formed UTF-8 (no overlong forms, no surrogates, nothing beyond U+10FFFF).
bool isValidUtf8(std::string_view s);

/// `s` made safe to print on one line: well-formed UTF-8 is kept, control characters (U+0000-U+001F,
/// U+007F) and every byte that is not part of well-formed UTF-8 become the four characters `\xNN`,
/// and a backslash stays a backslash. The result is valid UTF-8 with no control character in it.
std::string printable(std::string_view s);

/// The problem with `name` as a plain file name (a model's name, the cloud a model names), or "" when
/// there is none: not empty, not "." or "..", no '/', no control character, valid UTF-8, at most 200
/// bytes (the model's cloud NAME.pcd and the writer's temporary name must fit NAME_MAX).
std::string plainNameProblem(std::string_view name);

}  // namespace fg
