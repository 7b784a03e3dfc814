// Tiled light culling (docs/skipping.md). The image is cut
// into square tiles; each tile gets the list of lights that can change one of its
// pixels. Exact culling drops a light from a tile when its range cannot reach the
// tile's bounding box or when it lies behind every surface of the tile; with a
// tolerance E > 0 it also drops the lights whose largest possible direct contribution,
// summed, stays below E times a lower bound of every pixel of the tile.
#pragma once

#include <array>
#include <cstdint>
#include <phongcl/types.hpp>
#include <vector>

namespace phongcl {

struct TileLights {
  int tile_shift = 4;       // tiles of 2^tile_shift columns ...
  int tile_rows_shift = 4;  // ... by 2^tile_rows_shift rows
  int tiles_x = 0, tiles_y = 0;
  std::vector<int32_t> offsets;       // tiles_x * tiles_y + 1: tile t owns lights[offsets[t] ..]
  std::vector<int32_t> lights;        // indices into the lights given to build_tile_lights
  std::uint64_t pairs_total = 0;      // pixels with geometry x lights
  std::uint64_t pairs_evaluated = 0;  // pixels with geometry x lights of their tile

  int32_t tile_of(int x, int y) const { return (y >> tile_rows_shift) * tiles_x + (x >> tile_shift); }
  std::uint64_t tile_count() const { return std::uint64_t(tiles_x) * std::uint64_t(tiles_y); }
  int32_t count(int32_t tile) const { return offsets[tile + 1] - offsets[tile]; }
};

// `lights` are the lights the kernel shades (none of zero intensity), `tolerance` the
// relative error allowed for skipped work (0: exact culling only). Without culling (chosen,
// or judged not to pay) the whole image is one tile with every light; the pair counts are
// then filled in only if `count_pairs`.
TileLights build_tile_lights(const GBuffer& gbuffer, const std::vector<Light>& lights,
                             const std::vector<Material>& materials, double tolerance,
                             Culling culling = Culling::always, bool count_pairs = true);

// The same background rule as the kernel: any non-finite position or normal component,
// a zero normal or a negative material index.
bool is_background_pixel(const GBuffer& gbuffer, std::size_t index);

}  // namespace phongcl
