#include <algorithm>
#include <cstdio>
#include <future>
#include <memory>
#include <phongcl/error.hpp>
#include <phongcl/sequence.hpp>

#include "image_file.hpp"

namespace phongcl {
namespace {

struct FrameNumberConversion {
  std::size_t begin = std::string::npos;  // npos: the pattern has none
  std::size_t end = 0;
  int digits = 0;
};

FrameNumberConversion find_conversion(const std::string& pattern) {
  FrameNumberConversion found;
  for (std::size_t at = pattern.find('%'); at != std::string::npos; at = pattern.find('%', at)) {
    if (at + 1 < pattern.size() && pattern[at + 1] == '%') {
      at += 2;
      continue;
    }
    std::size_t cursor = at + 1;
    int digits = 0;
    if (cursor < pattern.size() && pattern[cursor] == '0') {
      ++cursor;
      while (cursor < pattern.size() && pattern[cursor] >= '0' && pattern[cursor] <= '9' &&
             digits < 100) {
        digits = digits * 10 + (pattern[cursor++] - '0');
      }
    }
    if (cursor >= pattern.size() || pattern[cursor] != 'd' || found.begin != std::string::npos) {
      throw Error("'" + pattern + "': a frame pattern holds one %d or %0Nd (and %% for a %)");
    }
    found = {at, cursor + 1, digits};
    at = cursor + 1;
  }
  return found;
}

std::string unescape_percent(const std::string& text) {
  std::string result;
  for (std::size_t at = 0; at < text.size(); ++at) {
    result += text[at];
    if (text[at] == '%' && at + 1 < text.size() && text[at + 1] == '%') ++at;
  }
  return result;
}

// A frame's inputs; a G-buffer or scene without a frame number is loaded once and shared.
class FrameLoader {
 public:
  explicit FrameLoader(const SequenceOptions& sequence)
      : sequence_(sequence),
        scene_per_frame_(has_frame_number(sequence.scene_pattern)),
        gbuffer_per_frame_(has_frame_number(sequence.gbuffer_pattern)) {}

  bool gbuffer_per_frame() const { return gbuffer_per_frame_; }

  std::shared_ptr<const Scene> scene(int frame) {
    if (!scene_ || scene_per_frame_) {
      scene_ = std::make_shared<const Scene>(
          load_scene(frame_path(sequence_.scene_pattern, frame), sequence_.limits));
    }
    return scene_;
  }

  // Only the colour passes `scene` names are read: a G-buffer read once is read again if
  // a later frame's scene names one it does not hold.
  std::shared_ptr<const GBuffer> gbuffer(int frame, const Scene& scene) {
    const std::vector<std::string> passes = colour_passes_used(scene);
    const bool passes_missing =
        gbuffer_ && std::any_of(passes.begin(), passes.end(), [&](const std::string& pass) {
          return gbuffer_->colour_passes.count(pass) == 0;
        });
    if (!gbuffer_ || gbuffer_per_frame_ || passes_missing) {
      gbuffer_ = std::make_shared<const GBuffer>(
          load_gbuffer(frame_path(sequence_.gbuffer_pattern, frame), sequence_.limits, passes));
    }
    return gbuffer_;
  }

 private:
  const SequenceOptions& sequence_;
  const bool scene_per_frame_;
  const bool gbuffer_per_frame_;
  std::shared_ptr<const Scene> scene_;      // the latest loaded
  std::shared_ptr<const GBuffer> gbuffer_;  // the latest loaded
};

// Hands out the frames: first..last in order, or as next_frame says.
class FrameOrder {
 public:
  explicit FrameOrder(const SequenceOptions& sequence)
      : sequence_(sequence), counter_(sequence.first_frame) {}
  int take() { return sequence_.next_frame ? sequence_.next_frame() : counter_++; }
  bool in_range(int frame) const {
    return frame >= sequence_.first_frame && frame <= sequence_.last_frame;
  }

 private:
  const SequenceOptions& sequence_;
  int counter_;
};

// EXR frames without the light-count AOV are written band by band (shade_to_exr): no
// frame's image is ever whole in memory, nor a G-buffer that has a file per frame
// (shade_file_to_exr reads its rows band by band). Each frame's scene is read while the
// frame before is shaded; reading, shading and writing overlap within a frame.
void render_in_bands(DeviceGroup& devices, const SequenceOptions& sequence, int frame_count) {
  FrameLoader loader(sequence);
  FrameOrder order(sequence);
  int frame = order.take();
  if (!order.in_range(frame)) return;
  std::shared_ptr<const Scene> scene = loader.scene(frame);
  for (int frames_done = 1;; ++frames_done) {
    const int next = order.take();
    std::future<std::shared_ptr<const Scene>> next_scene;
    if (order.in_range(next))
      next_scene = std::async(std::launch::async, &FrameLoader::scene, &loader, next);
    const std::string out = frame_path(sequence.out_pattern, frame);
    const ShadeStats stats =
        loader.gbuffer_per_frame()
            ? shade_file_to_exr(devices, frame_path(sequence.gbuffer_pattern, frame), *scene,
                                sequence.shade, out, sequence.save, sequence.limits)
            : shade_to_exr(devices, *loader.gbuffer(frame, *scene), *scene, sequence.shade, out,
                           sequence.save);
    if (sequence.frame_written) sequence.frame_written(frame, Image{}, stats);
    if (sequence.progress) sequence.progress(frames_done, frame_count);
    // A failed load of frame k+1 is reported after frame k is written.
    if (!next_scene.valid()) break;
    scene = next_scene.get();
    frame = next;
  }
}

// Other frames are shaded whole: loading frame k+1 and writing frame k-1 run while frame
// k is shaded.
void render_whole_frames(DeviceGroup& devices, const SequenceOptions& sequence, int frame_count) {
  FrameLoader loader(sequence);
  FrameOrder order(sequence);
  struct FrameInput {
    std::shared_ptr<const Scene> scene;
    std::shared_ptr<const GBuffer> gbuffer;
  };
  auto load = [&loader](int frame) {
    FrameInput input;
    input.scene = loader.scene(frame);
    input.gbuffer = loader.gbuffer(frame, *input.scene);
    return input;
  };
  auto save = [&sequence](Image image, int frame, ShadeStats stats) {
    save_image(image, frame_path(sequence.out_pattern, frame), sequence.save);
    if (sequence.frame_written) sequence.frame_written(frame, image, stats);
  };
  int frame = order.take();
  if (!order.in_range(frame)) return;
  FrameInput current = load(frame);
  std::future<void> previous_save;
  int frames_done = 0;
  for (;;) {
    const int next = order.take();
    std::future<FrameInput> next_load;
    if (order.in_range(next)) next_load = std::async(std::launch::async, load, next);
    Image image;
    const ShadeStats frame_stats =
        devices.shade(*current.gbuffer, *current.scene, sequence.shade, image);
    if (previous_save.valid()) {
      previous_save.get();
      if (sequence.progress) sequence.progress(++frames_done, frame_count);
    }
    previous_save = std::async(std::launch::async, save, std::move(image), frame, frame_stats);
    // A failed load of frame k+1 is reported after frame k is written (the future of
    // previous_save waits in its destructor), as a frame-by-frame run would leave it.
    if (!next_load.valid()) break;
    current = next_load.get();
    frame = next;
  }
  previous_save.get();
  if (sequence.progress) sequence.progress(++frames_done, frame_count);
}

}  // namespace

bool has_frame_number(const std::string& pattern) {
  return find_conversion(pattern).begin != std::string::npos;
}

std::string frame_path(const std::string& pattern, int frame) {
  const FrameNumberConversion conversion = find_conversion(pattern);
  if (conversion.begin == std::string::npos) return unescape_percent(pattern);
  std::string number = std::to_string(frame);
  if (frame >= 0 && int(number.size()) < conversion.digits) {
    number.insert(0, std::size_t(conversion.digits) - number.size(), '0');
  }
  return unescape_percent(pattern.substr(0, conversion.begin)) + number +
         unescape_percent(pattern.substr(conversion.end));
}

std::pair<int, int> parse_frame_range(const std::string& text) {
  int first = 0, last = 0;
  char dash = 0, extra = 0;
  const int fields = std::sscanf(text.c_str(), "%d%c%d%c", &first, &dash, &last, &extra);
  if (fields == 1) last = first;
  if (!((fields == 1) || (fields == 3 && dash == '-')) || first < 0) {
    throw Error("frame range '" + text + "': expected FIRST-LAST, e.g. 1-16, or one frame number");
  }
  if (last < first) {
    throw Error("frame range '" + text + "': FIRST (" + std::to_string(first) +
                ") comes after LAST (" + std::to_string(last) + ")");
  }
  return {first, last};
}

void render_sequence(DeviceGroup& devices, const SequenceOptions& sequence) {
  const int frame_count = sequence.last_frame - sequence.first_frame + 1;
  if (frame_count < 1) throw Error("render_sequence: the last frame comes before the first");
  if (frame_count > 1 && !has_frame_number(sequence.out_pattern)) {
    throw Error("'" + sequence.out_pattern +
                "': the output of several frames needs a frame number such as %04d");
  }
  if (detail::lower_extension(sequence.out_pattern) == ".exr" && !sequence.shade.light_count_aov) {
    render_in_bands(devices, sequence, frame_count);
  } else {
    render_whole_frames(devices, sequence, frame_count);
  }
}

}  // namespace phongcl
