// Peer check of uvbot's octree: the same scans inserted by OctoMap itself, written as .bt.
//
//   apt-get install liboctomap-dev
//   g++ -O2 -o /tmp/octomap_insert tools/peers/octomap_insert.cpp -loctomap -loctomath
//   /tmp/octomap_insert SCANS.bin RES MAXRANGE OUT.bt [discrete]    (MAXRANGE < 0: none)
//
// SCANS.bin (little-endian): u32 scans, then per scan f32 origin[3], u32 n, f32 xyz[n][3]
// (what `UVBOT_PEER_SCANS=SCANS.bin cargo test -p uvbot-map --test octree -- --ignored` writes).
#include <octomap/octomap.h>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 5 && argc != 6) { std::fprintf(stderr, "usage: %s SCANS.bin RES MAXRANGE OUT.bt [discrete]\n", argv[0]); return 2; }
  bool discrete = argc == 6;
  std::ifstream in(argv[1], std::ios::binary);
  double res = std::atof(argv[2]), maxrange = std::atof(argv[3]);
  octomap::OcTree tree(res);
  uint32_t scans = 0;
  in.read((char*)&scans, 4);
  for (uint32_t s = 0; s < scans; ++s) {
    float o[3]; uint32_t n = 0;
    in.read((char*)o, 12); in.read((char*)&n, 4);
    std::vector<float> xyz(3 * (size_t)n);
    in.read((char*)xyz.data(), 12 * (std::streamsize)n);
    octomap::Pointcloud cloud;
    for (uint32_t i = 0; i < n; ++i) cloud.push_back(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    tree.insertPointCloud(cloud, octomap::point3d(o[0], o[1], o[2]), maxrange, false, discrete);
  }
  if (!in) { std::fprintf(stderr, "%s: truncated\n", argv[1]); return 1; }
  std::printf("nodes %zu leaves %zu\n", tree.size(), tree.getNumLeafNodes());
  return tree.writeBinary(argv[4]) ? 0 : 1;
}
