#include "mocap/sensor/openni_source.h"

#include <OpenNI.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <thread>

#include <glog/logging.h>

#include "mocap/io/file_util.h"
#include "mocap/sensor/oni_writer.h"

namespace mocap {

namespace {

// OpenNI2 is initialised once per process and never shut down (other sources may still use it).
Status InitialiseOpenNi() {
  static std::once_flag once;
  static Status status;
  std::call_once(once, [] {
    if (openni::OpenNI::initialize() != openni::STATUS_OK) {
      status = Status::Error(std::string("OpenNI2 does not initialise: ") +
                             openni::OpenNI::getExtendedError());
    }
  });
  return status;
}

std::string Extended() {
  const char* text = openni::OpenNI::getExtendedError();
  std::string s = text ? text : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (char& c : s)
    if (c == '\n') c = ' ';
  return s.empty() ? std::string("no detail from OpenNI2") : s;
}

// Pinhole intrinsics from OpenNI's fields of view (OpenNI assumes a centred principal point).
bool IntrinsicsFromFov(int width, int height, double hfov, double vfov, CameraIntrinsics* k) {
  if (!(hfov > 0.1 && hfov < 3.0 && vfov > 0.1 && vfov < 3.0) || width <= 0 || height <= 0) {
    return false;
  }
  k->width = width;
  k->height = height;
  k->fx = width / (2.0 * std::tan(hfov / 2.0));
  k->fy = height / (2.0 * std::tan(vfov / 2.0));
  k->cx = (width - 1) / 2.0;
  k->cy = (height - 1) / 2.0;
  k->distortion = {0, 0, 0, 0, 0};
  return true;
}

}  // namespace

bool OpenNiAvailable(std::string* error) {
  const Status status = InitialiseOpenNi();
  if (!status.ok() && error) *error = status.message();
  return status.ok();
}

Status ListOpenNiDevices(std::vector<std::string>* uris) {
  MOCAP_RETURN_IF_ERROR(InitialiseOpenNi());
  openni::Array<openni::DeviceInfo> devices;
  openni::OpenNI::enumerateDevices(&devices);
  uris->clear();
  for (int i = 0; i < devices.getSize(); ++i) uris->push_back(devices[i].getUri());
  if (uris->empty()) {
    return Status::NotFound("no OpenNI2 depth camera is attached");
  }
  return Status::Ok();
}

Status ResolveDevices(const std::string& devices, std::vector<std::string>* uris) {
  if (devices == "all") return ListOpenNiDevices(uris);
  uris->clear();
  size_t start = 0;
  while (start <= devices.size()) {
    const size_t comma = std::min(devices.find(',', start), devices.size());
    const std::string uri = devices.substr(start, comma - start);
    if (uri.empty()) return Status::Error("--devices " + devices + ": an empty device URI");
    uris->push_back(uri);
    start = comma + 1;
  }
  return Status::Ok();
}

struct OpenNiFrameSource::Impl {
  ~Impl() {
    // OpenNI's file player thread walks its stream list without a lock; stop the streams and let
    // it settle into its idle loop before the streams go away (else a rare crash at teardown).
    if (depth.isValid()) depth.stop();
    if (color.isValid()) color.stop();
    if (is_file) std::this_thread::sleep_for(std::chrono::milliseconds(30));
    if (depth.isValid()) depth.destroy();
    if (color.isValid()) color.destroy();
    if (device.isValid()) device.close();
  }

  Status ReadFrameOf(openni::VideoStream* stream, openni::VideoFrameRef* frame) {
    if (stream->readFrame(frame) != openni::STATUS_OK || !frame->isValid()) {
      return Status::Error(spec + ": cannot read a frame (" + Extended() + ")");
    }
    return Status::Ok();
  }

  // Copies an OpenNI depth frame into `out` (millimetres).
  Status CopyDepth(const openni::VideoFrameRef& frame, DepthImage* out) {
    const int w = frame.getWidth(), h = frame.getHeight();
    const openni::PixelFormat format = frame.getVideoMode().getPixelFormat();
    if (w != width || h != height) {
      return Status::Error(spec + ": depth frame " + std::to_string(frame.getFrameIndex()) +
                           " is " + std::to_string(w) + "x" + std::to_string(h) +
                           ", the stream is " + std::to_string(width) + "x" +
                           std::to_string(height));
    }
    if (format != openni::PIXEL_FORMAT_DEPTH_1_MM && format != openni::PIXEL_FORMAT_DEPTH_100_UM) {
      return Status::Error(spec + ": depth pixel format " + std::to_string(format) +
                           " is not supported (only 1 mm and 100 um depth)");
    }
    const int stride = frame.getStrideInBytes();
    if (stride < w * 2 || frame.getDataSize() < stride * (h - 1) + w * 2) {
      return Status::Error(spec + ": depth frame " + std::to_string(frame.getFrameIndex()) +
                           " holds " + std::to_string(frame.getDataSize()) + " bytes, too few");
    }
    out->Resize(w, h);
    const uint8_t* data = static_cast<const uint8_t*>(frame.getData());
    for (int y = 0; y < h; ++y) {
      std::memcpy(out->row(y), data + static_cast<size_t>(y) * stride, sizeof(uint16_t) * w);
    }
    if (format == openni::PIXEL_FORMAT_DEPTH_100_UM) {
      uint16_t* p = out->data();
      for (size_t i = 0; i < out->size(); ++i) p[i] = static_cast<uint16_t>((p[i] + 5) / 10);
    }
    return Status::Ok();
  }

  Status CopyColor(const openni::VideoFrameRef& frame, ColorImage* out) {
    const int w = frame.getWidth(), h = frame.getHeight();
    const int stride = frame.getStrideInBytes();
    if (frame.getVideoMode().getPixelFormat() != openni::PIXEL_FORMAT_RGB888 || stride < w * 3 ||
        frame.getDataSize() < stride * (h - 1) + w * 3) {
      return Status::Error(spec + ": colour frame " + std::to_string(frame.getFrameIndex()) +
                           " is not a complete RGB888 image");
    }
    out->Resize(w, h);
    const uint8_t* data = static_cast<const uint8_t*>(frame.getData());
    for (int y = 0; y < h; ++y) {
      std::memcpy(out->row(y), data + static_cast<size_t>(y) * stride, 3 * w);
    }
    return Status::Ok();
  }

  bool Exhausted() const {
    if (!is_file) return false;
    const bool depth_done = last_depth_index >= depth_total;
    const bool color_done = !has_color || last_color_index >= color_total;
    return depth_done && color_done;
  }

  // Moves the pending depth frame (and the matching colour, if any) into `out`.
  void EmitPending(MultiFrame* out) {
    out->cameras.resize(1);
    CameraFrame& camera = out->cameras[0];
    std::swap(camera.depth, pending_depth);  // the frame's old buffer becomes the next pending one
    camera.present = true;
    camera.timestamp_us = pending_timestamp;
    camera.source_index = pending_index;
    camera.has_color = false;
    if (have_color && std::llabs(color_timestamp - pending_timestamp) < half_period_us) {
      std::swap(camera.color, latest_color);
      have_color = false;  // each colour frame is used once
      camera.has_color = true;
    }
    out->index = emitted++;
    out->timestamp_us = pending_timestamp;
    has_pending = false;
  }

  std::string spec;
  openni::Device device;
  openni::VideoStream depth;
  openni::VideoStream color;
  bool has_color = false;
  bool is_file = false;
  int width = 0;
  int height = 0;
  CameraRig rig;
  int depth_total = -1;
  int color_total = -1;
  int timeout_ms = 5000;
  int64_t half_period_us = 16667;

  openni::VideoFrameRef frame;
  bool has_pending = false;
  DepthImage pending_depth;
  int64_t pending_timestamp = 0;
  int pending_index = 0;
  bool have_color = false;
  ColorImage latest_color;
  ColorImage scratch_color;
  int64_t color_timestamp = 0;
  int64_t first_timestamp = -1;
  int last_depth_index = 0;
  int last_color_index = 0;
  int dropped = 0;
  int emitted = 0;
  bool ended = false;
};

OpenNiFrameSource::OpenNiFrameSource() = default;
OpenNiFrameSource::~OpenNiFrameSource() = default;

const CameraRig& OpenNiFrameSource::rig() const {
  CHECK(impl_) << "OpenNiFrameSource::rig before Open";
  return impl_->rig;
}

int OpenNiFrameSource::num_frames() const { return impl_ ? impl_->depth_total : -1; }
int OpenNiFrameSource::dropped_frames() const { return impl_ ? impl_->dropped : 0; }

Status OpenNiFrameSource::SampleDepthFrames(int camera, int max_frames,
                                            const std::function<Status(const DepthImage&)>& visit) {
  CHECK(impl_) << "OpenNiFrameSource::SampleDepthFrames before Open";
  CHECK_EQ(camera, 0);
  if (!impl_->is_file) {
    return Status::NotFound(impl_->spec + ": a live device cannot be read ahead");
  }
  OpenNiFrameSource player;
  OpenNiSourceOptions options;
  options.read_color = false;
  options.timeout_ms = impl_->timeout_ms;
  MOCAP_RETURN_IF_ERROR(player.Open(impl_->spec, options));
  const int count = player.num_frames();
  const int samples = std::min(count, max_frames);
  MultiFrame frame;
  int position = 0;
  for (int k = 0; k < samples; ++k) {
    const int wanted =
        samples > 1
            ? static_cast<int>(std::lround(static_cast<double>(k) * (count - 1) / (samples - 1)))
            : 0;
    bool end = false;
    for (; position <= wanted; ++position) {
      MOCAP_RETURN_IF_ERROR(player.Next(&frame, &end));
      if (end) return Status::Ok();  // the recording was shorter than it said
    }
    MOCAP_RETURN_IF_ERROR(visit(frame.cameras[0].depth));
  }
  return Status::Ok();
}

SourceIdentity OpenNiFrameSource::identity() const {
  SourceIdentity out;
  if (!impl_) return out;
  out.path = impl_->spec;
  if (!impl_->is_file) return out;
  std::FILE* file = std::fopen(impl_->spec.c_str(), "rb");
  if (file == nullptr) return out;
  std::string head(1 << 20, '\0'), tail(1 << 20, '\0');
  head.resize(std::fread(head.data(), 1, head.size(), file));
  std::fseek(file, 0, SEEK_END);
  const long size = std::ftell(file);
  if (size > static_cast<long>(tail.size()))
    std::fseek(file, size - static_cast<long>(tail.size()), SEEK_SET);
  else
    std::fseek(file, 0, SEEK_SET);
  tail.resize(std::fread(tail.data(), 1, tail.size(), file));
  std::fclose(file);
  out.frames_hash = HexDigits(Fnv1a64(tail, Fnv1a64(head, Fnv1a64(std::to_string(size)))));
  return out;
}

Status OpenNiFrameSource::Open(const std::string& spec, const OpenNiSourceOptions& options) {
  impl_.reset();
  auto impl = std::make_unique<Impl>();
  impl->spec = spec;
  impl->timeout_ms = options.timeout_ms;
  const bool live = spec == "device" || spec.find("://") != std::string::npos ||
                    (spec.find('@') != std::string::npos && !std::filesystem::exists(spec));
  OniFileInfo info;
  if (!live) {
    // Our own structural check first: OpenNI's player is not robust to corrupt files.
    MOCAP_RETURN_IF_ERROR(InspectOniFile(spec, &info));
    bool has_depth = false;
    for (const OniStreamInfo& stream : info.streams) has_depth |= stream.node_type == 2;
    if (!has_depth) return Status::Error(spec + ": the recording has no depth stream");
  }
  MOCAP_RETURN_IF_ERROR(InitialiseOpenNi());
  const char* uri = spec == "device" ? openni::ANY_DEVICE : spec.c_str();
  if (impl->device.open(uri) != openni::STATUS_OK) {
    return Status::Error(spec + (live ? ": cannot open the device (" : ": cannot open (") +
                         Extended() + ")");
  }
  impl->is_file = impl->device.isFile();
  if (impl->is_file) {
    openni::PlaybackControl* playback = impl->device.getPlaybackControl();
    // Manual trigger (-1): the player hands out a frame only when one is read, so none is lost.
    if (playback == nullptr || playback->setRepeatEnabled(false) != openni::STATUS_OK ||
        playback->setSpeed(-1.0f) != openni::STATUS_OK) {
      return Status::Error(spec + ": cannot set up playback (" + Extended() + ")");
    }
  }
  if (!impl->device.hasSensor(openni::SENSOR_DEPTH) ||
      impl->depth.create(impl->device, openni::SENSOR_DEPTH) != openni::STATUS_OK) {
    return Status::Error(spec + ": no depth stream (" + Extended() + ")");
  }
  if (!impl->is_file) {
    openni::VideoMode mode = impl->depth.getVideoMode();
    mode.setResolution(options.width, options.height);
    mode.setFps(options.fps);
    mode.setPixelFormat(openni::PIXEL_FORMAT_DEPTH_1_MM);
    if (impl->depth.setVideoMode(mode) != openni::STATUS_OK) {
      return Status::Error(spec + ": the device has no " + std::to_string(options.width) + "x" +
                           std::to_string(options.height) + " depth mode at " +
                           std::to_string(options.fps) + " fps (" + Extended() + ")");
    }
  }
  const openni::VideoMode depth_mode = impl->depth.getVideoMode();
  impl->width = depth_mode.getResolutionX();
  impl->height = depth_mode.getResolutionY();
  const int fps = depth_mode.getFps() > 0 ? depth_mode.getFps() : 30;
  impl->half_period_us = static_cast<int64_t>(std::llround(5e5 / fps));

  RigCamera camera;
  camera.camera.name = options.camera_name;
  if (!IntrinsicsFromFov(impl->width, impl->height, impl->depth.getHorizontalFieldOfView(),
                         impl->depth.getVerticalFieldOfView(), &camera.camera.intrinsics)) {
    LOG(WARNING) << spec << ": no usable field of view; assuming Kinect v1 intrinsics";
    camera.camera.intrinsics =
        CameraIntrinsics::KinectV1().Scaled(static_cast<double>(impl->width) / 640.0);
    camera.camera.intrinsics.height = impl->height;
  }
  camera.has_extrinsics = false;

  if (options.read_color && impl->device.hasSensor(openni::SENSOR_COLOR) &&
      impl->color.create(impl->device, openni::SENSOR_COLOR) == openni::STATUS_OK) {
    if (!impl->is_file) {
      openni::VideoMode mode = impl->color.getVideoMode();
      mode.setResolution(options.width, options.height);
      mode.setFps(options.fps);
      mode.setPixelFormat(openni::PIXEL_FORMAT_RGB888);
      impl->color.setVideoMode(mode);
      if (impl->device.isImageRegistrationModeSupported(
              openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR)) {
        impl->device.setImageRegistrationMode(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR);
      }
      impl->device.setDepthColorSyncEnabled(true);
    }
    const openni::VideoMode color_mode = impl->color.getVideoMode();
    if (color_mode.getPixelFormat() == openni::PIXEL_FORMAT_RGB888) {
      impl->has_color = true;
      camera.has_color = true;
      const bool registered =
          impl->device.getImageRegistrationMode() == openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR ||
          (color_mode.getResolutionX() == impl->width &&
           color_mode.getResolutionY() == impl->height);
      camera.color_registered = registered;
      if (registered) {
        camera.color = camera.camera.intrinsics;
      } else if (!IntrinsicsFromFov(color_mode.getResolutionX(), color_mode.getResolutionY(),
                                    impl->color.getHorizontalFieldOfView(),
                                    impl->color.getVerticalFieldOfView(), &camera.color)) {
        LOG(WARNING) << spec << ": colour stream without a usable field of view; ignoring colour";
        impl->has_color = false;
        camera.has_color = false;
      }
    } else {
      LOG(WARNING) << spec << ": colour pixel format " << color_mode.getPixelFormat()
                   << " is not RGB888; ignoring colour";
    }
    if (!impl->has_color) impl->color.destroy();
  }
  impl->rig.fps = fps;
  impl->rig.cameras = {camera};

  if (impl->is_file) {
    openni::PlaybackControl* playback = impl->device.getPlaybackControl();
    impl->depth_total = playback->getNumberOfFrames(impl->depth);
    impl->color_total = impl->has_color ? playback->getNumberOfFrames(impl->color) : 0;
    if (impl->depth_total <= 0) return Status::Error(spec + ": the recording has no depth frames");
  }
  if (impl->depth.start() != openni::STATUS_OK ||
      (impl->has_color && impl->color.start() != openni::STATUS_OK)) {
    return Status::Error(spec + ": cannot start the streams (" + Extended() + ")");
  }
  impl_ = std::move(impl);
  return Status::Ok();
}

Status OpenNiFrameSource::Next(MultiFrame* out, bool* end) {
  CHECK(impl_) << "OpenNiFrameSource::Next before Open";
  Impl& s = *impl_;
  *end = false;
  if (s.ended) {
    *end = true;
    return Status::Ok();
  }
  openni::VideoStream* streams[2] = {&s.depth, &s.color};
  const int count = s.has_color ? 2 : 1;
  while (true) {
    if (s.Exhausted()) {
      if (s.has_pending) {
        s.EmitPending(out);
        return Status::Ok();
      }
      s.ended = true;
      *end = true;
      return Status::Ok();
    }
    int ready = -1;
    const openni::Status wait =
        openni::OpenNI::waitForAnyStream(streams, count, &ready, s.timeout_ms);
    if (wait != openni::STATUS_OK || ready < 0) {
      // A recording whose last frames were skipped ends here; anything else is an error.
      if (s.is_file && s.last_depth_index > 0 &&
          s.last_depth_index + s.dropped >= s.depth_total - 2) {
        s.depth_total = s.last_depth_index;
        s.color_total = s.last_color_index;
        continue;
      }
      return Status::Error(s.spec + ": no frame for " + std::to_string(s.timeout_ms) +
                           " ms (after " + std::to_string(s.last_depth_index) + " depth frames" +
                           (s.is_file ? " of " + std::to_string(s.depth_total) : std::string()) +
                           ")");
    }
    MOCAP_RETURN_IF_ERROR(s.ReadFrameOf(streams[ready], &s.frame));
    if (s.first_timestamp < 0) s.first_timestamp = static_cast<int64_t>(s.frame.getTimestamp());
    const int64_t timestamp = static_cast<int64_t>(s.frame.getTimestamp()) - s.first_timestamp;
    const int index = s.frame.getFrameIndex();
    if (ready == 1) {
      s.last_color_index = index;
      MOCAP_RETURN_IF_ERROR(s.CopyColor(s.frame, &s.scratch_color));
      const auto keep_colour = [&] {
        std::swap(s.latest_color, s.scratch_color);
        s.have_color = true;
        s.color_timestamp = timestamp;
      };
      if (s.has_pending && std::llabs(timestamp - s.pending_timestamp) < s.half_period_us) {
        keep_colour();  // the pending depth frame's own colour
        s.EmitPending(out);
        return Status::Ok();
      }
      if (s.has_pending && timestamp > s.pending_timestamp) {
        // Past the pending frame: it gets the colour before this one, if that matched.
        s.EmitPending(out);
        keep_colour();
        return Status::Ok();
      }
      keep_colour();
      continue;
    }
    if (s.is_file && index > s.last_depth_index + 1) s.dropped += index - s.last_depth_index - 1;
    s.last_depth_index = index;
    const bool emit_previous = s.has_pending;
    if (emit_previous) {
      // Hand out the previous depth frame; this one becomes pending in its place.
      s.EmitPending(out);
    }
    MOCAP_RETURN_IF_ERROR(s.CopyDepth(s.frame, &s.pending_depth));
    s.pending_timestamp = timestamp;
    s.pending_index = index;
    s.has_pending = true;
    if (!s.has_color && !emit_previous) {
      s.EmitPending(out);  // nothing to wait for
      return Status::Ok();
    }
    if (emit_previous) return Status::Ok();
  }
}

}  // namespace mocap
