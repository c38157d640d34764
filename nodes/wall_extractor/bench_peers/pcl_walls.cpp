// PCL side of the wall benchmark: the plane-extraction stages of bench_walls on the same
// cloud and with the same parameters (optional 3 cm voxel level of detail, normals k=16,
// region growing k=16, 4 deg, curvature 0.02, min 150 points). Prints one JSON line per
// stage with wall time, process CPU time (user + system of all threads, getrusage) and peak
// resident memory.
// usage: pcl_walls room.pcd [threads] [leaf_m (0 = full cloud)]
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <sys/resource.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/region_growing.h>

static double peak_rss_mb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}
static void reset_peak() { std::ofstream("/proc/self/clear_refs") << "5"; }
static double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_utime.tv_usec * 1e-6 + u.ru_stime.tv_sec + u.ru_stime.tv_usec * 1e-6;
}

static size_t n_in = 0;
static std::string variant;
template <class F> static void stage(const char *name, F f) {
  reset_peak();
  auto t = std::chrono::steady_clock::now();
  double c = cpu_s();
  std::string out = f();
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  c = cpu_s() - c;
  std::printf("{\"tool\": \"pcl\", \"variant\": \"%s\", \"n\": %zu, \"stage\": \"%s\", \"seconds\": %.3f, \"cpu_seconds\": %.3f, \"peak_rss_mb\": %.0f, \"out\": \"%s\"}\n",
              variant.c_str(), n_in, name, s, c, peak_rss_mb(), out.c_str());
  std::fflush(stdout);
}

int main(int argc, char **argv) {
  if (argc < 2) { std::fprintf(stderr, "usage: pcl_walls room.pcd [threads] [leaf_m]\n"); return 2; }
  int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  float leaf = argc > 3 ? std::atof(argv[3]) : 0.03f;
  variant = leaf > 0 ? "voxel_" + std::to_string(int(leaf * 1000 + 0.5)) + "mm" : "full_cloud";
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  stage("read_pcd", [&] {
    if (pcl::io::loadPCDFile(argv[1], *cloud) < 0) std::exit(1);
    n_in = cloud->size();
    return std::to_string(cloud->size()) + " points";
  });
  if (leaf > 0) {
    stage("voxel_lod", [&] {
      pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
      pcl::VoxelGrid<pcl::PointXYZ> vg;
      vg.setInputCloud(cloud);
      vg.setLeafSize(leaf, leaf, leaf);
      vg.filter(*out);
      cloud = out;
      return std::to_string(out->size()) + " LoD points";
    });
  }
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  stage("knn_normals", [&] {
    pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne(threads);
    ne.setInputCloud(cloud);
    ne.setSearchMethod(tree);
    ne.setKSearch(16);
    ne.compute(*normals);
    return std::string("k=16");
  });
  stage("region_growing", [&] {
    pcl::RegionGrowing<pcl::PointXYZ, pcl::Normal> rg;
    rg.setMinClusterSize(150);
    rg.setMaxClusterSize(1 << 30);
    rg.setSearchMethod(tree);
    rg.setNumberOfNeighbours(16);
    rg.setInputCloud(cloud);
    rg.setInputNormals(normals);
    rg.setSmoothnessThreshold(4.0 / 180.0 * M_PI);
    rg.setCurvatureThreshold(0.02);
    std::vector<pcl::PointIndices> clusters;
    rg.extract(clusters);
    size_t big = 0;
    for (auto &c : clusters) big += c.indices.size() >= 2000;
    return std::to_string(clusters.size()) + " regions, " + std::to_string(big) + " >= 2000 points";
  });
  return 0;
}
