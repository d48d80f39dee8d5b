#pragma once
/// @file
/// The two steps of a light XML scan that heft's URDF and MJCF readers share (not a parser): which
/// markup after a '<' is not an element tag, and where an element tag ends.

#include <cstddef>
#include <optional>
#include <string_view>

namespace heft {

/// Markup that is not an element: a comment, CDATA, a processing instruction or a declaration.
struct XmlSkippedSection {
  std::size_t body = 0;       ///< where its content starts (after "<!--", "<![CDATA[", "<?" or "<!")
  std::string_view end_mark;  ///< what ends it: "-->", "]]>", "?>" or ">"
};

/// For the '<' at xml[lt]: the section it opens when that is not an element tag, else nullopt.
inline std::optional<XmlSkippedSection> XmlSkippedSectionAt(std::string_view xml, std::size_t lt) noexcept {
  const std::string_view rest = xml.substr(lt);
  if (rest.substr(0, 4) == "<!--") return XmlSkippedSection{lt + 4, "-->"};
  if (rest.substr(0, 9) == "<![CDATA[") return XmlSkippedSection{lt + 9, "]]>"};
  if (rest.substr(0, 2) == "<?") return XmlSkippedSection{lt + 2, "?>"};
  if (rest.substr(0, 2) == "<!") return XmlSkippedSection{lt + 2, ">"};
  return std::nullopt;
}

/// The position of the '>' that ends the tag opened by the '<' at xml[lt] (a quoted attribute value
/// may hold '>'), or xml.size() when the text ends first.
inline std::size_t XmlTagEnd(std::string_view xml, std::size_t lt) noexcept {
  std::size_t k = lt + 1;
  char quote = 0;
  for (; k < xml.size(); ++k) {
    const char c = xml[k];
    if (quote != 0) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '>') {
      break;
    }
  }
  return k;
}

}  // namespace heft
