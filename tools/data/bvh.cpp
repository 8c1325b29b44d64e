#include "tools/data/bvh.hpp"

#include <array>
#include <cmath>
#include <string_view>

#include "tools/data/import_util.hpp"

namespace tandem::data {
namespace {

using detail::fail_at;

struct Token {
  std::string_view text;
  std::size_t line = 0;
};

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

// The hierarchy as a token stream; channel bookkeeping while it is walked.
class Hierarchy {
 public:
  Hierarchy(const std::string& path, std::vector<Token> tokens, std::size_t end_line)
      : path_(path), tokens_(std::move(tokens)), end_line_(end_line) {}

  void parse(BvhRootMotion& out) {
    expect("HIERARCHY");
    expect("ROOT");
    out.root_name = std::string(next("the root joint's name").text);
    joint(out.root_name, true);
    if (i_ < tokens_.size())
      fail_at(path_, tokens_[i_].line, "'", tokens_[i_].text, "' after the root joint, expected MOTION");
    for (std::size_t k = 0; k < 3; ++k) {
      if (root_pos_[k] == kNone)
        fail_at(path_, root_channels_line_, "root joint '", out.root_name, "' has no ", "XYZ"[k],
                "position channel, expected CHANNELS with Xposition Yposition Zposition");
    }
    out.channels = channels_;
  }
  std::size_t root_field(std::size_t axis) const { return root_pos_[axis]; }

 private:
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);

  const Token& next(std::string_view expected) {
    if (i_ >= tokens_.size())
      fail_at(path_, end_line_, "hierarchy ends here, expected ", expected);
    return tokens_[i_++];
  }
  void expect(std::string_view word) {
    const Token& t = next(word);
    if (t.text != word) fail_at(path_, t.line, "'", t.text, "', expected ", word);
  }
  void number(std::string_view what) {
    const Token& t = next(what);
    double v = 0;
    if (!detail::parse_number(t.text, v) || !std::isfinite(v))
      fail_at(path_, t.line, "'", t.text, "', expected a number (", what, ")");
  }
  void offset() {
    for (int k = 0; k < 3; ++k) number("OFFSET x y z");
  }
  void channels(bool root, std::size_t line) {
    const Token& c = next("the channel count");
    double n = 0;
    if (!detail::parse_number(c.text, n) || n < 0 || n > 64 || n != std::floor(n))
      fail_at(path_, c.line, "CHANNELS count '", c.text, "', expected an integer 0..64");
    static constexpr std::array<std::string_view, 6> kNames = {"Xposition", "Yposition", "Zposition",
                                                               "Xrotation", "Yrotation", "Zrotation"};
    for (int k = 0; k < static_cast<int>(n); ++k) {
      const Token& t = next("a channel name");
      std::size_t which = 0;
      while (which < kNames.size() && kNames[which] != t.text) ++which;
      if (which == kNames.size())
        fail_at(path_, t.line, "channel '", t.text, "', expected one of Xposition Yposition Zposition ",
                "Xrotation Yrotation Zrotation (", static_cast<int>(n), " channels declared)");
      if (root && which < 3) root_pos_[which] = channels_;
      ++channels_;
    }
    if (root) root_channels_line_ = line;
  }
  void joint(const std::string& name, bool root) {
    expect("{");
    bool have_channels = false;
    while (true) {
      const Token& t = next("'}' closing the joint");
      if (t.text == "}") break;
      if (t.text == "OFFSET") {
        offset();
      } else if (t.text == "CHANNELS") {
        if (have_channels) fail_at(path_, t.line, "second CHANNELS in joint '", name, "', expected one");
        have_channels = true;
        channels(root, t.line);
      } else if (t.text == "JOINT") {
        joint(std::string(next("a joint name").text), false);
      } else if (t.text == "End") {
        expect("Site");
        expect("{");
        expect("OFFSET");
        offset();
        expect("}");
      } else {
        fail_at(path_, t.line, "'", t.text, "' in joint '", name,
                "', expected OFFSET, CHANNELS, JOINT, End Site or '}'");
      }
    }
    if (root && !have_channels)
      fail_at(path_, tokens_[i_ - 1].line, "root joint '", name,
              "' has no CHANNELS, expected Xposition Yposition Zposition among them");
  }

  const std::string& path_;
  std::vector<Token> tokens_;
  std::size_t end_line_;
  std::size_t i_ = 0;
  std::size_t channels_ = 0;
  std::array<std::size_t, 3> root_pos_{kNone, kNone, kNone};
  std::size_t root_channels_line_ = 0;
};

// Next non-blank line at or after `k` (lines[k] is line k + 1); lines.size() when none.
std::size_t next_filled(const std::vector<std::string_view>& lines, std::size_t k) {
  while (k < lines.size() && words(lines[k]).empty()) ++k;
  return k;
}

}  // namespace

BvhRootMotion read_bvh_root(const std::string& path) {
  const std::string text = detail::read_file_text(path, "a readable BVH file");
  std::vector<std::string_view> lines;
  for (std::string_view all(text); !all.empty();) {
    const std::size_t nl = all.find('\n');
    lines.push_back(all.substr(0, nl));
    all = nl == std::string_view::npos ? std::string_view{} : all.substr(nl + 1);
  }

  std::vector<Token> tokens;
  std::size_t motion = lines.size();
  for (std::size_t k = 0; k < lines.size() && motion == lines.size(); ++k) {
    const auto w = words(lines[k]);
    if (!w.empty() && w[0] == "MOTION") motion = k;
    else
      for (auto s : w) tokens.push_back({s, k + 1});
  }
  if (tokens.empty()) fail_at(path, lines.size(), "no hierarchy, expected a BVH file starting with HIERARCHY");
  BvhRootMotion out;
  Hierarchy h(path, std::move(tokens), motion == lines.size() ? lines.size() : motion + 1);
  h.parse(out);
  if (motion == lines.size())
    fail_at(path, lines.size(), "end of file after the hierarchy, expected MOTION");

  std::size_t k = next_filled(lines, motion + 1);
  auto w = k < lines.size() ? words(lines[k]) : std::vector<std::string_view>{};
  double frames = 0;
  if (w.size() != 2 || w[0] != "Frames:" || !detail::parse_number(w[1], frames) || frames < 0 ||
      frames != std::floor(frames) || frames > 1e9)
    fail_at(path, k + 1, k < lines.size() ? "'" : "end of file", k < lines.size() ? lines[k] : "",
            k < lines.size() ? "'" : "", ", expected 'Frames: N' after MOTION");
  k = next_filled(lines, k + 1);
  w = k < lines.size() ? words(lines[k]) : std::vector<std::string_view>{};
  if (w.size() != 3 || w[0] != "Frame" || w[1] != "Time:" || !detail::parse_number(w[2], out.frame_time_s) ||
      !std::isfinite(out.frame_time_s) || out.frame_time_s <= 0)
    fail_at(path, k + 1, k < lines.size() ? "'" : "end of file", k < lines.size() ? lines[k] : "",
            k < lines.size() ? "'" : "", ", expected 'Frame Time: SECONDS' (> 0) after 'Frames:'");

  const auto n_frames = static_cast<std::size_t>(frames);
  out.position.reserve(n_frames);
  out.line.reserve(n_frames);
  for (k = next_filled(lines, k + 1); k < lines.size(); k = next_filled(lines, k + 1)) {
    w = words(lines[k]);
    if (out.position.size() == n_frames)
      fail_at(path, k + 1, "more frame lines than 'Frames: ", n_frames, "', expected ", n_frames);
    if (w.size() != out.channels)
      fail_at(path, k + 1, w.size(), " values, expected ", out.channels, " (one per channel of the hierarchy)");
    Vec3 p{};
    for (std::size_t f = 0; f < w.size(); ++f) {
      double v = 0;
      if (!detail::parse_number(w[f], v) || !std::isfinite(v))
        fail_at(path, k + 1, "field ", f + 1, " = '", w[f], "', expected a finite number");
      for (std::size_t a = 0; a < 3; ++a) {
        if (h.root_field(a) == f) p[a] = v;
      }
    }
    out.position.push_back(p);
    out.line.push_back(k + 1);
  }
  if (out.position.size() < n_frames)
    fail_at(path, lines.size(), "file ends after ", out.position.size(), " of ", n_frames,
            " frames, expected ", n_frames, " (truncated file?)");
  return out;
}

}  // namespace tandem::data
