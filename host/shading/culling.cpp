#include "culling.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <phongcl/error.hpp>
#include <thread>

namespace phongcl {
namespace {

using Vec3d = std::array<double, 3>;

// The tile lists stay below this many entries (4 bytes each): tiles grow where they would
// hold more, and a scene that needs more even with the largest tiles is refused.
constexpr std::uint64_t kMaxListEntries = std::uint64_t(1) << 26;
constexpr int kLargestTileShift = 12;
// Relative safety margin of the exact tests against rounding in the float kernel.
constexpr double kMargin = 1e-6;

// Runs body(begin, end) on [0, count) cut into one range per hardware thread.
template <typename Body>
void parallel_ranges(std::size_t count, Body body) {
  const std::size_t threads =
      std::min<std::size_t>(std::max(1u, std::thread::hardware_concurrency()), count);
  if (threads <= 1) {
    body(std::size_t{0}, count);
    return;
  }
  std::vector<std::thread> workers;
  for (std::size_t t = 0; t < threads; ++t) {
    workers.emplace_back(body, count * t / threads, count * (t + 1) / threads);
  }
  for (std::thread& worker : workers) worker.join();
}

// What the culling tests need to know about the pixels of one tile.
struct TileBounds {
  std::uint32_t pixels = 0;           // with geometry
  Vec3d low{}, high{};                // bounding box of the positions
  Vec3d normal_low{}, normal_high{};  // bounding box of the normals N as stored
  double plane_offset = -std::numeric_limits<double>::infinity();  // max of -N . p
  double plane_scale = 0;                                          // max of sum |N_c p_c|
  std::array<double, 3> ambient_low{}, direct_high{};              // min ka and max (kd + ks)
};

// Bounds of the union of two tiles: every test that culls a light for the union culls
// it for each part.
void merge_into(TileBounds& into, const TileBounds& part) {
  if (part.pixels == 0) return;
  if (into.pixels == 0) {
    into = part;
    return;
  }
  into.pixels += part.pixels;
  for (int c = 0; c < 3; ++c) {
    into.low[c] = std::min(into.low[c], part.low[c]);
    into.high[c] = std::max(into.high[c], part.high[c]);
    into.normal_low[c] = std::min(into.normal_low[c], part.normal_low[c]);
    into.normal_high[c] = std::max(into.normal_high[c], part.normal_high[c]);
    into.ambient_low[c] = std::min(into.ambient_low[c], part.ambient_low[c]);
    into.direct_high[c] = std::max(into.direct_high[c], part.direct_high[c]);
  }
  into.plane_offset = std::max(into.plane_offset, part.plane_offset);
  into.plane_scale = std::max(into.plane_scale, part.plane_scale);
}

double distance_to_box(const Vec3d& point, const Vec3d& low, const Vec3d& high) {
  double squared = 0;
  for (int c = 0; c < 3; ++c) {
    const double outside = std::max({low[c] - point[c], 0.0, point[c] - high[c]});
    squared += outside * outside;
  }
  return std::sqrt(squared);
}

// Four floats at a time (GCC's vector extensions: SSE on x86, NEON on Arm), selects as
// bit operations so that GCC and clang read them alike.
typedef float Floats __attribute__((vector_size(16)));
typedef std::int32_t Ints __attribute__((vector_size(16)));
constexpr int kLanes = 4;

Floats select(Ints mask, Floats if_true, Floats if_false) {
  return reinterpret_cast<Floats>((mask & reinterpret_cast<Ints>(if_true)) |
                                  (~mask & reinterpret_cast<Ints>(if_false)));
}
Floats min(Floats a, Floats b) { return select(a < b, a, b); }
Floats max(Floats a, Floats b) { return select(a > b, a, b); }
Floats absolute(Floats a) {
  return reinterpret_cast<Floats>(reinterpret_cast<Ints>(a) & 0x7fffffff);
}
Ints is_finite(Floats a) { return (a - a) == 0; }  // NaN for NaN and infinities

// `count` (1 to 4) values from `values`, the other lanes `fill`.
template <typename Vector, typename Value>
Vector load(const Value* values, int count, Value fill) {
  Vector v;
  if (count == kLanes) {
    std::memcpy(&v, values, sizeof v);
  } else {
    for (int lane = 0; lane < kLanes; ++lane) v[lane] = lane < count ? values[lane] : fill;
  }
  return v;
}

constexpr float kInf = std::numeric_limits<float>::infinity();
const Floats inf = {kInf, kInf, kInf, kInf};

// Running bounds of one tile's pixels, lane by lane.
struct LaneBounds {
  Floats low[3] = {inf, inf, inf}, high[3] = {-inf, -inf, -inf};
  Floats normal_low[3] = {inf, inf, inf}, normal_high[3] = {-inf, -inf, -inf};
  Floats plane_offset = -inf;  // max of -N . p
  Floats plane_scale = {};     // max of sum |N_c p_c|
  Ints pixels = {};            // with geometry
};

// The bounds of rectangles of pixels, with one thread's scratch space.
class BoundsScan {
 public:
  BoundsScan(const GBuffer& gbuffer, const std::vector<Material>& materials)
      : gbuffer_(gbuffer),
        materials_(materials),
        per_pixel_materials_(materials.size() > 1 && !gbuffer.material.empty()),
        seen_(materials.size(), 0) {}

  // Pixels [x_begin, x_end) x [y_begin, y_end); with row_step > 1 only every
  // row_step-th row (for estimates).
  TileBounds operator()(int x_begin, int x_end, int y_begin, int y_end, int row_step = 1) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    LaneBounds lanes;
    tile_materials_.clear();
    for (int y = y_begin; y < y_end; y += row_step) {
      for (int x = x_begin; x < x_end; x += kLanes) {
        const int n = std::min(kLanes, x_end - x);
        const std::size_t i = std::size_t(y) * std::size_t(gbuffer_.width) + std::size_t(x);
        const Floats p[3] = {load<Floats>(&gbuffer_.position_x[i], n, nan),
                             load<Floats>(&gbuffer_.position_y[i], n, nan),
                             load<Floats>(&gbuffer_.position_z[i], n, nan)};
        const Floats normal[3] = {load<Floats>(&gbuffer_.normal_x[i], n, nan),
                                  load<Floats>(&gbuffer_.normal_y[i], n, nan),
                                  load<Floats>(&gbuffer_.normal_z[i], n, nan)};
        // The kernel's background rule (is_background_pixel).
        Ints geometry = is_finite(p[0]) & is_finite(p[1]) & is_finite(p[2]) & is_finite(normal[0]) &
                        is_finite(normal[1]) & is_finite(normal[2]) &
                        ((normal[0] != 0) | (normal[1] != 0) | (normal[2] != 0));
        if (!gbuffer_.material.empty()) {
          const Ints material = load<Ints>(&gbuffer_.material[i], n, std::int32_t{-1});
          geometry &= material >= 0;
          for (int lane = 0; per_pixel_materials_ && lane < n; ++lane) {
            if (geometry[lane] && !seen_[std::size_t(material[lane])]) {
              seen_[std::size_t(material[lane])] = 1;
              tile_materials_.push_back(material[lane]);
            }
          }
        }
        for (int c = 0; c < 3; ++c) {
          lanes.low[c] = min(lanes.low[c], select(geometry, p[c], inf));
          lanes.high[c] = max(lanes.high[c], select(geometry, p[c], -inf));
          lanes.normal_low[c] = min(lanes.normal_low[c], select(geometry, normal[c], inf));
          lanes.normal_high[c] = max(lanes.normal_high[c], select(geometry, normal[c], -inf));
        }
        const Floats n_dot_p = normal[0] * p[0] + normal[1] * p[1] + normal[2] * p[2];
        const Floats terms =
            absolute(normal[0] * p[0]) + absolute(normal[1] * p[1]) + absolute(normal[2] * p[2]);
        lanes.plane_offset = max(lanes.plane_offset, select(geometry, -n_dot_p, -inf));
        lanes.plane_scale = max(lanes.plane_scale, select(geometry, terms, Floats{}));
        lanes.pixels -= geometry;  // -1 per pixel with geometry
      }
    }
    TileBounds b;
    for (int lane = 0; lane < kLanes; ++lane) b.pixels += std::uint32_t(lanes.pixels[lane]);
    if (b.pixels == 0) return b;
    b.plane_scale = 0;
    for (int lane = 0; lane < kLanes; ++lane) {
      b.plane_offset = std::max(b.plane_offset, double(lanes.plane_offset[lane]));
      b.plane_scale = std::max(b.plane_scale, double(lanes.plane_scale[lane]));
    }
    // N . p was rounded in float: at most 3 roundings of the sum of its terms' sizes.
    b.plane_offset += 4e-7 * b.plane_scale;
    for (int c = 0; c < 3; ++c) {
      b.low[c] = b.normal_low[c] = std::numeric_limits<double>::infinity();
      b.high[c] = b.normal_high[c] = -std::numeric_limits<double>::infinity();
      for (int lane = 0; lane < kLanes; ++lane) {
        b.low[c] = std::min(b.low[c], double(lanes.low[c][lane]));
        b.high[c] = std::max(b.high[c], double(lanes.high[c][lane]));
        b.normal_low[c] = std::min(b.normal_low[c], double(lanes.normal_low[c][lane]));
        b.normal_high[c] = std::max(b.normal_high[c], double(lanes.normal_high[c][lane]));
      }
    }
    if (!per_pixel_materials_) tile_materials_.push_back(0);
    bool first = true;
    for (std::int32_t index : tile_materials_) {
      seen_[std::size_t(index)] = 0;
      const Material& m = materials_[std::size_t(index)];
      for (int c = 0; c < 3; ++c) {
        const double ambient = m.ambient[c], direct = double(m.diffuse[c]) + m.specular[c];
        b.ambient_low[c] = first ? ambient : std::min(b.ambient_low[c], ambient);
        b.direct_high[c] = first ? direct : std::max(b.direct_high[c], direct);
      }
      first = false;
    }
    return b;
  }

 private:
  const GBuffer& gbuffer_;
  const std::vector<Material>& materials_;
  const bool per_pixel_materials_;
  std::vector<char> seen_;                    // materials met in the current rectangle
  std::vector<std::int32_t> tile_materials_;  // ... in the order met
};

// Bounds of each tile's pixels; with row_step > 1 only of every row_step-th row (for
// estimates).
std::vector<TileBounds> tile_bounds(const GBuffer& gbuffer, const TileLights& tiles,
                                    const std::vector<Material>& materials, int row_step = 1) {
  std::vector<TileBounds> bounds(tiles.tile_count());
  const int side = 1 << tiles.tile_shift, rows = 1 << tiles.tile_rows_shift;
  // Each thread takes whole rows of tiles, so no two write the same bounds.
  parallel_ranges(std::size_t(tiles.tiles_y),
                  [&](std::size_t first_tile_row, std::size_t end_tile_row) {
                    BoundsScan scan(gbuffer, materials);
                    for (int ty = int(first_tile_row); ty < int(end_tile_row); ++ty) {
                      for (int tx = 0; tx < tiles.tiles_x; ++tx) {
                        bounds[std::size_t(ty) * std::size_t(tiles.tiles_x) + std::size_t(tx)] =
                            scan(tx * side, std::min(gbuffer.width, (tx + 1) * side), ty * rows,
                                 std::min(gbuffer.height, (ty + 1) * rows), row_step);
                      }
                    }
                  });
  return bounds;
}

// Upper bound of N . (L - p) over the tile's pixels, and the size of its terms. N is the
// G-buffer's normal as stored: the sign of N . (L - p) does not depend on its length.
bool behind_every_surface(const TileBounds& b, const Vec3d& light) {
  double bound = b.plane_offset, scale = b.plane_scale;
  for (int c = 0; c < 3; ++c) {
    bound += std::max(b.normal_low[c] * light[c], b.normal_high[c] * light[c]);
    scale +=
        std::max(std::fabs(b.normal_low[c]), std::fabs(b.normal_high[c])) * std::fabs(light[c]);
  }
  return bound < -kMargin * scale;
}

// The same for a directional light, whose l = -direction is the same at every pixel:
// an upper bound of N . l over the tile's normals.
bool behind_every_surface_directional(const TileBounds& b, const Vec3d& l) {
  double bound = 0, scale = 0;
  for (int c = 0; c < 3; ++c) {
    bound += std::max(b.normal_low[c] * l[c], b.normal_high[c] * l[c]);
    scale += std::max(std::fabs(b.normal_low[c]), std::fabs(b.normal_high[c])) * std::fabs(l[c]);
  }
  return bound < -kMargin * scale;
}

// Whether a spot light's cone (half-angle outer) misses the sphere around the tile's
// bounding box: the sphere lies behind the light's plane, or farther from the cone's
// surface than its radius (the cone factor is 0 outside the outer angle).
bool outside_cone(const TileBounds& b, const Light& light, const Vec3d& position) {
  Vec3d centre, to_centre, axis{light.direction[0], light.direction[1], light.direction[2]};
  double radius_squared = 0;
  for (int c = 0; c < 3; ++c) {
    centre[c] = 0.5 * (b.low[c] + b.high[c]);
    radius_squared += 0.25 * (b.high[c] - b.low[c]) * (b.high[c] - b.low[c]);
    to_centre[c] = centre[c] - position[c];
  }
  const double axis_length = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  const double along =
      (to_centre[0] * axis[0] + to_centre[1] * axis[1] + to_centre[2] * axis[2]) / axis_length;
  const double squared =
      to_centre[0] * to_centre[0] + to_centre[1] * to_centre[1] + to_centre[2] * to_centre[2];
  const double across = std::sqrt(std::max(0.0, squared - along * along));
  // Margins for rounding here and in the float kernel, relative to the distances involved.
  const double radius = std::sqrt(radius_squared) * (1 + kMargin) + kMargin * std::sqrt(squared);
  const double outer = light.outer_cone_angle;
  if (along < -radius) return true;
  return std::cos(outer) * across - std::sin(outer) * along > radius;
}

// Whether the light can change a pixel of the tile at all (docs/model.md): its range
// reaches the tile's bounding box, its cone reaches it (spot) and it lies in front of at
// least one surface.
bool may_reach(const TileBounds& b, const Light& light) {
  if (light.type == LightType::directional) {
    return !behind_every_surface_directional(
        b, Vec3d{-light.direction[0], -light.direction[1], -light.direction[2]});
  }
  const Vec3d position{light.position[0], light.position[1], light.position[2]};
  if (light.range > 0 && distance_to_box(position, b.low, b.high) > light.range * (1 + kMargin)) {
    return false;  // w = 0 at every pixel
  }
  if (light.type == LightType::spot && outside_cone(b, light, position)) return false;
  return !behind_every_surface(b, position);  // else cos(theta_n) < 0 at every pixel
}

// Largest direct (diffuse + specular) contribution of a light to a pixel of the tile,
// per channel: I_m (kd + ks) w a, with the range falloff w and the attenuation a at the
// tile's nearest point (the cone factor is at most 1).
std::array<double, 3> largest_contribution(const TileBounds& b, const Light& light,
                                           const Vec3d& position) {
  double falloff = 1;
  if (light.type == LightType::directional) {
    return {light.intensity[0] * b.direct_high[0], light.intensity[1] * b.direct_high[1],
            light.intensity[2] * b.direct_high[2]};
  }
  const double nearest = distance_to_box(position, b.low, b.high);
  if (light.range > 0) {
    const double q = nearest / light.range;
    const double w = std::clamp(1 - q * q * q * q, 0.0, 1.0);
    falloff = w * w;
  }
  if (light.has_attenuation()) {
    const std::array<float, 3>& a = light.attenuation;
    falloff /= double(a[0]) + double(a[1]) * nearest + double(a[2]) * nearest * nearest;
  }
  return {light.intensity[0] * b.direct_high[0] * falloff,
          light.intensity[1] * b.direct_high[1] * falloff,
          light.intensity[2] * b.direct_high[2] * falloff};
}

// The lights of one tile: those that may reach it among its block's candidates, less,
// with a tolerance, the weakest ones whose summed largest contribution stays within
// tolerance x (ka A), a lower bound of every pixel of the tile.
std::vector<int32_t> tile_list(const TileBounds& b, const std::vector<int32_t>& candidates,
                               const std::vector<Light>& lights, double tolerance,
                               const std::array<double, 3>& ambient_total) {
  std::vector<int32_t> kept;
  if (b.pixels == 0) return kept;
  std::vector<std::array<double, 3>> contribution;
  for (int32_t m : candidates) {
    const Light& light = lights[std::size_t(m)];
    if (!may_reach(b, light)) continue;
    kept.push_back(m);
    if (tolerance > 0) {
      contribution.push_back(largest_contribution(
          b, light, Vec3d{light.position[0], light.position[1], light.position[2]}));
    }
  }
  if (tolerance <= 0 || kept.empty()) return kept;
  std::vector<double> shares(kept.size(), 0);
  for (std::size_t k = 0; k < kept.size(); ++k) {
    for (int c = 0; c < 3; ++c) {
      const double floor = b.ambient_low[c] * ambient_total[c];
      if (contribution[k][c] > 0) {
        shares[k] = std::max(shares[k], floor > 0 ? contribution[k][c] / floor
                                                  : std::numeric_limits<double>::infinity());
      }
    }
  }
  std::vector<std::size_t> order(kept.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t c) { return shares[a] < shares[c]; });
  std::array<double, 3> skipped{0, 0, 0};
  std::vector<bool> skip(kept.size(), false);
  for (std::size_t k : order) {
    bool fits = true;
    for (int c = 0; c < 3; ++c) {
      fits = fits &&
             skipped[c] + contribution[k][c] <= tolerance * b.ambient_low[c] * ambient_total[c];
    }
    if (!fits) break;
    for (int c = 0; c < 3; ++c) skipped[c] += contribution[k][c];
    skip[k] = true;
  }
  std::size_t out = 0;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    if (!skip[k]) kept[out++] = kept[k];
  }
  kept.resize(out);
  return kept;
}

}  // namespace

bool is_background_pixel(const GBuffer& g, std::size_t i) {
  const float values[] = {g.position_x[i], g.position_y[i], g.position_z[i],
                          g.normal_x[i],   g.normal_y[i],   g.normal_z[i]};
  for (float value : values) {
    if (!std::isfinite(value)) return true;
  }
  return (g.normal_x[i] == 0 && g.normal_y[i] == 0 && g.normal_z[i] == 0) ||
         (!g.material.empty() && g.material[i] < 0);
}

namespace {

// A bounding volume hierarchy over the lights whose reach is bounded (a range), so that a
// tile finds the lights that may reach it in time proportional to their number and the
// tree's depth, not to the number of lights: each node holds the box around its lights'
// spheres (position, range with the culling margin); leaves hold up to 8 lights. Built by
// median splits of the longest axis of the lights' positions.
class LightTree {
 public:
  LightTree(const std::vector<Light>& lights, const std::vector<int32_t>& members) {
    // The build reads the lights' spheres from one contiguous array, not the lights.
    items_.reserve(members.size());
    for (int32_t m : members) {
      const Light& light = lights[std::size_t(m)];
      items_.push_back({{light.position[0], light.position[1], light.position[2]},
                        double(light.range) * (1 + kMargin),
                        m});
    }
    // The halves of the top splits are built on threads of their own (disjoint ranges of
    // items_, each into its own nodes), as many as there are hardware threads.
    int parallel_depth = 0;
    for (unsigned threads = std::thread::hardware_concurrency(); threads > 1; threads /= 2) {
      ++parallel_depth;
    }
    if (!items_.empty()) build(0, int32_t(items_.size()), nodes_, parallel_depth);
    members_.reserve(items_.size());
    for (const Item& item : items_) members_.push_back(item.light);
    items_ = {};
  }

  // Calls visit(light index) for every light whose box overlaps the box [low, high].
  template <typename Visit>
  void visit(const Vec3d& low, const Vec3d& high, Visit visit) const {
    if (nodes_.empty()) return;
    int32_t stack[64];
    int depth = 0;
    stack[depth++] = 0;
    while (depth > 0) {
      const Node& node = nodes_[std::size_t(stack[--depth])];
      bool overlaps = true;
      for (int c = 0; c < 3; ++c) {
        overlaps = overlaps && node.low[c] <= high[c] && node.high[c] >= low[c];
      }
      if (!overlaps) continue;
      if (node.left < 0) {
        for (int32_t i = node.begin; i < node.end; ++i) visit(members_[std::size_t(i)]);
      } else {
        stack[depth++] = node.left;
        stack[depth++] = node.right;
      }
    }
  }

 private:
  struct Node {
    Vec3d low, high;
    int32_t begin = 0, end = 0;     // members_[begin, end)
    int32_t left = -1, right = -1;  // children; -1: a leaf
  };

  struct Item {
    float position[3];
    double reach;
    int32_t light;
  };

  // Appends the subtree of items_[begin, end) to `nodes`; returns its root's index.
  int32_t build(int32_t begin, int32_t end, std::vector<Node>& nodes, int parallel_depth) {
    const int32_t index = int32_t(nodes.size());
    nodes.emplace_back();
    Vec3d low, high, centre_low, centre_high;
    for (int c = 0; c < 3; ++c) {
      low[c] = centre_low[c] = std::numeric_limits<double>::infinity();
      high[c] = centre_high[c] = -std::numeric_limits<double>::infinity();
    }
    for (int32_t i = begin; i < end; ++i) {
      const Item& item = items_[std::size_t(i)];
      for (int c = 0; c < 3; ++c) {
        low[c] = std::min(low[c], double(item.position[c]) - item.reach);
        high[c] = std::max(high[c], double(item.position[c]) + item.reach);
        centre_low[c] = std::min(centre_low[c], double(item.position[c]));
        centre_high[c] = std::max(centre_high[c], double(item.position[c]));
      }
    }
    nodes[std::size_t(index)].low = low;
    nodes[std::size_t(index)].high = high;
    nodes[std::size_t(index)].begin = begin;
    nodes[std::size_t(index)].end = end;
    // Depth stays below 2 log2(lights): median splits halve every node.
    if (end - begin <= 8) return index;
    int axis = 0;
    for (int c = 1; c < 3; ++c) {
      if (centre_high[c] - centre_low[c] > centre_high[axis] - centre_low[axis]) axis = c;
    }
    const int32_t middle = begin + (end - begin) / 2;
    std::nth_element(items_.begin() + begin, items_.begin() + middle, items_.begin() + end,
                     [&](const Item& a, const Item& b) {
                       return a.position[axis] < b.position[axis] ||
                              (a.position[axis] == b.position[axis] && a.light < b.light);
                     });
    // Below a few thousand lights a thread costs more than it saves.
    if (parallel_depth > 0 && end - begin > 4096) {
      std::vector<Node> right_nodes;
      std::thread right_builder([&] { build(middle, end, right_nodes, parallel_depth - 1); });
      nodes[std::size_t(index)].left = build(begin, middle, nodes, parallel_depth - 1);
      right_builder.join();
      // The right subtree's indices were its own vector's: they move up by what precedes it.
      const int32_t offset = int32_t(nodes.size());
      for (Node& node : right_nodes) {
        if (node.left >= 0) {
          node.left += offset;
          node.right += offset;
        }
      }
      nodes[std::size_t(index)].right = offset;
      nodes.insert(nodes.end(), right_nodes.begin(), right_nodes.end());
      return index;
    }
    const int32_t left = build(begin, middle, nodes, 0);
    const int32_t right = build(middle, end, nodes, 0);
    nodes[std::size_t(index)].left = left;
    nodes[std::size_t(index)].right = right;
    return index;
  }

  std::vector<Node> nodes_;
  std::vector<int32_t> members_;  // light indices, leaf by leaf
  std::vector<Item> items_;       // during the build
};

// Lights whose reach is bounded by a range go into the tree; the others (no range, or
// directional) may reach any tile.
bool has_bounded_reach(const Light& light) {
  return light.type != LightType::directional && light.range > 0;
}

// What culling costs and saves, in nanoseconds of a shade's wall time on this project's
// 2-core AVX-512 development machine (only their ratios matter): the per-pixel bounds pass,
// one light tested against one tile, and the kernel's cost of a pixel-light pair that lies
// behind the surface (it stops after cos(theta_n)).
constexpr double kBoundsPerPixel = 3.2;
constexpr double kTestPerTileLight = 6;
constexpr double kUnlitPair = 0.2;
// A pixel-light pair the kernel shades in full (a light in range), measured on the 2-core
// AVX2 EPYC: 2.24 s for 659 M pairs of the million-light floor (docs/benchmarks.md).
constexpr double kLitPair = 3.4;
// One light's range tested against a group of a tile's rows (shorter tiles), measured
// the same way: 0.16-0.20 s for the 11.3 M tests of 16 x 2 tiles there.
constexpr double kReachTest = 15;
// Rows of the image the estimate reads: one in this many.
constexpr int kEstimateRowStep = 8;

// The tiles of 2^shift x 2^rows_shift pixels (square by default) that cover the image (at
// least one), no lists yet.
TileLights tile_grid(const GBuffer& gbuffer, int shift, int rows_shift = -1) {
  TileLights grid;
  grid.tile_shift = shift;
  grid.tile_rows_shift = rows_shift < 0 ? shift : rows_shift;
  const int side = 1 << shift, rows = 1 << grid.tile_rows_shift;
  grid.tiles_x = std::max(1, (gbuffer.width + side - 1) / side);
  grid.tiles_y = std::max(1, (gbuffer.height + rows - 1) / rows);
  return grid;
}

// Whether exact culling of unranged lights (behind every surface of a tile) saves more
// than it costs, judged from every kEstimateRowStep-th row of the image: the lights
// behind every surface of each block of 128 x 128 pixels of those rows, weighed against
// the cost of the whole pass. The estimate only decides; the culling itself stays exact.
bool back_face_culling_pays(const GBuffer& gbuffer, const std::vector<Light>& lights,
                            const std::vector<Material>& materials, int tile_shift) {
  const double pass_cost = double(gbuffer.pixel_count()) * kBoundsPerPixel +
                           double(tile_grid(gbuffer, tile_shift).tile_count()) *
                               double(lights.size()) * kTestPerTileLight;
  // Where culling every pair could not pay (small frames, few lights), the estimate, which
  // costs a fifth of a small frame's shade, is not worth making either.
  if (double(gbuffer.pixel_count()) * double(lights.size()) * kUnlitPair <= pass_cost) return false;
  const std::vector<TileBounds> blocks =
      tile_bounds(gbuffer, tile_grid(gbuffer, 7), materials, kEstimateRowStep);
  double culled_pairs = 0;
  for (const TileBounds& block : blocks) {
    for (const Light& light : lights) {
      if (block.pixels > 0 && !may_reach(block, light)) culled_pairs += block.pixels;
    }
  }
  culled_pairs *= kEstimateRowStep;
  return culled_pairs * kUnlitPair > pass_cost;
}

// The whole image as one tile holding every light: tile_shift 30 puts every pixel of the
// largest allowed image in tile 0.
TileLights one_tile(const GBuffer& gbuffer, std::size_t light_count, bool count_pairs) {
  TileLights tiles;
  tiles.tile_shift = tiles.tile_rows_shift = 30;
  tiles.tiles_x = tiles.tiles_y = 1;
  tiles.lights.resize(light_count);
  std::iota(tiles.lights.begin(), tiles.lights.end(), 0);
  tiles.offsets = {0, int32_t(light_count)};
  if (count_pairs) {
    std::uint64_t pixels = 0;
    for (std::size_t i = 0; i < gbuffer.pixel_count(); ++i) {
      pixels += is_background_pixel(gbuffer, i) ? 0 : 1;
    }
    tiles.pairs_total = tiles.pairs_evaluated = pixels * light_count;
  }
  return tiles;
}

// Shorter tiles (docs/skipping.md). A light whose range is short against a 16 x 16 tile
// reaches only some of its rows, yet the kernel shades the whole tile with it. Each
// square tile's list (every test of may_reach made) can be filtered by range against the
// bounds of its rows in groups of 2^r rows, halves first: a light that misses a half is
// not tested in its quarters (a part's bounds lie within its whole's). The lists stay in
// light order, so each pixel sums the same terms.

// A light's reach for those tests, 16 bytes a light (a million lights' fit in a cache
// better than their Light records): its position and range with the culling margin,
// infinite for lights without a bounded reach.
struct LightReach {
  float position[3];
  float reach;
};

std::vector<LightReach> light_reaches(const std::vector<Light>& lights) {
  std::vector<LightReach> reaches(lights.size());
  for (std::size_t m = 0; m < lights.size(); ++m) {
    const Light& light = lights[m];
    const bool bounded = light.type != LightType::directional && light.range > 0;
    reaches[m] = {{light.position[0], light.position[1], light.position[2]},
                  bounded ? float(double(light.range) * (1 + 2 * kMargin))
                          : std::numeric_limits<float>::infinity()};
  }
  return reaches;
}

bool within_reach(const TileBounds& b, const LightReach& light) {
  const Vec3d position{light.position[0], light.position[1], light.position[2]};
  return distance_to_box(position, b.low, b.high) <= double(light.reach);
}
class RowGroups {
 public:
  static constexpr int kRowsShift = 4;  // of the square tiles refined: 16 rows
  static constexpr int kRows = 1 << kRowsShift;

  // The bounds of tile (tx, ty)'s rows in every grouping.
  RowGroups(BoundsScan& scan, const GBuffer& gbuffer, int tx, int ty) {
    const int x_begin = tx * kRows, x_end = std::min(gbuffer.width, x_begin + kRows);
    const int y_begin = ty * kRows;
    for (int row = 0; row < kRows && y_begin + row < gbuffer.height; ++row) {
      group(0, row) = scan(x_begin, x_end, y_begin + row, y_begin + row + 1);
    }
    // Levels up to the halves: the whole tile is never tested (its list is the input).
    for (int r = 1; r < kRowsShift; ++r) {
      for (int i = 0; i < kRows >> r; ++i) {
        merge_into(group(r, i), group(r - 1, 2 * i));
        merge_into(group(r, i), group(r - 1, 2 * i + 1));
      }
    }
  }

  // Rows [i 2^r, (i + 1) 2^r) of the tile, r below kRowsShift.
  TileBounds& group(int r, int i) { return groups_[std::size_t(2 * kRows - (2 * kRows >> r) + i)]; }

  // Tests `light` against the groups of levels kRowsShift - 1 down to `lowest` (a group
  // only where its whole may be reached) and calls tested(r, i, reaches) for each.
  template <typename Tested>
  void descend(const LightReach& light, int lowest, Tested tested) {
    int stack[2 * kRowsShift + 2][2];
    int depth = 0;
    stack[depth][0] = kRowsShift;
    stack[depth++][1] = 0;
    while (depth > 0) {
      const int r = stack[--depth][0], i = stack[depth][1];
      for (int child = 2 * i + 1; child >= 2 * i; --child) {
        TileBounds& part = group(r - 1, child);
        if (part.pixels == 0) continue;
        const bool in_reach = within_reach(part, light);
        tested(r - 1, child, in_reach);
        if (in_reach && r - 1 > lowest) {
          stack[depth][0] = r - 1;
          stack[depth++][1] = child;
        }
      }
    }
  }

 private:
  std::array<TileBounds, 2 * kRows - 2> groups_{};  // 16 rows, 8 pairs, 4 quarters, 2 halves
};

// The rows shift of the tiles that costs least, judged on a sample of the square tiles
// (one in up to 64, at least 256 where there are as many): the kernel's pairs against
// the bounds pass and the tests that shorter tiles need.
int cheapest_rows_shift(const GBuffer& gbuffer, const std::vector<LightReach>& reaches,
                        const std::vector<Material>& materials, const TileLights& square,
                        const std::vector<TileBounds>& bounds,
                        const std::vector<std::vector<int32_t>>& lists) {
  constexpr int kLevels = RowGroups::kRowsShift + 1;
  std::array<double, kLevels> pairs{}, tested{}, entries{};  // per rows shift, over the sample
  double pixels = 0;
  BoundsScan scan(gbuffer, materials);
  const std::size_t stride = std::clamp<std::size_t>(bounds.size() / 256, 1, 64);
  for (std::size_t t = 0; t < bounds.size(); t += stride) {
    if (bounds[t].pixels == 0 || lists[t].empty()) continue;
    RowGroups groups(scan, gbuffer, int(t % std::size_t(square.tiles_x)),
                     int(t / std::size_t(square.tiles_x)));
    pixels += bounds[t].pixels;
    pairs[RowGroups::kRowsShift] += double(bounds[t].pixels) * double(lists[t].size());
    for (int32_t m : lists[t]) {
      groups.descend(reaches[std::size_t(m)], 0, [&](int r, int i, bool in_reach) {
        tested[std::size_t(r)] += 1;
        if (in_reach) {
          pairs[std::size_t(r)] += groups.group(r, i).pixels;
          entries[std::size_t(r)] += 1;
        }
      });
    }
  }
  // Tiles of 2^r rows need the tests of every level from kRowsShift - 1 down to r.
  std::array<double, kLevels> tests{};
  for (int r = RowGroups::kRowsShift - 1; r >= 0; --r) {
    tests[std::size_t(r)] = tests[std::size_t(r + 1)] + tested[std::size_t(r)];
  }
  int best = RowGroups::kRowsShift;
  double best_cost = pairs[std::size_t(best)] * kLitPair;
  for (int r = RowGroups::kRowsShift - 1; r >= 0; --r) {
    // The lists must stay within their limit (with room for the sample's error).
    if (entries[std::size_t(r)] * double(stride) > double(kMaxListEntries) / 2) break;
    const double cost = pairs[std::size_t(r)] * kLitPair + pixels * kBoundsPerPixel +
                        tests[std::size_t(r)] * kReachTest;
    if (cost < best_cost) {
      best = r;
      best_cost = cost;
    }
  }
  return best;
}

// The tiles of 2^rows_shift rows (below the square tiles' 16): each square tile's list
// filtered for each of its row groups. Returns the new grid; `lists` and `pixels` (the
// pixels with geometry of each tile) become its.
TileLights shorter_tiles(const GBuffer& gbuffer, const std::vector<LightReach>& reaches,
                         const std::vector<Material>& materials, const TileLights& square,
                         int rows_shift, std::vector<std::vector<int32_t>>& lists,
                         std::vector<std::uint32_t>& pixels) {
  TileLights shorter = tile_grid(gbuffer, square.tile_shift, rows_shift);
  std::vector<std::vector<int32_t>> shorter_lists(shorter.tile_count());
  std::vector<std::uint32_t> shorter_pixels(shorter.tile_count(), 0);
  const int groups_per_tile = RowGroups::kRows >> rows_shift;
  parallel_ranges(lists.size(), [&](std::size_t begin, std::size_t end) {
    BoundsScan scan(gbuffer, materials);
    for (std::size_t t = begin; t < end; ++t) {
      if (pixels[t] == 0) continue;
      const std::size_t tx = t % std::size_t(square.tiles_x), ty = t / std::size_t(square.tiles_x);
      RowGroups groups(scan, gbuffer, int(tx), int(ty));
      auto index = [&](int i) {
        return (ty * std::size_t(groups_per_tile) + std::size_t(i)) * std::size_t(shorter.tiles_x) +
               tx;
      };
      for (int i = 0; i < groups_per_tile; ++i) {
        if (groups.group(rows_shift, i).pixels > 0) {
          shorter_pixels[index(i)] = groups.group(rows_shift, i).pixels;
        }
      }
      for (int32_t m : lists[t]) {
        groups.descend(reaches[std::size_t(m)], rows_shift, [&](int r, int i, bool in_reach) {
          if (in_reach && r == rows_shift) shorter_lists[index(i)].push_back(m);
        });
      }
    }
  });
  lists = std::move(shorter_lists);
  pixels = std::move(shorter_pixels);
  return shorter;
}

}  // namespace

TileLights build_tile_lights(const GBuffer& gbuffer, const std::vector<Light>& lights,
                             const std::vector<Material>& materials, double tolerance,
                             Culling culling, bool count_pairs) {
  std::vector<int32_t> bounded, unbounded;
  for (std::size_t m = 0; m < lights.size(); ++m) {
    (has_bounded_reach(lights[m]) ? bounded : unbounded).push_back(int32_t(m));
  }
  // Every light without a bounded reach may be on every tile's list: tiles start larger
  // where that alone would pass the list limit.
  int tile_shift = TileLights{}.tile_shift;
  while (tile_shift < kLargestTileShift &&
         tile_grid(gbuffer, tile_shift).tile_count() * unbounded.size() > kMaxListEntries) {
    ++tile_shift;
  }
  if (culling == Culling::automatic) {
    // Ranges and cones leave most tiles to few lights: culling them always pays.
    const bool ranged = std::any_of(lights.begin(), lights.end(), [](const Light& light) {
      return light.range > 0 || light.type == LightType::spot;
    });
    const bool pays =
        ranged || tolerance > 0 || back_face_culling_pays(gbuffer, lights, materials, tile_shift);
    culling = pays ? Culling::always : Culling::never;
  }
  if (culling == Culling::never) return one_tile(gbuffer, lights.size(), count_pairs);

  std::array<double, 3> ambient_total{0, 0, 0};
  for (const Light& light : lights) {
    for (int c = 0; c < 3; ++c) ambient_total[c] += light.intensity[c];
  }
  const LightTree tree(lights, bounded);

  // The lights without a bounded reach are first tested against blocks of 8 x 8 tiles,
  // then each tile tests only the candidates of its block; ranged lights come from the
  // tree, per tile. The grid grows until the lists' size, bounded by the candidates
  // counted per tile, fits kMaxListEntries.
  constexpr int kBlock = 8;
  TileLights tiles;
  std::vector<TileBounds> bounds;
  std::vector<std::vector<int32_t>> candidates;
  int blocks_x = 0;
  for (;; ++tile_shift) {
    tiles = tile_grid(gbuffer, tile_shift);
    bounds = tile_bounds(gbuffer, tiles, materials);
    blocks_x = (tiles.tiles_x + kBlock - 1) / kBlock;
    const int blocks_y = (tiles.tiles_y + kBlock - 1) / kBlock;
    candidates.assign(std::size_t(blocks_x) * std::size_t(blocks_y), {});
    parallel_ranges(candidates.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t b = begin; b < end; ++b) {
        const int block_x = int(b % std::size_t(blocks_x)),
                  block_y = int(b / std::size_t(blocks_x));
        TileBounds block;
        for (int ty = block_y * kBlock; ty < std::min(tiles.tiles_y, (block_y + 1) * kBlock);
             ++ty) {
          for (int tx = block_x * kBlock; tx < std::min(tiles.tiles_x, (block_x + 1) * kBlock);
               ++tx) {
            merge_into(block,
                       bounds[std::size_t(ty) * std::size_t(tiles.tiles_x) + std::size_t(tx)]);
          }
        }
        for (int32_t m : unbounded) {
          if (block.pixels > 0 && may_reach(block, lights[std::size_t(m)]))
            candidates[b].push_back(m);
        }
      }
    });
    std::vector<std::uint64_t> counted(bounds.size(), 0);
    parallel_ranges(bounds.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t t = begin; t < end; ++t) {
        if (bounds[t].pixels == 0) continue;
        const std::size_t tx = t % std::size_t(tiles.tiles_x), ty = t / std::size_t(tiles.tiles_x);
        counted[t] = candidates[(ty / kBlock) * std::size_t(blocks_x) + tx / kBlock].size();
        tree.visit(bounds[t].low, bounds[t].high, [&](int32_t) { ++counted[t]; });
      }
    });
    const std::uint64_t entries = std::accumulate(counted.begin(), counted.end(), std::uint64_t{0});
    if (entries <= kMaxListEntries) break;
    if (tile_shift >= kLargestTileShift) {
      throw Error("light culling: the lights' lists would hold " + std::to_string(entries) +
                  " tile-light entries (" + std::to_string(entries * 4 >> 20) +
                  " MiB) even with tiles of " + std::to_string(1 << tile_shift) +
                  " pixels, more than the limit of " + std::to_string(kMaxListEntries) +
                  "; use fewer lights or shorter ranges");
    }
  }

  // Each tile's list, tiles shared out between threads, then concatenated in order.
  std::vector<std::vector<int32_t>> lists(bounds.size());
  parallel_ranges(bounds.size(), [&](std::size_t begin, std::size_t end) {
    std::vector<int32_t> tile_candidates;
    for (std::size_t t = begin; t < end; ++t) {
      if (bounds[t].pixels == 0) continue;
      const std::size_t tx = t % std::size_t(tiles.tiles_x), ty = t / std::size_t(tiles.tiles_x);
      tile_candidates = candidates[(ty / kBlock) * std::size_t(blocks_x) + tx / kBlock];
      tree.visit(bounds[t].low, bounds[t].high, [&](int32_t m) { tile_candidates.push_back(m); });
      // In light order, as without the tree: the kernel sums a tile's lights in list order.
      std::sort(tile_candidates.begin(), tile_candidates.end());
      lists[t] = tile_list(bounds[t], tile_candidates, lights, tolerance, ambient_total);
    }
  });
  std::vector<std::uint32_t> pixels(bounds.size());
  std::uint64_t pixels_total = 0, pairs = 0;
  for (std::size_t t = 0; t < bounds.size(); ++t) {
    pixels[t] = bounds[t].pixels;
    pixels_total += bounds[t].pixels;
    pairs += std::uint64_t(bounds[t].pixels) * lists[t].size();
  }
  // Shorter tiles where the lights' ranges are short against the square ones and that
  // pays; not judged where the pairs cost the kernel less than a few bounds passes.
  if (!bounded.empty() && tiles.tile_shift == RowGroups::kRowsShift &&
      double(pairs) * kLitPair > 20 * double(pixels_total) * kBoundsPerPixel) {
    const std::vector<LightReach> reaches = light_reaches(lights);
    const int rows_shift = cheapest_rows_shift(gbuffer, reaches, materials, tiles, bounds, lists);
    if (rows_shift < tiles.tile_rows_shift) {
      tiles = shorter_tiles(gbuffer, reaches, materials, tiles, rows_shift, lists, pixels);
    }
  }
  tiles.offsets.reserve(lists.size() + 1);
  tiles.offsets.push_back(0);
  for (std::size_t t = 0; t < lists.size(); ++t) {
    tiles.lights.insert(tiles.lights.end(), lists[t].begin(), lists[t].end());
    if (tiles.lights.size() > std::size_t(std::numeric_limits<int32_t>::max())) {
      throw Error("light culling: too many tile-light pairs");
    }
    tiles.offsets.push_back(int32_t(tiles.lights.size()));
    tiles.pairs_total += std::uint64_t(pixels[t]) * lights.size();
    tiles.pairs_evaluated += std::uint64_t(pixels[t]) * lists[t].size();
  }
  return tiles;
}

}  // namespace phongcl
