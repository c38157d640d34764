// PCL side of the cylinder comparison (bench_peers/run.sh): SACSegmentationFromNormals with
// SACMODEL_CYLINDER on the points and normals bench_cylinder wrote, with the tolerances of
// bimscan's default `cylinders` component. Prints one JSON line.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/sac_segmentation.h>

int main(int argc, char **argv) {
  if (argc < 2) { std::fprintf(stderr, "usage: pcl_cylinder cyl_N.pcd [max_iterations]\n"); return 2; }
  int iters = argc > 2 ? std::atoi(argv[2]) : 10000;
  pcl::PointCloud<pcl::PointXYZ>::Ptr pts(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal>::Ptr nrm(new pcl::PointCloud<pcl::Normal>);
  if (pcl::io::loadPCDFile(argv[1], *pts) < 0 || pcl::io::loadPCDFile(argv[1], *nrm) < 0) return 1;
  pcl::SACSegmentationFromNormals<pcl::PointXYZ, pcl::Normal> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_CYLINDER);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setNormalDistanceWeight(0.1);
  seg.setMaxIterations(iters);
  seg.setDistanceThreshold(0.006);
  seg.setRadiusLimits(0.008, 0.35);
  seg.setInputCloud(pts);
  seg.setInputNormals(nrm);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients c;
  auto t = std::chrono::steady_clock::now();
  seg.segment(inliers, c);
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  double r = c.values.size() == 7 ? c.values[6] : NAN;
  double ax = c.values.size() == 7 ? std::fabs(c.values[3]) / std::sqrt(c.values[3] * c.values[3] + c.values[4] * c.values[4] + c.values[5] * c.values[5]) : NAN;
  std::printf("{\"tool\": \"pcl\", \"n\": %zu, \"stage\": \"cylinder\", \"seconds\": %.4f, \"radius_mm\": %.2f, \"radius_err_mm\": %.2f, \"axis_err_deg\": %.2f, \"inliers\": %zu, \"max_iterations\": %d}\n",
              pts->size(), s, r * 1e3, (r - 0.05715) * 1e3, std::acos(std::fmin(1.0, ax)) * 180.0 / M_PI, inliers.indices.size(), iters);
  return 0;
}
