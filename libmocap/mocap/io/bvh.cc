#include "mocap/io/bvh.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include <glog/logging.h>

#include "mocap/core/text.h"
#include "mocap/io/file_util.h"

namespace mocap {

namespace {

constexpr double kDegree = M_PI / 180.0;
constexpr const char* kChannelNames[] = {"Xposition", "Yposition", "Zposition",
                                         "Xrotation", "Yrotation", "Zrotation"};

bool IsPosition(BvhChannel channel) { return static_cast<int>(channel) < 3; }
int AxisOf(BvhChannel channel) { return static_cast<int>(channel) % 3; }

// Whitespace-separated tokens of the HIERARCHY part, with line numbers for the messages.
class Lexer {
 public:
  Lexer(const std::string& text, const std::string& source) : text_(text), source_(source) {}

  // False at the end of the text.
  bool Next(std::string* token) {
    SkipSpace();
    if (pos_ >= text_.size()) return false;
    token_line_ = line_;
    const size_t start = pos_;
    while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
    token->assign(text_, start, pos_ - start);
    return true;
  }

  // The next token, or an error naming what was expected.
  Status Expect(const std::string& what, std::string* token) {
    if (!Next(token)) return ErrorAtEnd("unexpected end of file, expected " + what);
    return Status::Ok();
  }

  Status ExpectKeyword(const std::string& keyword) {
    std::string token;
    MOCAP_RETURN_IF_ERROR(Expect("'" + keyword + "'", &token));
    if (token != keyword) return Error("expected '" + keyword + "' but found " + Excerpt(token));
    return Status::Ok();
  }

  Status ExpectNumber(const std::string& what, double* value) {
    std::string token;
    MOCAP_RETURN_IF_ERROR(Expect(what, &token));
    char* end = nullptr;
    errno = 0;
    *value = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || errno == ERANGE) {
      return Error("expected " + what + " but found " + Excerpt(token));
    }
    if (!std::isfinite(*value)) return Error(what + " is not finite (" + Excerpt(token) + ")");
    return Status::Ok();
  }

  // Error at the line of the last token.
  Status Error(const std::string& message) const {
    return Status::Error(source_ + ":" + std::to_string(token_line_) + ": " + message);
  }
  Status ErrorAtEnd(const std::string& message) const {
    return Status::Error(source_ + ":" + std::to_string(line_) + ": " + message);
  }

  size_t position() const { return pos_; }
  int line() const { return line_; }

 private:
  static bool IsSpace(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
  }
  void SkipSpace() {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  const std::string& text_;
  const std::string& source_;
  size_t pos_ = 0;
  int line_ = 1;
  int token_line_ = 1;
};

// Parses the block after "ROOT name" / "JOINT name" (from its '{' to its '}').
Status ParseJointBlock(Lexer* lexer, int parent, const std::string& name, bool end_site,
                       BvhSkeleton* skeleton) {
  constexpr int kMaxDepth = 1000;  // guards the recursion against hostile files
  int depth = 0;
  for (int p = parent; p >= 0; p = skeleton->joints[p].parent) ++depth;
  if (depth > kMaxDepth) return lexer->Error("hierarchy nested deeper than 1000 joints");

  MOCAP_RETURN_IF_ERROR(lexer->ExpectKeyword("{"));
  const int index = skeleton->num_joints();
  skeleton->joints.emplace_back();
  skeleton->joints[index].name = name;
  skeleton->joints[index].parent = parent;
  skeleton->joints[index].end_site = end_site;
  bool have_offset = false, have_channels = false, have_children = false;
  int end_sites = 0;
  std::string token;
  for (;;) {
    MOCAP_RETURN_IF_ERROR(lexer->Expect("'}' closing joint " + Excerpt(name), &token));
    if (token == "}") break;
    if (token == "OFFSET") {
      if (have_offset) return lexer->Error("second OFFSET in joint " + Excerpt(name));
      if (have_children) return lexer->Error("OFFSET after the children of joint " + Excerpt(name));
      Eigen::Vector3d offset;
      for (int k = 0; k < 3; ++k)
        MOCAP_RETURN_IF_ERROR(lexer->ExpectNumber("an OFFSET value", &offset[k]));
      skeleton->joints[index].offset = offset;
      have_offset = true;
    } else if (token == "CHANNELS") {
      if (end_site) return lexer->Error("CHANNELS in an End Site");
      if (have_channels) return lexer->Error("second CHANNELS in joint " + Excerpt(name));
      if (have_children)
        return lexer->Error("CHANNELS after the children of joint " + Excerpt(name));
      MOCAP_RETURN_IF_ERROR(lexer->Expect("the channel count", &token));
      char* end = nullptr;
      const long count = std::strtol(token.c_str(), &end, 10);
      if (end == token.c_str() || *end != '\0' || count < 0 || count > 6) {
        return lexer->Error("bad channel count " + Excerpt(token) + " (expected 0 to 6)");
      }
      std::vector<BvhChannel> channels;
      for (long k = 0; k < count; ++k) {
        MOCAP_RETURN_IF_ERROR(lexer->Expect("a channel name", &token));
        BvhChannel channel;
        if (!BvhChannelFromName(token, &channel))
          return lexer->Error("unknown channel " + Excerpt(token));
        for (BvhChannel seen : channels) {
          if (seen == channel)
            return lexer->Error("channel " + Excerpt(token) + " repeated in joint " +
                                Excerpt(name));
        }
        channels.push_back(channel);
      }
      skeleton->joints[index].channels = std::move(channels);
      have_channels = true;
    } else if (token == "JOINT" || token == "End") {
      if (end_site) return lexer->Error(Excerpt(token) + " inside an End Site");
      if (!have_offset)
        return lexer->Error("joint " + Excerpt(name) + " has no OFFSET before its children");
      have_children = true;
      std::string child_name;
      bool child_end = false;
      if (token == "End") {
        MOCAP_RETURN_IF_ERROR(lexer->ExpectKeyword("Site"));
        child_end = true;
        child_name = name + "_end" + (end_sites > 0 ? std::to_string(end_sites + 1) : "");
        ++end_sites;
      } else {
        MOCAP_RETURN_IF_ERROR(lexer->Expect("a joint name", &child_name));
        if (child_name == "{" || child_name == "}") return lexer->Error("JOINT without a name");
      }
      MOCAP_RETURN_IF_ERROR(ParseJointBlock(lexer, index, child_name, child_end, skeleton));
    } else {
      return lexer->Error("expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint " +
                          Excerpt(name) + " but found " + Excerpt(token));
    }
  }
  if (!have_offset) return lexer->Error("joint " + Excerpt(name) + " has no OFFSET");
  return Status::Ok();
}

// Parses one frame line in place. Returns the number of values read (stops after max + 1).
Status ParseFrameLine(const char* begin, const char* end, int expected, double* out, int* count,
                      std::string* bad_token) {
  *count = 0;
  const char* p = begin;
  char buffer[64];
  while (p < end) {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r' || *p == ',')) ++p;
    if (p >= end) break;
    const char* q = p;
    while (q < end && !(*q == ' ' || *q == '\t' || *q == '\r' || *q == ',')) ++q;
    const size_t length = static_cast<size_t>(q - p);
    if (length >= sizeof(buffer)) {
      bad_token->assign(p, length);
      return Status::Error("bad number");
    }
    std::copy(p, q, buffer);
    buffer[length] = '\0';
    char* parsed_end = nullptr;
    const double value = std::strtod(buffer, &parsed_end);
    if (parsed_end != buffer + length) {
      bad_token->assign(p, length);
      return Status::Error("bad number");
    }
    if (!std::isfinite(value)) {
      bad_token->assign(p, length);
      return Status::Error("not finite");
    }
    if (*count < expected) out[*count] = value;
    ++*count;
    p = q;
  }
  return Status::Ok();
}

Status ParseMotion(const std::string& text, size_t pos, int line, const std::string& source,
                   int num_channels, BvhMotion* motion) {
  auto error = [&](int at, const std::string& message) {
    return Status::Error(source + ":" + std::to_string(at) + ": " + message);
  };
  // Reads the next non-blank line [*begin, *end).
  auto next_line = [&](const char** begin, const char** end) {
    while (pos < text.size()) {
      const size_t stop = text.find('\n', pos);
      const size_t line_end = stop == std::string::npos ? text.size() : stop;
      const char* b = text.data() + pos;
      const char* e = text.data() + line_end;
      pos = stop == std::string::npos ? text.size() : stop + 1;
      ++line;
      const char* c = b;
      while (c < e && (*c == ' ' || *c == '\t' || *c == '\r')) ++c;
      if (c < e) {
        *begin = c;
        *end = e;
        return true;
      }
    }
    return false;
  };
  // "MOTION" was the last token: the rest of its line must be empty.
  {
    const size_t stop = text.find('\n', pos);
    const size_t line_end = stop == std::string::npos ? text.size() : stop;
    for (size_t k = pos; k < line_end; ++k) {
      if (text[k] != ' ' && text[k] != '\t' && text[k] != '\r') {
        return error(line, "unexpected text after MOTION");
      }
    }
    pos = stop == std::string::npos ? text.size() : stop + 1;
  }
  const char* begin = nullptr;
  const char* end = nullptr;
  // "Frames: N"
  if (!next_line(&begin, &end)) return error(line, "unexpected end of file, expected 'Frames:'");
  std::string header(begin, end);
  long num_frames = -1;
  const int frames_line = line;
  {
    char* parse_end = nullptr;
    if (header.rfind("Frames:", 0) != 0)
      return error(line, "expected 'Frames:' but found " + Excerpt(header));
    const char* number = header.c_str() + 7;
    num_frames = std::strtol(number, &parse_end, 10);
    while (*parse_end == ' ' || *parse_end == '\t' || *parse_end == '\r') ++parse_end;
    if (parse_end == number || *parse_end != '\0' || num_frames < 0 || num_frames > 100000000) {
      return error(line, "bad frame count in " + Excerpt(header));
    }
  }
  // "Frame Time: T"
  if (!next_line(&begin, &end))
    return error(line, "unexpected end of file, expected 'Frame Time:'");
  header.assign(begin, end);
  {
    const std::string key = "Frame Time:";
    if (header.rfind(key, 0) != 0)
      return error(line, "expected 'Frame Time:' but found " + Excerpt(header));
    const char* number = header.c_str() + key.size();
    char* parse_end = nullptr;
    const double frame_time = std::strtod(number, &parse_end);
    while (*parse_end == ' ' || *parse_end == '\t' || *parse_end == '\r') ++parse_end;
    if (parse_end == number || *parse_end != '\0' || !std::isfinite(frame_time) ||
        frame_time <= 0) {
      return error(line, "bad frame time in " + Excerpt(header) +
                             " (expected a positive number of seconds)");
    }
    motion->frame_time = frame_time;
  }

  // Every frame count must be backed by the file's bytes (issue 15): frames without channels take
  // no lines, so a hierarchy without channels could claim any number of them for nothing.
  if (num_channels == 0 && num_frames > 1) {
    return error(frames_line,
                 std::to_string(num_frames) +
                     " frames declared, but the hierarchy has no channels, so a frame holds "
                     "no values (at most 1 frame)");
  }
  // Row-major while parsing; transposed into the matrix at the end.
  std::vector<double> values;
  values.reserve(
      std::min<size_t>(static_cast<size_t>(num_frames) * num_channels, text.size() / 2 + 16));
  std::vector<double> row(std::max(num_channels, 1));
  std::string bad_token;
  long frame = 0;
  for (; frame < num_frames; ++frame) {
    if (num_channels == 0) break;  // a frame without values takes no line
    if (!next_line(&begin, &end)) {
      return error(line, "file truncated: " + std::to_string(frame) + " of " +
                             std::to_string(num_frames) + " frames");
    }
    int count = 0;
    const Status status = ParseFrameLine(begin, end, num_channels, row.data(), &count, &bad_token);
    if (!status.ok()) {
      return error(line, "frame " + std::to_string(frame) + ": " + status.message() + " " +
                             Excerpt(bad_token));
    }
    if (count != num_channels) {
      return error(line, "frame " + std::to_string(frame) + " has " + std::to_string(count) +
                             " values, expected " + std::to_string(num_channels));
    }
    values.insert(values.end(), row.begin(), row.begin() + num_channels);
  }
  if (next_line(&begin, &end)) {
    return error(line, "more frame lines than the " + std::to_string(num_frames) + " declared");
  }
  motion->frames =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          values.data(), num_frames, num_channels);
  return Status::Ok();
}

void AppendNumber(double value, std::string* out) {
  char buffer[32];
  // Avoid "-0" noise in files.
  if (value == 0.0) value = 0.0;
  const int length = std::snprintf(buffer, sizeof(buffer), "%.12g", value);
  out->append(buffer, length);
}

void AppendJoint(const BvhSkeleton& skeleton, const std::vector<std::vector<int>>& children,
                 int index, int depth, std::string* out) {
  const BvhJoint& joint = skeleton.joints[index];
  const std::string indent(depth, '\t');
  if (joint.end_site) {
    *out += indent + "End Site\n";
  } else {
    *out += indent + (joint.parent < 0 ? "ROOT " : "JOINT ") + joint.name + "\n";
  }
  *out += indent + "{\n";
  *out += indent + "\tOFFSET";
  for (int k = 0; k < 3; ++k) {
    *out += ' ';
    AppendNumber(joint.offset[k], out);
  }
  *out += '\n';
  if (!joint.end_site) {
    *out += indent + "\tCHANNELS " + std::to_string(joint.channels.size());
    for (BvhChannel channel : joint.channels) {
      *out += ' ';
      *out += BvhChannelName(channel);
    }
    *out += '\n';
  }
  for (int child : children[index]) AppendJoint(skeleton, children, child, depth + 1, out);
  *out += indent + "}\n";
}

}  // namespace

const char* BvhChannelName(BvhChannel channel) { return kChannelNames[static_cast<int>(channel)]; }

bool BvhChannelFromName(const std::string& name, BvhChannel* channel) {
  for (int k = 0; k < 6; ++k) {
    if (name == kChannelNames[k]) {
      *channel = static_cast<BvhChannel>(k);
      return true;
    }
  }
  return false;
}

int BvhSkeleton::num_channels() const {
  int count = 0;
  for (const BvhJoint& joint : joints) count += static_cast<int>(joint.channels.size());
  return count;
}

std::vector<int> BvhSkeleton::ChannelOffsets() const {
  std::vector<int> offsets(joints.size());
  int count = 0;
  for (size_t j = 0; j < joints.size(); ++j) {
    offsets[j] = count;
    count += static_cast<int>(joints[j].channels.size());
  }
  return offsets;
}

int BvhSkeleton::FindJoint(const std::string& name) const {
  for (size_t j = 0; j < joints.size(); ++j) {
    if (joints[j].name == name) return static_cast<int>(j);
  }
  return -1;
}

Status BvhSkeleton::Validate() const {
  if (joints.empty()) return Status::Error("BVH skeleton has no joints");
  std::vector<std::vector<int>> children(joints.size());
  for (size_t j = 0; j < joints.size(); ++j) {
    const BvhJoint& joint = joints[j];
    const std::string what = "BVH joint " + std::to_string(j) + " (" + Excerpt(joint.name) + ")";
    if (joint.parent >= static_cast<int>(j) || joint.parent < -1) {
      return Status::Error(what + ": its parent must come before it");
    }
    if (joint.parent >= 0) {
      if (joints[joint.parent].end_site) return Status::Error(what + ": the parent is an End Site");
      children[joint.parent].push_back(static_cast<int>(j));
    } else if (joint.end_site) {
      return Status::Error(what + ": an End Site cannot be a root");
    }
    if (joint.end_site && !joint.channels.empty())
      return Status::Error(what + ": an End Site has channels");
    if (!joint.end_site) {
      if (joint.name.empty()) return Status::Error(what + ": empty name");
      for (char c : joint.name) {
        if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '{' || c == '}') {
          return Status::Error(what + ": the name has whitespace or braces");
        }
      }
    }
    if (!joint.offset.allFinite()) return Status::Error(what + ": offset is not finite");
    if (joint.channels.size() > 6) return Status::Error(what + ": more than 6 channels");
    for (size_t a = 0; a < joint.channels.size(); ++a) {
      for (size_t b = a + 1; b < joint.channels.size(); ++b) {
        if (joint.channels[a] == joint.channels[b])
          return Status::Error(what + ": repeated channel");
      }
    }
  }
  // The frame layout follows the written hierarchy, which is depth first: the joint order must be
  // that order or written files would scramble the channels.
  std::vector<int> order, stack;
  for (int j = static_cast<int>(joints.size()) - 1; j >= 0; --j) {
    if (joints[j].parent < 0) stack.push_back(j);
  }
  while (!stack.empty()) {
    const int j = stack.back();
    stack.pop_back();
    order.push_back(j);
    for (auto it = children[j].rbegin(); it != children[j].rend(); ++it) stack.push_back(*it);
  }
  for (size_t k = 0; k < order.size(); ++k) {
    if (order[k] != static_cast<int>(k)) {
      return Status::Error("BVH joints are not in depth-first order (joint " + std::to_string(k) +
                           ")");
    }
  }
  return Status::Ok();
}

Status ParseBvh(const std::string& text, const std::string& source_name, BvhSkeleton* skeleton,
                BvhMotion* motion) {
  CHECK(skeleton != nullptr);
  CHECK(motion != nullptr);
  BvhSkeleton parsed;
  Lexer lexer(text, source_name);
  MOCAP_RETURN_IF_ERROR(lexer.ExpectKeyword("HIERARCHY"));
  std::string token;
  for (;;) {
    MOCAP_RETURN_IF_ERROR(lexer.Expect("ROOT or MOTION", &token));
    if (token == "MOTION") break;
    if (token != "ROOT") return lexer.Error("expected ROOT or MOTION but found " + Excerpt(token));
    std::string name;
    MOCAP_RETURN_IF_ERROR(lexer.Expect("a root name", &name));
    if (name == "{" || name == "}") return lexer.Error("ROOT without a name");
    MOCAP_RETURN_IF_ERROR(ParseJointBlock(&lexer, -1, name, false, &parsed));
  }
  if (parsed.joints.empty()) return lexer.Error("MOTION before any ROOT");
  BvhMotion parsed_motion;
  MOCAP_RETURN_IF_ERROR(ParseMotion(text, lexer.position(), lexer.line(), source_name,
                                    parsed.num_channels(), &parsed_motion));
  *skeleton = std::move(parsed);
  *motion = std::move(parsed_motion);
  return Status::Ok();
}

Status ReadBvh(const std::string& path, BvhSkeleton* skeleton, BvhMotion* motion) {
  std::string text;
  MOCAP_RETURN_IF_ERROR(ReadFile(path, &text));
  return ParseBvh(text, path, skeleton, motion);
}

std::string FormatBvh(const BvhSkeleton& skeleton, const BvhMotion& motion) {
  std::vector<std::vector<int>> children(skeleton.joints.size());
  for (size_t j = 0; j < skeleton.joints.size(); ++j) {
    if (skeleton.joints[j].parent >= 0)
      children[skeleton.joints[j].parent].push_back(static_cast<int>(j));
  }
  std::string out = "HIERARCHY\n";
  for (size_t j = 0; j < skeleton.joints.size(); ++j) {
    if (skeleton.joints[j].parent < 0)
      AppendJoint(skeleton, children, static_cast<int>(j), 0, &out);
  }
  out += "MOTION\nFrames: " + std::to_string(motion.num_frames()) + "\nFrame Time: ";
  AppendNumber(motion.frame_time, &out);
  out += '\n';
  out.reserve(out.size() + static_cast<size_t>(motion.frames.size()) * 12);
  for (int f = 0; f < motion.num_frames(); ++f) {
    for (int c = 0; c < motion.frames.cols(); ++c) {
      if (c > 0) out += ' ';
      AppendNumber(motion.frames(f, c), &out);
    }
    out += '\n';
  }
  return out;
}

Status WriteBvh(const std::string& path, const BvhSkeleton& skeleton, const BvhMotion& motion) {
  MOCAP_RETURN_IF_ERROR(skeleton.Validate().WithContext(path));
  if (motion.frames.cols() != skeleton.num_channels()) {
    return Status::Error(path + ": motion has " + std::to_string(motion.frames.cols()) +
                         " values per frame but the skeleton has " +
                         std::to_string(skeleton.num_channels()) + " channels");
  }
  if (!motion.frames.allFinite()) return Status::Error(path + ": motion has non-finite values");
  if (!(motion.frame_time > 0) || !std::isfinite(motion.frame_time)) {
    return Status::Error(path + ": frame time must be positive");
  }
  return WriteFileAtomically(path, FormatBvh(skeleton, motion));
}

namespace {

Eigen::Matrix3d AxisRotation(int axis, double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

// `angle` plus the multiple of 2 pi nearest to `reference`.
double Unwrap(double angle, double reference) {
  return angle + 2 * M_PI * std::round((reference - angle) / (2 * M_PI));
}

}  // namespace

Eigen::Vector3d BvhEulerAngles(const Eigen::Matrix3d& r, const std::array<BvhChannel, 3>& channels,
                               const Eigen::Vector3d* previous_degrees) {
  const int i = AxisOf(channels[0]), j = AxisOf(channels[1]), k = AxisOf(channels[2]);
  CHECK(!IsPosition(channels[0]) && !IsPosition(channels[1]) && !IsPosition(channels[2]));
  CHECK(i != j && j != k && i != k) << "three different rotation axes";
  // R = R_i(a) R_j(b) R_k(c). e = +1 for the cyclic orders (XYZ, YZX, ZXY), -1 for the others.
  const double e = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const double sb = std::clamp(e * r(i, k), -1.0, 1.0);
  const double b = std::asin(sb);
  const double hint_a = previous_degrees != nullptr ? (*previous_degrees)[0] * kDegree : 0.0;
  double a, c;
  if (std::abs(sb) < 1.0 - 1e-12) {
    a = std::atan2(-e * r(j, k), r(k, k));
    c = std::atan2(-e * r(i, j), r(i, i));
  } else {
    // Gimbal lock: only a combination of a and c is defined. Keep a, and solve
    // R_k(c) = R_j(b)^T R_i(a)^T R, where R_k(c) maps axis i to cos c * i + e sin c * j.
    a = hint_a;
    const Eigen::Matrix3d m = AxisRotation(j, b).transpose() * AxisRotation(i, a).transpose() * r;
    c = std::atan2(e * m(j, i), m(i, i));
  }
  Eigen::Vector3d first(a, b, c);
  if (previous_degrees == nullptr) return first / kDegree;
  // The other solution, then both unwrapped toward the previous angles.
  Eigen::Vector3d second(a + M_PI, M_PI - b, c + M_PI);
  const Eigen::Vector3d previous = *previous_degrees * kDegree;
  for (Eigen::Vector3d* solution : {&first, &second}) {
    for (int n = 0; n < 3; ++n) (*solution)[n] = Unwrap((*solution)[n], previous[n]);
  }
  const Eigen::Vector3d& best =
      (first - previous).squaredNorm() <= (second - previous).squaredNorm() ? first : second;
  return best / kDegree;
}

Eigen::Matrix3d BvhJointRotation(const std::vector<BvhChannel>& channels, const double* values) {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  for (size_t c = 0; c < channels.size(); ++c) {
    if (IsPosition(channels[c])) continue;
    rotation = rotation *
               Eigen::AngleAxisd(values[c] * kDegree, Eigen::Vector3d::Unit(AxisOf(channels[c])))
                   .toRotationMatrix();
  }
  return rotation;
}

void BvhForwardKinematics(const BvhSkeleton& skeleton,
                          const Eigen::Ref<const Eigen::VectorXd>& frame,
                          std::vector<Eigen::Isometry3d>* world_from_joint) {
  CHECK_EQ(frame.size(), skeleton.num_channels());
  world_from_joint->resize(skeleton.joints.size());
  int channel = 0;
  for (size_t j = 0; j < skeleton.joints.size(); ++j) {
    const BvhJoint& joint = skeleton.joints[j];
    const double* values = frame.data() + channel;
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    Eigen::Vector3d translation = joint.offset;
    for (size_t c = 0; c < joint.channels.size(); ++c) {
      if (IsPosition(joint.channels[c])) translation[AxisOf(joint.channels[c])] += values[c];
    }
    local.translation() = translation;
    local.linear() = BvhJointRotation(joint.channels, values);
    channel += static_cast<int>(joint.channels.size());
    if (joint.parent < 0) {
      (*world_from_joint)[j] = local;
    } else {
      CHECK_LT(joint.parent, static_cast<int>(j));
      (*world_from_joint)[j] = (*world_from_joint)[joint.parent] * local;
    }
  }
}

Eigen::Matrix3Xd BvhGlobalPositions(const BvhSkeleton& skeleton,
                                    const Eigen::Ref<const Eigen::VectorXd>& frame) {
  std::vector<Eigen::Isometry3d> world_from_joint;
  BvhForwardKinematics(skeleton, frame, &world_from_joint);
  Eigen::Matrix3Xd positions(3, skeleton.num_joints());
  for (int j = 0; j < skeleton.num_joints(); ++j)
    positions.col(j) = world_from_joint[j].translation();
  return positions;
}

Eigen::Matrix3Xd BvhRestPositions(const BvhSkeleton& skeleton) {
  return BvhGlobalPositions(skeleton, Eigen::VectorXd::Zero(skeleton.num_channels()));
}

}  // namespace mocap
