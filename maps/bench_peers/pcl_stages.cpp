// PCL side of the cloud-stage comparison: the same stages, parameters and input file as
// maps/benches/cloud_stages.rs. Prints one JSON line per stage.
#include <chrono>
#include <cstdio>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/region_growing.h>
#include <fstream>
#include <string>
#include <sys/resource.h>

static double peak_rss_mb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}
static double cpu_s() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}
static void reset_peak() { std::ofstream("/proc/self/clear_refs") << "5"; }

template <class F> static void stage(size_t n, const char *name, F f) {
  reset_peak();
  auto t = std::chrono::steady_clock::now();
  double c = cpu_s();
  std::string out = f();
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  std::printf("{\"tool\": \"pcl\", \"n\": %zu, \"stage\": \"%s\", \"seconds\": %.3f, \"cpu_s\": %.3f, \"peak_rss_mb\": %.0f, \"out\": \"%s\"}\n",
              n, name, s, cpu_s() - c, peak_rss_mb(), out.c_str());
  std::fflush(stdout);
}

int main(int argc, char **argv) {
  if (argc < 2) { std::fprintf(stderr, "usage: pcl_stages scene.pcd [threads] [dump_dir]\n"); return 2; }
  int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  std::string dump = argc > 3 ? argv[3] : "";
  auto write = [&](const char *name, const void *data, size_t bytes) {
    if (dump.empty()) return;
    std::ofstream(dump + "/pcl_" + name, std::ios::binary).write((const char *)data, bytes);
  };
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  if (pcl::io::loadPCDFile(argv[1], *cloud) < 0) return 1;
  size_t n = cloud->size();
  stage(n, "voxel_2cm", [&] {
    pcl::PointCloud<pcl::PointXYZ> out;
    pcl::VoxelGrid<pcl::PointXYZ> vg;
    vg.setInputCloud(cloud);
    vg.setLeafSize(0.02f, 0.02f, 0.02f);
    vg.filter(out);
    return std::to_string(out.size()) + " points";
  });
  stage(n, "sor_k16", [&] {
    pcl::PointCloud<pcl::PointXYZ> out;
    pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
    sor.setInputCloud(cloud);
    sor.setMeanK(16);
    sor.setStddevMulThresh(1.0);
    pcl::Indices kept;
    sor.filter(kept);
    write("sor_kept.u32", kept.data(), kept.size() * 4);
    return std::to_string(n - kept.size()) + " removed";
  });
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  stage(n, "normals_k16", [&] {
    pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne(threads);
    ne.setInputCloud(cloud);
    ne.setSearchMethod(tree);
    ne.setKSearch(16);
    ne.compute(*normals);
    return std::to_string(normals->size()) + " normals";
  });
  stage(n, "region_growing_k16", [&] {
    pcl::RegionGrowing<pcl::PointXYZ, pcl::Normal> rg;
    rg.setMinClusterSize(50);
    rg.setMaxClusterSize(1000000000);
    rg.setSearchMethod(tree);
    rg.setNumberOfNeighbours(16);
    rg.setInputCloud(cloud);
    rg.setInputNormals(normals);
    rg.setSmoothnessThreshold(3.0 / 180.0 * M_PI);
    rg.setCurvatureThreshold(1.0);
    std::vector<pcl::PointIndices> clusters;
    rg.extract(clusters);
    std::vector<int> labels(n, -1);
    for (size_t c = 0; c < clusters.size(); ++c)
      for (auto i : clusters[c].indices) labels[i] = (int)c;
    write("rg_labels.i32", labels.data(), n * 4);
    return std::to_string(clusters.size()) + " segments";
  });
  if (!dump.empty()) {
    // Normals and curvature per point, and the 16 nearest of every 100th point (not timed).
    std::vector<float> nc(n * 4);
    for (size_t i = 0; i < n; ++i) {
      const auto &m = (*normals)[i];
      nc[4 * i] = m.normal_x; nc[4 * i + 1] = m.normal_y; nc[4 * i + 2] = m.normal_z; nc[4 * i + 3] = m.curvature;
    }
    write("normals.f32", nc.data(), nc.size() * 4);
    tree->setInputCloud(cloud);
    std::vector<int> knn;
    pcl::Indices idx; std::vector<float> d;
    for (size_t i = 0; i < n; i += 100) {
      tree->nearestKSearch((int)i, 16, idx, d);
      knn.insert(knn.end(), idx.begin(), idx.end());
    }
    write("knn16_every100.i32", knn.data(), knn.size() * 4);
  }
  return 0;
}
