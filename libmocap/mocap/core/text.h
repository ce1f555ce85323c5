#pragma once

// Quoting a file's own text in a message (issue 15): a message is one line, so whatever a file
// holds (a whole garbage file on one line, binary bytes, control characters) is shown as a short,
// printable excerpt.

#include <cstddef>
#include <string>
#include <string_view>

namespace mocap {

// The start of `text` in single quotes, at most `max_chars` characters shown, ending in "..."
// when cut. Valid UTF-8 letters are kept; control characters, DEL and bytes that are not valid
// UTF-8 are written as \xNN (tab as \t; an escape counts as its length, so binary shows fewer
// bytes), so the result is one short printable line whatever the input.
// Excerpt("580px") == "'580px'", Excerpt(std::string(1000, 'a')) == "'aaaa...a...'" (40 + "...").
std::string Excerpt(std::string_view text, size_t max_chars = 40);

// `name` as it is when it is a plain name (ASCII letters, digits, '_', '-', '.', '[', ']', at
// most max_chars of them), else Excerpt(name): for keys and names that messages show unquoted
// ("rig.yaml:3: cameras[0].colour: unknown key").
std::string NameOrExcerpt(std::string_view name, size_t max_chars = 40);

// True when `text` is one line of printable characters (valid UTF-8, no control characters):
// what every Status message must be.
bool IsPrintableLine(std::string_view text);

}  // namespace mocap
