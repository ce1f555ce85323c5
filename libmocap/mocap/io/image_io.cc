#include "mocap/io/image_io.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <vector>

#include <png.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "mocap/core/text.h"
#include "mocap/io/file_util.h"

namespace mocap {

namespace {

constexpr unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

bool HasPngSignature(const std::string& bytes) {
  return bytes.size() >= 8 && std::memcmp(bytes.data(), kPngSignature, 8) == 0;
}

// JPEG files start with a start-of-image marker followed by another marker.
bool HasJpegSignature(const std::string& bytes) {
  return bytes.size() >= 3 && static_cast<unsigned char>(bytes[0]) == 0xff &&
         static_cast<unsigned char>(bytes[1]) == 0xd8 &&
         static_cast<unsigned char>(bytes[2]) == 0xff;
}

std::string DescribeMat(const cv::Mat& mat) {
  const int depth = mat.depth();
  const char* bits = depth == CV_8U    ? "8-bit"
                     : depth == CV_16U ? "16-bit"
                     : depth == CV_32F ? "32-bit float"
                                       : "other-depth";
  return std::string(bits) + " " + std::to_string(mat.channels()) + "-channel";
}

// The most pixel bytes a decoded image may have (a 16-bit 8K x 8K image is 128 MiB).
constexpr size_t kMaxImageBytes = size_t{512} << 20;
// Deflate expands at most about 1032:1, so a PNG's pixels cannot honestly be larger than this
// many times its file (plus room for the headers of a tiny file).
constexpr size_t kMaxDeflateRatio = 1100;

// Everything a longjmp out of libpng may cross lives here, behind a pointer, so that it is in
// memory (not in a register setjmp saved) when the error path reads and destroys it.
struct PngReadState {
  const std::string* bytes = nullptr;
  size_t position = 0;
  std::string error;  // libpng's message when it gave up
  cv::Mat image;
  std::vector<png_bytep> rows;
};

// libpng reports through these instead of printing to stderr (issue 15: its warning lines came
// before our own message); an error ends the decode by longjmp back into DecodePng.
void OnPngError(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngReadState*>(png_get_error_ptr(png));
  state->error = message != nullptr ? message : "unknown error";
  png_longjmp(png, 1);
}
void OnPngWarning(png_structp, png_const_charp) {}

// libpng's own allocations (row buffers, zlib state, palette, text) are small for any image; a
// chunk that claims more is a lie. libpng's length check only warns for an ancillary chunk and
// then allocates and clears the claimed size anyway (fuzz_png: a 103-byte file whose tEXt chunk
// claimed 1.7 GB), so the allocator refuses: libpng then skips the chunk or fails.
constexpr size_t kMaxPngAllocation = size_t{16} << 20;

png_voidp PngMalloc(png_structp, png_alloc_size_t size) {
  return size <= kMaxPngAllocation ? std::malloc(size) : nullptr;
}
void PngFree(png_structp, png_voidp pointer) { std::free(pointer); }

void ReadPngBytes(png_structp png, png_bytep out, size_t length) {
  auto* state = static_cast<PngReadState*>(png_get_io_ptr(png));
  if (length > state->bytes->size() - state->position) png_error(png, "file truncated");
  std::memcpy(out, state->bytes->data() + state->position, length);
  state->position += length;
}

// Decodes a PNG with libpng into what cv::imdecode(IMREAD_UNCHANGED) would give: grey 8 or 16
// bits (1, 2 and 4 bits widened to 8), colour as BGR or BGRA, grey with alpha as BGRA, palette
// as BGR (BGRA with transparency). Sizes are checked against the file and kMaxImageBytes before
// anything is allocated.
Status DecodePng(const std::string& path, const std::string& bytes, cv::Mat* mat) {
  auto owned_state = std::make_unique<PngReadState>();
  PngReadState& state = *owned_state;
  state.bytes = &bytes;
  png_structp png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, &state, OnPngError,
                                             OnPngWarning, nullptr, PngMalloc, PngFree);
  if (png == nullptr) return Status::Error(path + ": cannot decode PNG (out of memory)");
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return Status::Error(path + ": cannot decode PNG (out of memory)");
  }
  if (setjmp(png_jmpbuf(png)) != 0) {
    png_destroy_read_struct(&png, &info, nullptr);
    return Status::Error(path + ": cannot decode PNG (" + Excerpt(state.error, 80) + ")");
  }
  png_set_read_fn(png, &state, ReadPngBytes);
  png_set_user_limits(png, 1 << 16, 1 << 16);
  // No chunk is longer than its file (see kMaxPngAllocation for why this alone is not enough).
  png_set_chunk_malloc_max(png, std::max<size_t>(1, std::min(bytes.size(), kMaxPngAllocation)));
  png_set_chunk_cache_max(png, 128);
  png_read_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info);
  const png_uint_32 height = png_get_image_height(png, info);
  const int color_type = png_get_color_type(png, info);
  const int bit_depth = png_get_bit_depth(png, info);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color_type == PNG_COLOR_TYPE_GRAY && bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  // Transparency of a palette or RGB image becomes alpha; a grey image (depth) stays one channel.
  if ((color_type & PNG_COLOR_MASK_COLOR) != 0 && png_get_valid(png, info, PNG_INFO_tRNS) != 0)
    png_set_tRNS_to_alpha(png);
  if (color_type == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  if ((color_type & PNG_COLOR_MASK_COLOR) != 0 || color_type == PNG_COLOR_TYPE_GRAY_ALPHA)
    png_set_bgr(png);
  if (bit_depth == 16) png_set_swap(png);  // PNG is big-endian, cv::Mat native (little) endian
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  const int channels = png_get_channels(png, info);
  const int depth_bits = png_get_bit_depth(png, info);
  const size_t row_bytes = png_get_rowbytes(png, info);
  const size_t total = static_cast<size_t>(height) * row_bytes;
  if (total > kMaxImageBytes || total / kMaxDeflateRatio > bytes.size() + 1024 ||
      (depth_bits != 8 && depth_bits != 16) || channels < 1 || channels > 4) {
    png_destroy_read_struct(&png, &info, nullptr);
    if (depth_bits != 8 && depth_bits != 16) {
      return Status::Error(path + ": cannot decode PNG (" + std::to_string(depth_bits) +
                           "-bit samples)");
    }
    return Status::Error(path + ": PNG of " + std::to_string(width) + "x" + std::to_string(height) +
                         " pixels is larger than " +
                         (total > kMaxImageBytes
                              ? "the limit of 512 MiB"
                              : "its " + std::to_string(bytes.size()) + "-byte file can hold"));
  }
  state.image.create(static_cast<int>(height), static_cast<int>(width),
                     CV_MAKETYPE(depth_bits == 16 ? CV_16U : CV_8U, channels));
  state.rows.resize(height);
  for (png_uint_32 y = 0; y < height; ++y)
    state.rows[y] = state.image.ptr<png_byte>(static_cast<int>(y));
  png_read_image(png, state.rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  *mat = std::move(state.image);
  return Status::Ok();
}

// Reads and decodes an image with its own bit depth and channels; errors name the file. PNGs are
// decoded by libpng directly (DecodePng); JPEGs (colour only) by OpenCV. Nothing else is handed to
// OpenCV: its other decoders (JPEG 2000, TIFF, ...) print lines of their own on bad input.
Status DecodeFile(const std::string& path, bool require_png, cv::Mat* mat) {
  std::string bytes;
  MOCAP_RETURN_IF_ERROR(ReadFile(path, &bytes));
  mat->release();
  if (HasPngSignature(bytes)) return DecodePng(path, bytes, mat);
  if (require_png) return Status::Error(path + ": not a PNG file");
  if (!HasJpegSignature(bytes)) return Status::Error(path + ": not a PNG or JPEG file");
  if (bytes.size() > static_cast<size_t>(std::numeric_limits<int>::max()))
    return Status::Error(path + ": image file larger than 2 GiB");
  const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1, bytes.data());
  try {
    cv::imdecode(buffer, cv::IMREAD_UNCHANGED, mat);
  } catch (const cv::Exception& e) {
    return Status::Error(path + ": cannot decode image (" + Excerpt(e.msg, 80) + ")");
  }
  if (mat->empty()) return Status::Error(path + ": cannot decode image (corrupt or unsupported)");
  return Status::Ok();
}

uint32_t Crc32(const unsigned char* data, size_t size, uint32_t crc = 0xffffffffu) {
  for (size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return crc;
}

// The tEXt chunk "Software: libmocap" that marks a PNG as written by us (PngFileKind).
const std::string& MarkerChunk() {
  static const std::string chunk = [] {
    const std::string body = std::string("tEXtSoftware") + '\0' + kPngMarkerText;
    std::string out(4, '\0');
    const uint32_t length = static_cast<uint32_t>(body.size() - 4);
    for (int k = 0; k < 4; ++k) out[k] = static_cast<char>(length >> (24 - 8 * k));
    out += body;
    const uint32_t crc =
        Crc32(reinterpret_cast<const unsigned char*>(body.data()), body.size()) ^ 0xffffffffu;
    for (int k = 0; k < 4; ++k) out += static_cast<char>(crc >> (24 - 8 * k));
    return out;
  }();
  return chunk;
}

Status EncodeAndWrite(const std::string& path, const cv::Mat& mat) {
  if (mat.empty()) return Status::Error(path + ": cannot write an empty image");
  std::vector<uchar> encoded;
  try {
    // Level 1: large depth sequences are written often; higher levels gain little on noisy depth.
    if (!cv::imencode(".png", mat, encoded, {cv::IMWRITE_PNG_COMPRESSION, 1})) {
      return Status::Error(path + ": PNG encoding failed");
    }
  } catch (const cv::Exception& e) {
    return Status::Error(path + ": PNG encoding failed (" + e.msg + ")");
  }
  std::string png(reinterpret_cast<const char*>(encoded.data()), encoded.size());
  // The marker goes just before the IEND chunk (the last 12 bytes of every PNG).
  if (png.size() > 12 && png.compare(png.size() - 8, 4, "IEND") == 0) {
    png.insert(png.size() - 12, MarkerChunk());
  }
  return WriteFileAtomically(path, png);
}

uint32_t ReadBigEndian32(const unsigned char* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}

// Key colours of a turbo-like map (dark blue -> cyan -> green -> yellow -> red -> dark red).
constexpr std::array<std::array<float, 3>, 9> kTurboKeys = {{
    {0.19f, 0.07f, 0.23f},
    {0.27f, 0.40f, 0.85f},
    {0.16f, 0.69f, 0.98f},
    {0.10f, 0.90f, 0.71f},
    {0.46f, 0.99f, 0.35f},
    {0.80f, 0.92f, 0.21f},
    {0.99f, 0.64f, 0.15f},
    {0.89f, 0.29f, 0.04f},
    {0.48f, 0.02f, 0.01f},
}};

const std::array<Rgb8, 256>& TurboTable() {
  static const std::array<Rgb8, 256> table = [] {
    std::array<Rgb8, 256> t{};
    for (int i = 0; i < 256; ++i) {
      const float x = i / 255.0f * (kTurboKeys.size() - 1);
      const int k = std::min(static_cast<int>(x), static_cast<int>(kTurboKeys.size()) - 2);
      const float f = x - k;
      uint8_t rgb[3];
      for (int c = 0; c < 3; ++c) {
        const float v = kTurboKeys[k][c] * (1 - f) + kTurboKeys[k + 1][c] * f;
        rgb[c] = static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
      }
      t[i] = Rgb8{rgb[0], rgb[1], rgb[2]};
    }
    return t;
  }();
  return table;
}

}  // namespace

OutputKind PngFileKind() {
  OutputKind kind;
  kind.description = "PNG picture";
  kind.folder = false;
  kind.is_ours = [](const std::string& path) {
    std::string data;
    const bool ours = ReadFile(path, &data).ok() && data.size() > 8 &&
                      data.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0 &&
                      data.find(MarkerChunk()) != std::string::npos;
    if (ours) return Status::Ok();
    return Status::Error(path +
                         ": exists and is not a picture written by libmocap; refusing to "
                         "overwrite it (choose another name)");
  };
  return kind;
}

Status ReadPngInfo(const std::string& path, PngInfo* info) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    return Status::Error(
        path + (std::filesystem::exists(path, error) ? ": is not a file" : ": no such file"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(path + ": cannot open");
  unsigned char header[26];
  in.read(reinterpret_cast<char*>(header), sizeof(header));
  if (in.gcount() != static_cast<std::streamsize>(sizeof(header)) ||
      std::memcmp(header, kPngSignature, 8) != 0 || std::memcmp(header + 12, "IHDR", 4) != 0) {
    return Status::Error(path + ": not a PNG file");
  }
  info->width = static_cast<int>(ReadBigEndian32(header + 16));
  info->height = static_cast<int>(ReadBigEndian32(header + 20));
  info->bit_depth = header[24];
  switch (header[25]) {  // PNG colour type
    case 0:
      info->channels = 1;
      break;  // grey
    case 2:
      info->channels = 3;
      break;  // RGB
    case 3:
      info->channels = 3;
      break;  // palette, decoded to RGB
    case 4:
      info->channels = 2;
      break;  // grey + alpha
    case 6:
      info->channels = 4;
      break;  // RGBA
    default:
      return Status::Error(path + ": not a PNG file (bad colour type)");
  }
  return Status::Ok();
}

Status ReadDepthPng(const std::string& path, DepthImage* depth) {
  cv::Mat mat;
  MOCAP_RETURN_IF_ERROR(DecodeFile(path, /*require_png=*/true, &mat));
  if (mat.type() != CV_16UC1) {
    return Status::Error(path + ": expected a 16-bit single-channel PNG (depth in mm), found " +
                         DescribeMat(mat));
  }
  depth->Resize(mat.cols, mat.rows);
  for (int y = 0; y < mat.rows; ++y) {
    std::memcpy(depth->row(y), mat.ptr<uint16_t>(y), sizeof(uint16_t) * mat.cols);
  }
  return Status::Ok();
}

Status WriteDepthPng(const std::string& path, const DepthImage& depth) {
  const cv::Mat mat(depth.height(), depth.width(), CV_16UC1, const_cast<uint16_t*>(depth.data()));
  return EncodeAndWrite(path, mat);
}

Status ReadColorImage(const std::string& path, ColorImage* color) {
  cv::Mat mat;
  MOCAP_RETURN_IF_ERROR(DecodeFile(path, /*require_png=*/false, &mat));
  const int channels = mat.channels();
  if (mat.depth() != CV_8U || (channels != 1 && channels != 3 && channels != 4)) {
    return Status::Error(path + ": expected an 8-bit grey, RGB or RGBA image, found " +
                         DescribeMat(mat));
  }
  color->Resize(mat.cols, mat.rows);
  for (int y = 0; y < mat.rows; ++y) {
    const uint8_t* in = mat.ptr<uint8_t>(y);
    Rgb8* out = color->row(y);
    for (int x = 0; x < mat.cols; ++x, in += channels) {
      // OpenCV stores colour as BGR(A).
      out[x] = channels == 1 ? Rgb8{in[0], in[0], in[0]} : Rgb8{in[2], in[1], in[0]};
    }
  }
  return Status::Ok();
}

Status WriteColorPng(const std::string& path, const ColorImage& color) {
  cv::Mat bgr(color.height(), color.width(), CV_8UC3);
  for (int y = 0; y < color.height(); ++y) {
    const Rgb8* in = color.row(y);
    uint8_t* out = bgr.ptr<uint8_t>(y);
    for (int x = 0; x < color.width(); ++x, out += 3) {
      out[0] = in[x].b;
      out[1] = in[x].g;
      out[2] = in[x].r;
    }
  }
  return EncodeAndWrite(path, bgr);
}

Status ReplaceColorPng(const std::string& path, const ColorImage& color) {
  MOCAP_RETURN_IF_ERROR(CheckOutput(path, PngFileKind()));
  const std::filesystem::path target(path);
  MOCAP_RETURN_IF_ERROR(
      EnsureDirectory(target.has_parent_path() ? target.parent_path().string() : "."));
  return WriteColorPng(path, color);
}

Status ReadLabelPng(const std::string& path, LabelImage* labels) {
  cv::Mat mat;
  MOCAP_RETURN_IF_ERROR(DecodeFile(path, /*require_png=*/true, &mat));
  if (mat.type() != CV_8UC1) {
    return Status::Error(path + ": expected an 8-bit single-channel PNG (labels), found " +
                         DescribeMat(mat));
  }
  labels->Resize(mat.cols, mat.rows);
  for (int y = 0; y < mat.rows; ++y) std::memcpy(labels->row(y), mat.ptr<uint8_t>(y), mat.cols);
  return Status::Ok();
}

Status WriteLabelPng(const std::string& path, const LabelImage& labels) {
  const cv::Mat mat(labels.height(), labels.width(), CV_8UC1, const_cast<uint8_t*>(labels.data()));
  return EncodeAndWrite(path, mat);
}

void ColorizeDepth(const DepthImage& depth, uint16_t near_mm, uint16_t far_mm, ColorImage* color) {
  const std::array<Rgb8, 256>& table = TurboTable();
  const int range = std::max(1, static_cast<int>(far_mm) - static_cast<int>(near_mm));
  color->Resize(depth.width(), depth.height());
  for (int y = 0; y < depth.height(); ++y) {
    const uint16_t* in = depth.row(y);
    Rgb8* out = color->row(y);
    for (int x = 0; x < depth.width(); ++x) {
      if (in[x] == 0) {
        out[x] = Rgb8{0, 0, 0};
        continue;
      }
      const int offset = std::clamp(static_cast<int>(in[x]) - near_mm, 0, range);
      out[x] = table[offset * 255 / range];
    }
  }
}

Rgb8 PartColor(int label) {
  // Distinct colours, neighbouring labels far apart in hue.
  static constexpr Rgb8 kColors[16] = {
      {230, 25, 75},  {60, 180, 75},   {255, 225, 25}, {0, 130, 200},
      {245, 130, 48}, {145, 30, 180},  {70, 240, 240}, {240, 50, 230},
      {210, 245, 60}, {250, 190, 212}, {0, 128, 128},  {220, 190, 255},
      {170, 110, 40}, {255, 250, 200}, {128, 0, 0},    {170, 255, 195},
  };
  if (label >= 0 && label < 16) return kColors[label];
  if (label == 255) return Rgb8{0, 0, 0};
  return Rgb8{255, 255, 255};
}

void ColorizeLabels(const LabelImage& labels, ColorImage* color) {
  color->Resize(labels.width(), labels.height());
  for (int y = 0; y < labels.height(); ++y) {
    const uint8_t* in = labels.row(y);
    Rgb8* out = color->row(y);
    for (int x = 0; x < labels.width(); ++x) out[x] = PartColor(in[x]);
  }
}

}  // namespace mocap
