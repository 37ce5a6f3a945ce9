// SPDX-License-Identifier: MIT
#include "mocap/view/viewer_page.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cstring>

namespace mocap::view {
namespace embedded {
// Generated at build time by embed.cmake (CMakeLists.txt): three.js's ES module (empty when it
// was missing at configure time) and the viewer's own script, src/viewer.js.
extern const unsigned char three_js[];
extern const size_t three_js_size;
extern const unsigned char viewer_js[];
extern const size_t viewer_js_size;
}  // namespace embedded

namespace {

std::string_view Embedded(const unsigned char* bytes, size_t size) {
  return {reinterpret_cast<const char*>(bytes), size};
}
std::string_view ThreeSource() { return Embedded(embedded::three_js, embedded::three_js_size); }
std::string_view ViewerSource() { return Embedded(embedded::viewer_js, embedded::viewer_js_size); }

// RFC 4648 base64 with padding of the array's bytes (little-endian on every platform we build:
// the page reads them with Float32Array/Uint32Array, which use the machine's order, little-endian
// on every browser's hardware).
template <class T>
std::string Base64(const std::vector<T>& values) {
  static_assert(sizeof(T) == 4);
  static constexpr char kTable[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* bytes = reinterpret_cast<const unsigned char*>(values.data());
  const size_t n = values.size() * sizeof(T);
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (size_t i = 0; i < n; i += 3) {
    uint32_t v = uint32_t{bytes[i]} << 16;
    if (i + 1 < n) v |= uint32_t{bytes[i + 1]} << 8;
    if (i + 2 < n) v |= bytes[i + 2];
    out.push_back(kTable[(v >> 18) & 63]);
    out.push_back(kTable[(v >> 12) & 63]);
    out.push_back(i + 1 < n ? kTable[(v >> 6) & 63] : '=');
    out.push_back(i + 2 < n ? kTable[v & 63] : '=');
  }
  return out;
}

std::string HtmlEscape(std::string_view text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// Whether `text` holds "</script" in any case: it would close the inline script early.
bool ClosesScript(std::string_view text) {
  static constexpr std::string_view kTag = "</script";
  for (size_t at = text.find("</"); at != std::string_view::npos; at = text.find("</", at + 1)) {
    const std::string_view rest = text.substr(at, kTag.size());
    if (std::equal(rest.begin(), rest.end(), kTag.begin(), kTag.end(),
                   [](char a, char b) { return std::tolower(static_cast<unsigned char>(a)) == b; })) {
      return true;
    }
  }
  return false;
}

// The page's look: the canvas fills the window, the controls bar sits at its bottom.
constexpr std::string_view kStyle = R"(
html, body { margin: 0; height: 100%; overflow: hidden; font: 13px/1.4 sans-serif; background: #f3f3f1; }
#view { position: absolute; inset: 0 0 44px 0; }
#bar { position: absolute; left: 0; right: 0; bottom: 0; height: 44px; display: flex; gap: 10px;
       align-items: center; padding: 0 10px; background: #e4e4e0; box-sizing: border-box; }
#scrub { flex: 1; }
#frame-text { font-variant-numeric: tabular-nums; min-width: 16em; }
#units { color: #555; }
.label { position: absolute; transform: translate(-50%, -100%); padding: 1px 6px; background: #fffc;
         border-radius: 3px; pointer-events: none; white-space: nowrap; }
#tooltip { position: absolute; padding: 2px 6px; background: #222; color: #fff; border-radius: 3px;
           pointer-events: none; white-space: nowrap; }
)";

// three.js's module source with its closing `export{a as B,...}` turned into
// `const mocapThree={B:a,...};`, so that code after it in the same inline module can use it.
bool InlineModule(std::string_view module_source, std::string& out, std::string& error) {
  // The closing statement of three's build: export{a as B,c as D,...}; (names never contain
  // commas or braces). Anything else, or a "</script", means a build we do not know.
  const size_t start = module_source.rfind("export{");
  const size_t close = start == std::string_view::npos ? start : module_source.find('}', start);
  if (close == std::string_view::npos) {
    error = "three.js: no closing export{...} statement in the module";
    return false;
  }
  if (ClosesScript(module_source)) {
    error = "three.js: the module contains </script and cannot be inlined";
    return false;
  }
  std::string members;
  const std::string_view list = module_source.substr(start + 7, close - start - 7);
  for (size_t begin = 0; begin < list.size();) {
    size_t end = list.find(',', begin);
    if (end == std::string_view::npos) end = list.size();
    const std::string_view item = list.substr(begin, end - begin);
    const size_t as = item.find(" as ");
    const std::string_view local = as == std::string_view::npos ? item : item.substr(0, as);
    const std::string_view exported = as == std::string_view::npos ? item : item.substr(as + 4);
    members += (members.empty() ? "" : ",") + std::string(exported) + ":" + std::string(local);
    begin = end + 1;
  }
  out = std::string(module_source.substr(0, start)) + "const mocapThree={" + members + "}" +
        std::string(module_source.substr(close + 1));
  return true;
}

}  // namespace

bool HasThreeJs() { return embedded::three_js_size > 0; }

std::string ThreeJsVersion() {
  // three.module.min.js opens with its license comment, then `const t="160",...` (REVISION).
  const std::string_view source = ThreeSource();
  const size_t comment_end = source.find("*/");
  if (comment_end == std::string_view::npos) return {};
  const size_t quote = source.find('"', comment_end);
  const size_t end = quote == std::string_view::npos ? quote : source.find('"', quote + 1);
  if (end == std::string_view::npos || end - quote > 8) return {};
  return std::string(source.substr(quote + 1, end - quote - 1));
}

uint64_t DataBytes(const ViewSpec& spec) {
  uint64_t bytes = 0;
  for (const ViewMotion& m : spec.motions) {
    bytes += 4 * (m.joints.size() + m.sites.size() + m.vertices.size() + m.triangles.size());
  }
  return bytes;
}

std::string DataJson(const ViewSpec& spec) {
  nlohmann::ordered_json data;
  data["format"] = "mocap-view-1";
  data["title"] = spec.title;
  data["unit"] = spec.unit;
  data["frame_time"] = spec.frame_time_s;
  data["frame_count"] = spec.motions.empty() ? 0 : spec.motions.front().frames.size();
  data["motions"] = nlohmann::ordered_json::array();
  for (const ViewMotion& m : spec.motions) {
    nlohmann::ordered_json motion;
    motion["label"] = m.label;
    motion["names"] = m.names;
    motion["parents"] = m.parents;
    motion["site_parents"] = m.site_parents;
    motion["frames"] = m.frames;
    motion["times"] = m.times_s;
    motion["joints"] = Base64(m.joints);
    motion["sites"] = Base64(m.sites);
    const size_t frames = std::max<size_t>(m.frames.size(), 1);
    motion["vertex_count"] = m.vertices.size() / 3 / frames;
    motion["vertices"] = Base64(m.vertices);
    motion["triangles"] = Base64(m.triangles);
    data["motions"].push_back(std::move(motion));
  }
  // Names from Latin-1 files are not UTF-8: replaced (U+FFFD) rather than refused. '<' only
  // occurs inside JSON strings, where \u003c says the same and cannot close the script element.
  const std::string text = data.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

bool ViewerPage(const ViewSpec& spec, std::string& html, std::string& error) {
  if (!HasThreeJs()) {
    error = "three.js was not installed at build time";
    return false;
  }
  std::string three;
  if (!InlineModule(ThreeSource(), three, error)) return false;
  const size_t frames = spec.motions.empty() ? 0 : spec.motions.front().frames.size();
  const std::string last = std::to_string(frames == 0 ? 0 : frames - 1);
  html.clear();
  html += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
          "<meta name=\"generator\" content=\"mocap view, three.js r" + HtmlEscape(ThreeJsVersion()) + "\">\n<title>" +
          HtmlEscape(spec.title) +
          " - mocap view</title>\n<style>" + std::string(kStyle) + "</style>\n</head>\n<body>\n";
  html += "<div id=\"view\"></div>\n<div id=\"labels\"></div>\n<div id=\"tooltip\" hidden></div>\n";
  html += "<div id=\"bar\"><button id=\"play\" type=\"button\">Play</button>"
          "<input id=\"scrub\" type=\"range\" min=\"0\" max=\"" + last + "\" step=\"1\" value=\"0\" "
          "aria-label=\"frame\"><span id=\"frame-text\"></span><span id=\"units\"></span></div>\n";
  html += "<script type=\"application/json\" id=\"mocap-data\">" + DataJson(spec) + "</script>\n";
  // One inline module: three.js (its exports gathered in mocapThree), then the viewer.
  html += "<script type=\"module\">\n" + three + "\n" + std::string(ViewerSource()) + "\n</script>\n</body>\n</html>\n";
  return true;
}

}  // namespace mocap::view
