#include "mocap/core/text.h"

namespace mocap {

namespace {

// Length of the valid UTF-8 sequence at text[i] (a printable code point: no C1 controls), or 0.
size_t Utf8Length(std::string_view text, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = byte(i);
  size_t length = 0;
  unsigned min = 0;
  unsigned code = 0;
  if (c >= 0xc2 && c <= 0xdf) {
    length = 2, min = 0x80, code = c & 0x1f;
  } else if (c >= 0xe0 && c <= 0xef) {
    length = 3, min = 0x800, code = c & 0x0f;
  } else if (c >= 0xf0 && c <= 0xf4) {
    length = 4, min = 0x10000, code = c & 0x07;
  } else {
    return 0;
  }
  if (i + length > text.size()) return 0;
  for (size_t k = 1; k < length; ++k) {
    if ((byte(i + k) & 0xc0) != 0x80) return 0;
    code = (code << 6) | (byte(i + k) & 0x3f);
  }
  if (code < min || code > 0x10ffff || (code >= 0xd800 && code <= 0xdfff)) return 0;
  if (code >= 0x80 && code < 0xa0) return 0;                     // C1 control characters
  if (code == 0x2028 || code == 0x2029 || code == 0x85) return 0;  // line and paragraph separators
  return length;
}

}  // namespace

std::string Excerpt(std::string_view text, size_t max_chars) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "'";
  size_t shown = 0;  // characters written so far (an escape counts as its length)
  size_t i = 0;
  while (i < text.size()) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    std::string piece;
    size_t length = 1;
    if (c >= 0x20 && c < 0x7f) {
      piece.assign(1, static_cast<char>(c));
    } else if (c == '\t') {
      piece = "\\t";
    } else if (const size_t utf8 = c >= 0x80 ? Utf8Length(text, i) : 0; utf8 > 0) {
      piece.assign(text.substr(i, utf8));
      length = utf8;
    } else {
      piece = {'\\', 'x', kHex[c >> 4], kHex[c & 15]};
    }
    const size_t width = piece[0] == '\\' ? piece.size() : 1;
    if (shown + width > max_chars) break;
    out += piece;
    shown += width;
    i += length;
  }
  if (i < text.size()) out += "...";
  out.push_back('\'');
  return out;
}

std::string NameOrExcerpt(std::string_view name, size_t max_chars) {
  bool plain = !name.empty() && name.size() <= max_chars;
  for (const char c : name) {
    plain = plain && ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '_' || c == '-' || c == '.' || c == '[' || c == ']');
  }
  return plain ? std::string(name) : Excerpt(name, max_chars);
}

bool IsPrintableLine(std::string_view text) {
  for (size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      ++i;
    } else if (const size_t length = c >= 0x80 ? Utf8Length(text, i) : 0; length > 0) {
      i += length;
    } else {
      return false;
    }
  }
  return true;
}

}  // namespace mocap
