#include <algorithm>
#include <cstdio>
#include <future>
#include <memory>
#include <phongcl/error.hpp>
#include <phongcl/sequence.hpp>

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
struct FrameInput {
  std::shared_ptr<const GBuffer> gbuffer;
  std::shared_ptr<const Scene> scene;
};

class FrameLoader {
 public:
  explicit FrameLoader(const SequenceOptions& sequence)
      : sequence_(sequence),
        scene_per_frame_(has_frame_number(sequence.scene_pattern)),
        gbuffer_per_frame_(has_frame_number(sequence.gbuffer_pattern)) {}

  FrameInput load(int frame) {
    const std::string gbuffer_path = frame_path(sequence_.gbuffer_pattern, frame);
    if (!scene_ || scene_per_frame_) {
      scene_ = std::make_shared<const Scene>(
          load_scene(frame_path(sequence_.scene_pattern, frame), sequence_.limits));
    }
    // Only the colour passes the scene names are read: a G-buffer read once is read again
    // if a later frame's scene names one it does not hold.
    const std::vector<std::string> passes = colour_passes_used(*scene_);
    const bool passes_missing =
        gbuffer_ && std::any_of(passes.begin(), passes.end(), [&](const std::string& pass) {
          return gbuffer_->colour_passes.count(pass) == 0;
        });
    if (!gbuffer_ || gbuffer_per_frame_ || passes_missing) {
      gbuffer_ =
          std::make_shared<const GBuffer>(load_gbuffer(gbuffer_path, sequence_.limits, passes));
    }
    return {gbuffer_, scene_};
  }

 private:
  const SequenceOptions& sequence_;
  const bool scene_per_frame_;
  const bool gbuffer_per_frame_;
  std::shared_ptr<const Scene> scene_;      // the latest loaded
  std::shared_ptr<const GBuffer> gbuffer_;  // the latest loaded
};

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
  FrameLoader loader(sequence);
  auto save = [&sequence](Image image, int frame, ShadeStats stats) {
    save_image(image, frame_path(sequence.out_pattern, frame), sequence.save);
    if (sequence.frame_written) sequence.frame_written(frame, image, stats);
  };
  // The frames in order, or as next_frame hands them out.
  int counter = sequence.first_frame;
  auto take = [&] { return sequence.next_frame ? sequence.next_frame() : counter++; };
  auto in_range = [&](int f) { return f >= sequence.first_frame && f <= sequence.last_frame; };
  int frame = take();
  if (!in_range(frame)) return;
  FrameInput current = loader.load(frame);
  std::future<void> previous_save;
  int frames_done = 0;
  for (;;) {
    const int next = take();
    std::future<FrameInput> next_load;
    if (in_range(next))
      next_load = std::async(std::launch::async, &FrameLoader::load, &loader, next);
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

}  // namespace phongcl
