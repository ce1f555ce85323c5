#include "mocap/sensor/oni_writer.h"

#include <unistd.h>

#include <sys/types.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include <glog/logging.h>

namespace mocap {

namespace {

// Record types and constants of the ONI file format 1.0.1.0 (64-bit positions).
constexpr uint32_t kRecordMagic = 0x0052494E;  // "NIR\0"
constexpr uint32_t kRecordNodeAdded = 0x0D;
constexpr uint32_t kRecordIntProperty = 0x03;
constexpr uint32_t kRecordGeneralProperty = 0x06;
constexpr uint32_t kRecordNodeRemoved = 0x07;
constexpr uint32_t kRecordNodeDataBegin = 0x08;
constexpr uint32_t kRecordNodeStateReady = 0x09;
constexpr uint32_t kRecordNewData = 0x0A;
constexpr uint32_t kRecordEnd = 0x0B;
constexpr uint32_t kRecordSeekTable = 0x0E;
constexpr size_t kRecordHeaderSize = 28;  // magic, type, node, fields size, payload size, undo
constexpr size_t kFileHeaderSize = 24;    // "NI10", version (8), max timestamp (8), max node id

constexpr int kNodeTypeDepth = 2;
constexpr int kNodeTypeImage = 3;
constexpr int kXnPixelFormatRgb24 = 1;
constexpr int kXnPixelFormatGray16 = 4;
constexpr int kOniPixelFormatDepth1Mm = 100;
constexpr int kOniPixelFormatRgb888 = 200;
// Codec "NONE" (four characters, little-endian): the player passes the payload through.
constexpr uint32_t kCodecUncompressed = 'N' | ('O' << 8) | ('N' << 16) | (uint32_t('E') << 24);

static_assert(sizeof(Rgb8) == 3, "ColorImage rows must be packed RGB888");
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "ONI payloads are little-endian");

// Builds one record: the common header, then fields; sizes are filled in by Finish().
class RecordBuilder {
 public:
  RecordBuilder(uint32_t type, uint32_t node_id, uint64_t undo_position = 0) {
    U32(kRecordMagic);
    U32(type);
    U32(node_id);
    U32(0);  // fields size, set by Finish()
    U32(0);  // payload size
    U64(undo_position);
  }
  RecordBuilder& U16(uint16_t v) { return Little(v, 2); }
  RecordBuilder& U32(uint32_t v) { return Little(v, 4); }
  RecordBuilder& U64(uint64_t v) { return Little(v, 8); }
  RecordBuilder& F64(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, 8);
    return U64(bits);
  }
  RecordBuilder& Bytes(const void* data, size_t size) {
    const uint8_t* p = static_cast<const uint8_t*>(data);
    bytes_.insert(bytes_.end(), p, p + size);
    return *this;
  }
  // Strings are a 32-bit length that counts the terminating NUL, then the characters and NUL.
  RecordBuilder& String(const std::string& s) {
    U32(static_cast<uint32_t>(s.size() + 1));
    return Bytes(s.c_str(), s.size() + 1);
  }
  // The finished record (the builder is used once).
  std::vector<uint8_t> Finish(uint32_t payload_size = 0) {
    Patch32(12, static_cast<uint32_t>(bytes_.size()));
    Patch32(16, payload_size);
    return std::move(bytes_);
  }

 private:
  RecordBuilder& Little(uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes_.push_back(static_cast<uint8_t>(v >> (8 * i)));
    return *this;
  }
  void Patch32(size_t at, uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes_[at + i] = static_cast<uint8_t>(v >> (8 * i));
  }
  std::vector<uint8_t> bytes_;
};

std::vector<uint8_t> IntProperty(uint32_t node, const char* name, uint64_t value) {
  RecordBuilder record(kRecordIntProperty, node);
  record.String(name).U32(8).U64(value);
  return record.Finish();
}

std::vector<uint8_t> GeneralProperty(uint32_t node, const char* name,
                                     const std::vector<uint8_t>& data) {
  RecordBuilder record(kRecordGeneralProperty, node);
  record.String(name).U32(static_cast<uint32_t>(data.size())).Bytes(data.data(), data.size());
  return record.Finish();
}

void Append32(std::vector<uint8_t>* v, uint32_t x) {
  for (int i = 0; i < 4; ++i) v->push_back(static_cast<uint8_t>(x >> (8 * i)));
}
void Append16(std::vector<uint8_t>* v, uint16_t x) {
  v->push_back(static_cast<uint8_t>(x));
  v->push_back(static_cast<uint8_t>(x >> 8));
}
void AppendF64(std::vector<uint8_t>* v, double d) {
  uint64_t bits;
  std::memcpy(&bits, &d, 8);
  for (int i = 0; i < 8; ++i) v->push_back(static_cast<uint8_t>(bits >> (8 * i)));
}

}  // namespace

OniWriter::~OniWriter() {
  if (file_ != nullptr) {
    std::fclose(file_);
    std::remove(temporary_.c_str());
  }
}

Status OniWriter::Fail(const std::string& message) {
  if (file_ != nullptr) {
    std::fclose(file_);
    file_ = nullptr;
    std::remove(temporary_.c_str());
  }
  return Status::Error(path_ + ": " + message);
}

Status OniWriter::Write(const void* data, size_t bytes) {
  if (bytes > 0 && std::fwrite(data, 1, bytes, file_) != bytes) {
    return Fail(std::string("write failed (") + std::strerror(errno) + ")");
  }
  position_ += bytes;
  return Status::Ok();
}

Status OniWriter::Open(const std::string& path, const CameraIntrinsics& depth,
                       const OniWriterOptions& options, const CameraIntrinsics* color) {
  CHECK(file_ == nullptr) << "OniWriter::Open on an open writer";
  path_ = path;
  options_ = options;
  MOCAP_RETURN_IF_ERROR(depth.Validate().WithContext(path + ": depth intrinsics"));
  if (options.with_color) {
    CHECK(color != nullptr) << "OniWriter: with_color needs the colour intrinsics";
    MOCAP_RETURN_IF_ERROR(color->Validate().WithContext(path + ": colour intrinsics"));
  }
  if (!(options.fps > 0 && options.fps < 1000)) return Status::Error(path + ": bad fps");

  const size_t slash = path.find_last_of('/');
  temporary_ = (slash == std::string::npos ? std::string() : path.substr(0, slash + 1)) + "." +
               path.substr(slash == std::string::npos ? 0 : slash + 1) + ".tmp" +
               std::to_string(static_cast<long>(getpid()));
  file_ = std::fopen(temporary_.c_str(), "wb");
  if (file_ == nullptr) {
    return Status::Error(path + ": cannot write (" + std::strerror(errno) + ")");
  }
  position_ = 0;

  // File header; the maximum timestamp and node id are patched by Close().
  uint8_t header[kFileHeaderSize] = {'N', 'I', '1', '0', 1, 0, 1, 0, 0, 0, 0, 0};
  MOCAP_RETURN_IF_ERROR(Write(header, sizeof(header)));

  depth_ = Stream();
  depth_.node_id = 1;
  depth_.node_type = kNodeTypeDepth;
  depth_.name = "Depth";
  depth_.width = depth.width;
  depth_.height = depth.height;
  depth_.bytes_per_pixel = 2;
  MOCAP_RETURN_IF_ERROR(WriteNode(&depth_, kXnPixelFormatGray16, kOniPixelFormatDepth1Mm, depth));
  color_ = Stream();
  if (options.with_color) {
    color_.node_id = 2;
    color_.node_type = kNodeTypeImage;
    color_.name = "Image";
    color_.width = color->width;
    color_.height = color->height;
    color_.bytes_per_pixel = 3;
    MOCAP_RETURN_IF_ERROR(WriteNode(&color_, kXnPixelFormatRgb24, kOniPixelFormatRgb888, *color));
  }
  for (const Stream* stream : {&depth_, &color_}) {
    if (stream->node_id == 0) continue;
    RecordBuilder begin(kRecordNodeDataBegin, stream->node_id);
    begin.U32(0xFFFFFFFFu).U64(~uint64_t{0});  // frame count and max timestamp: see NodeAdded
    const std::vector<uint8_t>& bytes = begin.Finish();
    MOCAP_RETURN_IF_ERROR(Write(bytes.data(), bytes.size()));
  }
  return Status::Ok();
}

Status OniWriter::WriteNodeAdded(const Stream& stream, uint64_t seek_table_position) {
  RecordBuilder record(kRecordNodeAdded, stream.node_id);
  record.String(stream.name)
      .U32(static_cast<uint32_t>(stream.node_type))
      .U32(kCodecUncompressed)
      .U32(static_cast<uint32_t>(stream.timestamps.size()))
      .U64(stream.timestamps.empty() ? 0 : stream.timestamps.front())
      .U64(stream.max_timestamp)
      .U64(seek_table_position);
  const std::vector<uint8_t>& bytes = record.Finish();
  return Write(bytes.data(), bytes.size());
}

Status OniWriter::WriteNode(Stream* stream, int xn_pixel_format, int oni_pixel_format,
                            const CameraIntrinsics& k) {
  stream->node_added_position = position_;
  MOCAP_RETURN_IF_ERROR(WriteNodeAdded(*stream, 0));
  const uint32_t id = stream->node_id;
  const uint32_t fps = static_cast<uint32_t>(std::lround(options_.fps));
  std::vector<uint8_t> mode;
  Append32(&mode, static_cast<uint32_t>(k.width));
  Append32(&mode, static_cast<uint32_t>(k.height));
  Append32(&mode, fps);
  std::vector<uint8_t> fov;
  AppendF64(&fov, 2.0 * std::atan(k.width / (2.0 * k.fx)));
  AppendF64(&fov, 2.0 * std::atan(k.height / (2.0 * k.fy)));
  // Cropping off: enabled flag (32-bit) and four 16-bit zeros. The player needs the property to
  // exist before it delivers any frame.
  std::vector<uint8_t> cropping;
  Append32(&cropping, 0);
  for (int i = 0; i < 4; ++i) Append16(&cropping, 0);

  std::vector<std::vector<uint8_t>> records;
  records.push_back(
      IntProperty(id, "oniRequiredFrameSize",
                  static_cast<uint64_t>(k.width) * k.height * stream->bytes_per_pixel));
  records.push_back(IntProperty(id, "xnIsGenerating", 1));
  if (stream->node_type == kNodeTypeDepth) {
    records.push_back(
        IntProperty(id, "xnDeviceMaxDepth", static_cast<uint64_t>(options_.max_depth_mm)));
  }
  records.push_back(IntProperty(id, "xnSupportedMapOutputModesCount", 1));
  records.push_back(GeneralProperty(id, "xnSupportedMapOutputModes", mode));
  records.push_back(GeneralProperty(id, "xnMapOutputMode", mode));
  records.push_back(IntProperty(id, "xnPixelFormat", static_cast<uint64_t>(xn_pixel_format)));
  records.push_back(IntProperty(id, "oniPixelFormat", static_cast<uint64_t>(oni_pixel_format)));
  records.push_back(GeneralProperty(id, "xnFOV", fov));
  records.push_back(GeneralProperty(id, "xnCropping", cropping));
  records.push_back(IntProperty(id, "xnMirror", 0));
  records.push_back(RecordBuilder(kRecordNodeStateReady, id).Finish());
  for (const std::vector<uint8_t>& record : records) {
    MOCAP_RETURN_IF_ERROR(Write(record.data(), record.size()));
  }
  return Status::Ok();
}

Status OniWriter::AddFrame(Stream* stream, const void* data, size_t bytes, uint64_t timestamp_us) {
  CHECK(file_ != nullptr) << "OniWriter: add a frame after Open";
  if (!stream->timestamps.empty() && timestamp_us < stream->timestamps.back()) {
    return Status::Error(path_ + ": " + stream->name + " frame " +
                         std::to_string(stream->timestamps.size() + 1) +
                         ": timestamps must not decrease");
  }
  const uint32_t frame_number = static_cast<uint32_t>(stream->timestamps.size() + 1);  // 1-based
  const uint64_t record_position = position_;
  RecordBuilder record(kRecordNewData, stream->node_id, stream->last_data_position);
  record.U64(timestamp_us).U32(frame_number);
  const std::vector<uint8_t>& header = record.Finish(static_cast<uint32_t>(bytes));
  MOCAP_RETURN_IF_ERROR(Write(header.data(), header.size()));
  MOCAP_RETURN_IF_ERROR(Write(data, bytes));
  stream->last_data_position = record_position;
  stream->timestamps.push_back(timestamp_us);
  stream->positions.push_back(record_position);
  stream->max_timestamp = std::max(stream->max_timestamp, timestamp_us);
  return Status::Ok();
}

Status OniWriter::AddDepth(const DepthImage& depth, uint64_t timestamp_us) {
  if (depth.width() != depth_.width || depth.height() != depth_.height) {
    return Status::Error(path_ + ": depth frame is " + std::to_string(depth.width()) + "x" +
                         std::to_string(depth.height()) + ", the stream is " +
                         std::to_string(depth_.width) + "x" + std::to_string(depth_.height));
  }
  return AddFrame(&depth_, depth.data(), depth.size() * sizeof(uint16_t), timestamp_us);
}

Status OniWriter::AddColor(const ColorImage& color, uint64_t timestamp_us) {
  CHECK(color_.node_id != 0) << "OniWriter: no colour stream (set with_color)";
  if (color.width() != color_.width || color.height() != color_.height) {
    return Status::Error(path_ + ": colour frame is " + std::to_string(color.width()) + "x" +
                         std::to_string(color.height()) + ", the stream is " +
                         std::to_string(color_.width) + "x" + std::to_string(color_.height));
  }
  return AddFrame(&color_, color.data(), color.size() * sizeof(Rgb8), timestamp_us);
}

Status OniWriter::Close() {
  CHECK(file_ != nullptr) << "OniWriter::Close before Open";
  // Per stream: node removed, then its seek table (an empty entry for frame 0, then one entry
  // per frame: timestamp, configuration 0, position of the frame's record).
  std::vector<uint64_t> seek_tables;
  for (Stream* stream : {&depth_, &color_}) {
    if (stream->node_id == 0) continue;
    const std::vector<uint8_t>& removed =
        RecordBuilder(kRecordNodeRemoved, stream->node_id, stream->node_added_position).Finish();
    MOCAP_RETURN_IF_ERROR(Write(removed.data(), removed.size()));
    seek_tables.push_back(position_);
    std::vector<uint8_t> table(20, 0);
    for (size_t i = 0; i < stream->timestamps.size(); ++i) {
      for (int b = 0; b < 8; ++b)
        table.push_back(static_cast<uint8_t>(stream->timestamps[i] >> (8 * b)));
      Append32(&table, 0);
      for (int b = 0; b < 8; ++b)
        table.push_back(static_cast<uint8_t>(stream->positions[i] >> (8 * b)));
    }
    const std::vector<uint8_t>& header = RecordBuilder(kRecordSeekTable, stream->node_id)
                                             .Finish(static_cast<uint32_t>(table.size()));
    MOCAP_RETURN_IF_ERROR(Write(header.data(), header.size()));
    MOCAP_RETURN_IF_ERROR(Write(table.data(), table.size()));
  }
  const std::vector<uint8_t>& end = RecordBuilder(kRecordEnd, 0).Finish();
  MOCAP_RETURN_IF_ERROR(Write(end.data(), end.size()));

  // Patch the node-added records (same size as written) and the file header.
  size_t table_index = 0;
  for (Stream* stream : {&depth_, &color_}) {
    if (stream->node_id == 0) continue;
    if (fseeko(file_, static_cast<off_t>(stream->node_added_position), SEEK_SET) != 0) {
      return Fail("seek failed");
    }
    const uint64_t saved = position_;
    MOCAP_RETURN_IF_ERROR(WriteNodeAdded(*stream, seek_tables[table_index++]));
    position_ = saved;
  }
  const uint64_t max_timestamp = std::max(depth_.max_timestamp, color_.max_timestamp);
  uint8_t patch[12];
  for (int b = 0; b < 8; ++b) patch[b] = static_cast<uint8_t>(max_timestamp >> (8 * b));
  const uint32_t max_node_id = color_.node_id != 0 ? color_.node_id : depth_.node_id;
  for (int b = 0; b < 4; ++b) patch[8 + b] = static_cast<uint8_t>(max_node_id >> (8 * b));
  if (fseeko(file_, 12, SEEK_SET) != 0) return Fail("seek failed");
  MOCAP_RETURN_IF_ERROR(Write(patch, sizeof(patch)));

  const bool ok = std::fflush(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || !closed) {
    std::remove(temporary_.c_str());
    return Status::Error(path_ + ": write failed");
  }
  if (std::rename(temporary_.c_str(), path_.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(temporary_.c_str());
    return Status::Error(path_ + ": cannot replace (" + reason + ")");
  }
  return Status::Ok();
}

namespace {

// Recordings hold a depth, a colour and an IR stream at most; far more is a corrupt file.
constexpr size_t kMaxOniStreams = 64;

uint32_t Read32(const uint8_t* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}
uint64_t Read64(const uint8_t* p) { return uint64_t(Read32(p)) | (uint64_t(Read32(p + 4)) << 32); }

// Reads a length-prefixed string at `*offset` of `fields`; false when it does not fit.
bool ReadString(const std::vector<uint8_t>& fields, size_t* offset, std::string* s) {
  if (*offset + 4 > fields.size()) return false;
  const uint32_t length = Read32(fields.data() + *offset);
  *offset += 4;
  if (length == 0 || *offset + length > fields.size()) return false;
  s->assign(reinterpret_cast<const char*>(fields.data() + *offset), length - 1);
  *offset += length;
  return true;
}

}  // namespace

Status InspectOniFile(const std::string& path, OniFileInfo* info) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    return Status::Error(
        path + (errno == ENOENT ? ": no such file"
                                : ": cannot open (" + std::string(std::strerror(errno)) + ")"));
  }
  struct Closer {
    std::FILE* f;
    ~Closer() { std::fclose(f); }
  } closer{file};
  const auto error = [&](const std::string& message) {
    return Status::Error(path + ": " + message);
  };
  fseeko(file, 0, SEEK_END);
  const uint64_t file_size = static_cast<uint64_t>(ftello(file));
  fseeko(file, 0, SEEK_SET);

  uint8_t header[kFileHeaderSize];
  if (std::fread(header, 1, sizeof(header), file) != sizeof(header) ||
      std::memcmp(header, "NI10", 4) != 0) {
    return error("not an OpenNI recording (no NI10 header)");
  }
  // Version major.minor.maintenance.build; 1.0.1.0 and later use 64-bit positions.
  const int major = header[4], minor = header[5];
  const int maintenance = header[6] | (header[7] << 8);
  if (major != 1 || minor != 0 || maintenance > 1) {
    return error("unsupported recording version " + std::to_string(major) + "." +
                 std::to_string(minor) + "." + std::to_string(maintenance));
  }
  const size_t record_header_size = maintenance >= 1 ? kRecordHeaderSize : 24;

  OniFileInfo result;
  const auto stream_of = [&](uint32_t node) -> OniStreamInfo* {
    for (OniStreamInfo& s : result.streams)
      if (s.node_id == node) return &s;
    return nullptr;
  };
  uint64_t position = kFileHeaderSize;
  std::vector<uint8_t> fields;
  bool ended = false;
  while (!ended) {
    uint8_t record[kRecordHeaderSize];
    if (position + record_header_size > file_size ||
        std::fread(record, 1, record_header_size, file) != record_header_size) {
      return error("truncated at byte " + std::to_string(position) + " (no end record)");
    }
    const uint32_t magic = Read32(record), type = Read32(record + 4), node = Read32(record + 8);
    const uint32_t fields_size = Read32(record + 12), payload_size = Read32(record + 16);
    if (magic != kRecordMagic || fields_size < record_header_size || fields_size > (1u << 20)) {
      return error("corrupt record at byte " + std::to_string(position));
    }
    if (position + fields_size + uint64_t{payload_size} > file_size) {
      return error("truncated at byte " + std::to_string(position) + " (record of " +
                   std::to_string(fields_size + uint64_t{payload_size}) + " bytes, file ends at " +
                   std::to_string(file_size) + ")");
    }
    fields.resize(fields_size - record_header_size);
    if (!fields.empty() && std::fread(fields.data(), 1, fields.size(), file) != fields.size()) {
      return error("read failed at byte " + std::to_string(position));
    }
    size_t offset = 0;
    std::string name;
    switch (type) {
      case 0x02:
      case 0x0C:
      case kRecordNodeAdded: {
        OniStreamInfo stream;
        stream.node_id = node;
        if (!ReadString(fields, &offset, &stream.name) || offset + 8 > fields.size()) {
          return error("corrupt node record at byte " + std::to_string(position));
        }
        stream.node_type = static_cast<int>(Read32(fields.data() + offset));
        const uint32_t codec = Read32(fields.data() + offset + 4);
        for (int i = 0; i < 4; ++i) {
          const char c = static_cast<char>(codec >> (8 * i));
          if (c != 0) stream.codec.push_back(c);
        }
        if (stream.node_type == 2 || stream.node_type == 3 || stream.node_type == 5) {
          if (OniStreamInfo* existing = stream_of(node)) {
            *existing = stream;  // a rewritten record (after a node was removed and re-added)
          } else if (result.streams.size() >= kMaxOniStreams) {
            // Every record looks its stream up: many streams would make the walk quadratic.
            return error("more than " + std::to_string(kMaxOniStreams) + " streams at byte " +
                         std::to_string(position));
          } else {
            result.streams.push_back(stream);
          }
        }
        break;
      }
      case kRecordIntProperty:
      case kRecordGeneralProperty:
      case 0x04: {  // real property
        uint32_t size = 0;
        if (!ReadString(fields, &offset, &name) || offset + 4 > fields.size() ||
            (size = Read32(fields.data() + offset), offset + 4 + size > fields.size())) {
          return error("corrupt property record at byte " + std::to_string(position));
        }
        const uint8_t* data = fields.data() + offset + 4;
        OniStreamInfo* stream = stream_of(node);
        if (stream == nullptr) break;
        if (name == "xnMapOutputMode" && size >= 12) {
          stream->width = static_cast<int>(Read32(data));
          stream->height = static_cast<int>(Read32(data + 4));
          stream->fps = static_cast<int>(Read32(data + 8));
        } else if (name == "oniPixelFormat" && size == 8) {
          stream->oni_pixel_format = static_cast<int>(Read64(data));
        } else if (name == "xnFOV" && size == 16) {
          uint64_t h = Read64(data), v = Read64(data + 8);
          std::memcpy(&stream->horizontal_fov, &h, 8);
          std::memcpy(&stream->vertical_fov, &v, 8);
        }
        break;
      }
      case kRecordNewData: {
        OniStreamInfo* stream = stream_of(node);
        if (stream == nullptr) {
          return error("frame record for unknown stream " + std::to_string(node) + " at byte " +
                       std::to_string(position));
        }
        ++stream->num_frames;
        break;
      }
      case kRecordEnd:
        ended = true;
        break;
      case kRecordNodeRemoved:
      case kRecordNodeDataBegin:
      case kRecordNodeStateReady:
      case kRecordSeekTable:
      case 0x05:  // string property
        break;
      default:
        return error("unknown record type " + std::to_string(type) + " at byte " +
                     std::to_string(position));
    }
    position += fields_size + uint64_t{payload_size};
    if (fseeko(file, static_cast<off_t>(position), SEEK_SET) != 0) {
      return error("seek failed at byte " + std::to_string(position));
    }
  }
  if (result.streams.empty()) return error("the recording has no depth, colour or IR stream");
  *info = std::move(result);
  return Status::Ok();
}

}  // namespace mocap
