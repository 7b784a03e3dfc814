// blender_exr IN OUT: rewrites a G-buffer EXR that phongcl wrote (P.X, N.X, material,
// DiffCol.R, ...) as Blender writes its multilayer passes: "ViewLayer.Position.X",
// "ViewLayer.Normal.X", "ViewLayer.IndexMA.X", "ViewLayer.DiffCol.R", in Blender's
// alphabetical order, pixel-interleaved. For the Python tests of load_gbuffer.

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: blender_exr IN OUT\n");
    return 2;
  }
  OIIO::ImageBuf in(argv[1]);
  if (!in.read(0, 0, true, OIIO::TypeDesc::FLOAT)) {
    std::fprintf(stderr, "%s: %s\n", argv[1], in.geterror().c_str());
    return 1;
  }
  std::vector<std::pair<std::string, int>> renamed;
  const std::vector<std::string>& names = in.spec().channelnames;
  for (int c = 0; c < int(names.size()); ++c) {
    std::string name = names[std::size_t(c)];
    if (name.rfind("P.", 0) == 0) name = "Position." + name.substr(2);
    if (name.rfind("N.", 0) == 0) name = "Normal." + name.substr(2);
    if (name == "material") name = "IndexMA.X";
    renamed.emplace_back("ViewLayer." + name, c);
  }
  std::sort(renamed.begin(), renamed.end());
  std::vector<int> order;
  std::vector<std::string> new_names;
  for (const auto& [name, channel] : renamed) {
    new_names.push_back(name);
    order.push_back(channel);
  }
  const OIIO::ImageBuf out =
      OIIO::ImageBufAlgo::channels(in, int(order.size()), order, {}, new_names);
  if (out.has_error() || !out.write(argv[2], OIIO::TypeDesc::FLOAT, "openexr")) {
    std::fprintf(stderr, "%s: %s\n", argv[2], out.geterror().c_str());
    return 1;
  }
  return 0;
}
