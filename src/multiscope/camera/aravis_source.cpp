#include "multiscope/camera/aravis_source.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>

#include "multiscope/camera/aravis_device.h"
#include "multiscope/camera/pixel_format.h"
#include "multiscope/common/error.h"

namespace multiscope::camera {

namespace {

using Clock = std::chrono::steady_clock;

// GigE Vision bootstrap register "control channel privilege": bit 1 is
// control access, bit 0 exclusive access (GigE Vision 2.0, table 28-1).
constexpr guint64 kGvControlPrivilege = 0x0A00;
constexpr guint32 kGvControlBits = 0x3;
constexpr guint kMinSocketBufferBytes = 256 * 1024;

// The flag the device's "control-lost" signal raises, from Aravis's
// heartbeat thread; the handler owns a reference so that a late emission
// never touches a destroyed source.
using LostFlag = std::shared_ptr<std::atomic<bool>>;

void on_control_lost(ArvDevice*, gpointer data) { (*static_cast<LostFlag*>(data))->store(true); }
void free_flag(gpointer data, GClosure*) { delete static_cast<LostFlag*>(data); }

class AravisSource final : public FrameSource {
 public:
  AravisSource(std::string uri, const AravisOptions& o);
  ~AravisSource() override;
  AravisSource(const AravisSource&) = delete;
  AravisSource& operator=(const AravisSource&) = delete;

  std::optional<Frame> read() override;
  std::string describe() const override { return uri_; }
  SourceInfo info() const override { return info_; }
  SourceStats stats() const override { return {delivered_, gaps_ + underruns_, incomplete_}; }

 private:
  void start_stream(int buffers);
  void count_frame_id(uint64_t id);
  void trigger();
  [[noreturn]] void no_frame();
  Frame to_frame(ArvBuffer* b);

  std::string uri_;
  AravisOptions opt_;
  aravis::GPtr<ArvCamera> camera_;
  aravis::GPtr<ArvStream> stream_;
  std::string who_;
  SourceInfo info_;
  ArvPixelFormat format_code_ = 0;
  bool gige_ = false;
  LostFlag control_lost_ = std::make_shared<std::atomic<bool>>(false);
  gulong lost_handler_ = 0;
  bool triggered_ = false;  // a software trigger is out, its frame not yet read
  bool gone_ = false;       // the camera stopped answering: nothing more to tell it
  uint64_t delivered_ = 0, gaps_ = 0, underruns_ = 0, incomplete_ = 0;
  std::optional<uint64_t> last_frame_id_;
};

AravisSource::AravisSource(std::string uri, const AravisOptions& o)
    : uri_(std::move(uri)), opt_(o), camera_(aravis::open_camera(o.device_id)) {
  ArvCamera* c = camera_.get();
  who_ = aravis::camera_name(c, o.device_id);
  gige_ = arv_camera_is_gv_device(c);
  aravis::configure(c, o, who_);
  info_ = aravis::read_info(c, o.device_id);
  GError* e = nullptr;
  format_code_ = arv_camera_get_pixel_format(c, &e);
  aravis::throw_if(e, who_ + ": PixelFormat");
  lost_handler_ = g_signal_connect_data(arv_camera_get_device(c), "control-lost", G_CALLBACK(on_control_lost),
                                        new LostFlag(control_lost_), free_flag, GConnectFlags(0));
  start_stream(o.buffers);
}

void AravisSource::start_stream(int buffers) {
  ArvCamera* c = camera_.get();
  GError* e = nullptr;
  // As root, Aravis would read GigE Vision packets through a packet socket,
  // which on loopback delivers nothing; the plain UDP socket works everywhere.
  if (gige_) arv_camera_gv_set_stream_options(c, ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
  stream_.reset(arv_camera_create_stream(c, nullptr, nullptr, &e));
  aravis::throw_if(e, who_ + ": creating the stream");
  if (!stream_) throw RuntimeFailure(who_ + ": creating the stream failed");
  const guint payload = arv_camera_get_payload(c, &e);
  aravis::throw_if(e, who_ + ": payload size");
  // A socket buffer that holds a whole frame: with the system's default
  // (about 200 KiB) larger frames overflow it and arrive incomplete. Aravis's
  // "auto" size is the frame's, which for frames of a few KiB is too small
  // for their packets' kernel overhead, so that nearly all arrive incomplete:
  // the frame's size, but never below the floor.
  if (gige_)
    g_object_set(stream_.get(), "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED, "socket-buffer-size",
                 gint(std::max<guint>(payload, kMinSocketBufferBytes)), nullptr);
  for (int i = 0; i < buffers; ++i) arv_stream_push_buffer(stream_.get(), arv_buffer_new(payload, nullptr));
  arv_camera_start_acquisition(c, &e);
  aravis::throw_if(e, who_ + ": starting the acquisition");
}

AravisSource::~AravisSource() {
  // A camera that is gone answers none of this; Aravis gives up after its
  // own timeouts. Errors here have nowhere to go.
  if (camera_ && !gone_) arv_camera_stop_acquisition(camera_.get(), nullptr);
  stream_.reset();
  if (lost_handler_) g_signal_handler_disconnect(arv_camera_get_device(camera_.get()), lost_handler_);
}

// GigE Vision frame ids are 16 bits and skip 0 when they wrap; a jump
// backwards that is not a wrap (the camera restarted its count) counts nothing.
void AravisSource::count_frame_id(uint64_t id) {
  if (last_frame_id_) {
    const uint64_t last = *last_frame_id_;
    if (id > last)
      gaps_ += id - last - 1;
    else if (last <= 0xFFFF && last > 0xFFFF - 4096 && id >= 1 && id < 4096)
      gaps_ += (0xFFFF - last) + (id - 1);
  }
  last_frame_id_ = id;
}

void AravisSource::trigger() {
  if (opt_.trigger != Trigger::software || triggered_) return;
  GError* e = nullptr;
  arv_camera_software_trigger(camera_.get(), &e);
  aravis::throw_if(e, who_ + ": TriggerSoftware");
  triggered_ = true;
}

Frame AravisSource::to_frame(ArvBuffer* b) {
  if (arv_buffer_get_image_pixel_format(b) != format_code_)
    throw RuntimeFailure(who_ + ": a frame came in another pixel format than " + info_.pixel_format);
  size_t size = 0;
  const void* data = arv_buffer_get_image_data(b, &size);
  gint pad_x = 0, pad_y = 0;
  arv_buffer_get_image_padding(b, &pad_x, &pad_y);
  Frame f;
  f.image = grey8_from_pixels(info_.pixel_format, data, size,
                              {arv_buffer_get_image_width(b), arv_buffer_get_image_height(b)}, size_t(pad_x));
  f.sequence = delivered_++;
  // The camera's clock; a device without one leaves 0, then the host's arrival time.
  const guint64 t_ns = arv_buffer_get_timestamp(b) ? arv_buffer_get_timestamp(b) : arv_buffer_get_system_timestamp(b);
  f.timestamp_s = double(t_ns) * 1e-9;
  return f;
}

std::optional<Frame> AravisSource::read() {
  const auto deadline = Clock::now() + std::chrono::duration<double>(opt_.timeout_s);
  trigger();
  for (;;) {
    if (control_lost_->load())
      throw RuntimeFailure(who_ + ": control of the camera was lost (it restarted, or another program took it)");
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - Clock::now());
    if (left.count() <= 0) break;
    // Short waits, so that a lost camera is noticed between them.
    ArvBuffer* b = arv_stream_timeout_pop_buffer(stream_.get(), guint64(std::min<int64_t>(left.count(), 100000)));
    if (!gige_) {
      guint64 completed = 0, failures = 0, underruns = 0;
      arv_stream_get_statistics(stream_.get(), &completed, &failures, &underruns);
      underruns_ = underruns;  // a fake or USB3 stream: one per frame it had no buffer for
    }
    if (!b) continue;
    count_frame_id(arv_buffer_get_frame_id(b));
    if (arv_buffer_get_status(b) != ARV_BUFFER_STATUS_SUCCESS) {
      ++incomplete_;
      arv_stream_push_buffer(stream_.get(), b);
      triggered_ = false;
      trigger();
      continue;
    }
    try {
      Frame f = to_frame(b);
      arv_stream_push_buffer(stream_.get(), b);
      triggered_ = false;
      return f;
    } catch (...) {
      arv_stream_push_buffer(stream_.get(), b);
      throw;
    }
  }
  no_frame();
}

// Nothing came in time: find out whether the camera is still there.
void AravisSource::no_frame() {
  ArvDevice* d = arv_camera_get_device(camera_.get());
  GError* e = nullptr;
  guint32 privilege = kGvControlBits;
  if (gige_)
    arv_device_read_register(d, kGvControlPrivilege, &privilege, &e);
  else
    arv_device_get_integer_feature_value(d, "Width", &e);
  if (e) {
    const std::string why = e->message ? e->message : "no reply";
    g_error_free(e);
    gone_ = true;
    throw RuntimeFailure(who_ + ": the camera does not answer (" + why + ")");
  }
  if ((privilege & kGvControlBits) == 0)
    throw RuntimeFailure(who_ + ": control of the camera was lost (it restarted, or another program took it)");
  char t[32];
  std::snprintf(t, sizeof t, "%g", opt_.timeout_s);
  const char* hint = opt_.trigger == Trigger::line0 ? "no trigger on Line0 (timeout_s= waits longer)"
                                                    : "the stream does not arrive (check packet_size and the network)";
  throw RuntimeFailure(who_ + ": no frame within " + t + " s although the camera answers: " + hint);
}

}  // namespace

std::unique_ptr<FrameSource> open_aravis_source(const std::string& uri) {
  const AravisOptions o = parse_aravis_uri(uri);
  return std::make_unique<AravisSource>(uri, o);
}

}  // namespace multiscope::camera
