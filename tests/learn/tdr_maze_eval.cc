// The evaluator of a trained TDR against the maze it never saw (this program, not the
// learner, knows the map): Spearman rank correlation of ||phi(s) - phi(g)|| with the BFS cell
// distance on random dataset state pairs, and the wall check: states in plane-adjacent cells
// separated by a wall (BFS distance > 1) against states in adjacent connected cells.
// usage: learn_tdr_maze_eval --tdr RUN/tdr.xdfn --data DATA.xdds --maze giant|large|medium
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "float_net.h"
#include "learn_data.h"
#include "xd/sim/dataset_io.h"
#include "xd/sim/maze_layout.h"

using namespace xd;

int main(int argc, char** argv) {
  std::string tdr, data_path, maze_name;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--tdr")) tdr = argv[i + 1];
    if (!std::strcmp(argv[i], "--data")) data_path = argv[i + 1];
    if (!std::strcmp(argv[i], "--maze")) maze_name = argv[i + 1];
  }
  sim::MazeKind kind;
  if (tdr.empty() || data_path.empty() || !sim::parse_maze_kind(maze_name.c_str(), &kind)) {
    std::fprintf(stderr, "usage: learn_tdr_maze_eval --tdr FILE --data FILE --maze giant|large|medium\n");
    return 2;
  }
  learn::FloatNet phi;
  std::string err = learn::load_float_net(tdr, &phi);
  sim::Dataset data;
  if (err.empty() && !sim::load_dataset_file(data_path, &data, &err)) err = err.empty() ? "dataset" : err;
  if (!err.empty()) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  const sim::MazeLayout& maze = sim::MazeLayout::get(kind);
  const learn::Limits lim = learn::compute_limits(data);
  auto distance = [&](const float* a, const float* b) {
    float in[4], z[512];
    learn::normalize_row(lim, a, in);
    learn::normalize_row(lim, b, in + 2);
    phi.forward(in, 2, z);
    double d2 = 0;
    for (uint32_t k = 0; k < phi.output_dim(); ++k) d2 += std::pow(z[k] - z[phi.output_dim() + k], 2);
    return std::sqrt(d2);
  };
  Pcg32 rng(4, 4);
  std::vector<double> tdr_d, bfs_d, near_tdr, near_bfs;
  double wall_sum = 0, open_sum = 0;
  int wall_n = 0, open_n = 0;
  for (int n = 0; n < 2000000 && (tdr_d.size() < 4000 || wall_n < 300 || open_n < 300); ++n) {
    const float* a = data.observation(rng.bounded(static_cast<uint32_t>(data.rows())));
    const float* b = data.observation(rng.bounded(static_cast<uint32_t>(data.rows())));
    const sim::Cell ca = sim::MazeLayout::cell_of({a[0], a[1]}), cb = sim::MazeLayout::cell_of({b[0], b[1]});
    if (maze.is_wall(ca) || maze.is_wall(cb)) continue;
    const int bfs = maze.bfs_distance(ca, cb);
    if (bfs < 0) continue;
    const double d = distance(a, b);
    if (tdr_d.size() < 4000) {
      tdr_d.push_back(d);
      bfs_d.push_back(bfs);
    }
    if (bfs <= 6) {
      near_tdr.push_back(d);
      near_bfs.push_back(bfs);
    }
    // Two cells apart in a straight line: through a wall cell (BFS > 2) or through a free one.
    const int di = cb.i - ca.i, dj = cb.j - ca.j;
    if ((std::abs(di) == 2 && dj == 0) || (std::abs(dj) == 2 && di == 0)) {
      const sim::Cell mid{ca.i + di / 2, ca.j + dj / 2};
      if (maze.is_wall(mid) && bfs > 2) wall_sum += d, ++wall_n;
      else if (!maze.is_wall(mid)) open_sum += d, ++open_n;
    }
  }
  std::printf("{\"maze\":\"%s\",\"pairs\":%zu,\"spearman_tdr_vs_bfs_cells\":%.4f,"
              "\"spearman_bfs_le_6\":%.4f,\"two_cells_through_wall_mean_tdr\":%.2f,\"two_cells_open_mean_tdr\":%.2f,\"wall_pairs\":%d,\"open_pairs\":%d}\n",
              maze_name.c_str(), tdr_d.size(), learn::spearman(tdr_d, bfs_d), learn::spearman(near_tdr, near_bfs), wall_n ? wall_sum / wall_n : 0.0,
              open_n ? open_sum / open_n : 0.0, wall_n, open_n);
  return 0;
}
