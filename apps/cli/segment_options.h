#pragma once
// The segmentation options `segment` and `plan` share.

#include "coverpath/segment/ccvt.h"

#include <CLI/CLI.hpp>

#include <string>

namespace coverpath::cli {

struct SegmentInput {
  CcvtOptions options;
  std::string metric = "l1n";
  std::string init = "kmeans++";

  void add_to(CLI::App& command) {
    auto* clusters = command.add_option("--clusters", options.num_clusters,
                                        "Number of clusters m (default: area / (pi r_c^2) from the nozzle radius)");
    command.add_option("--nozzle-radius", options.nozzle_radius_m, "Nozzle radius r_c in metres (default 5*sqrt(2) mm)")
        ->excludes(clusters);
    command.add_option("--metric", metric, "Energy: l1n (the paper's), l2n, l1 or l2")
        ->check(CLI::IsMember({"l1n", "l2n", "l1", "l2"}));
    command.add_option("--alpha1", options.alpha1_m, "alpha1 in metres (default: bounding-box diagonal / 6)");
    command.add_option("--alpha2", options.alpha2, "alpha2 in [0,1]: distance vs normal weight (default 0.93)");
    command.add_option("--alpha3", options.alpha3, "alpha3 in (-1,1): normal threshold (default 1/1.9)");
    command.add_option("--alpha4", options.alpha4, "alpha4 > 1: normal penalty past alpha3 (default 7)");
    command.add_option("--init", init, "Initial generators: kmeans++ (default) or random (the paper's)")
        ->check(CLI::IsMember({"kmeans++", "random"}));
    command.add_option("--max-iterations", options.max_iterations, "Lloyd iterations at most (default 100)");
    command.add_option("--tolerance", options.tolerance, "Stop when |dE|/E is below this (default 1e-4)");
    command.add_option("--seed", options.seed, "Random seed (default 1)");
  }
  CcvtOptions resolved() const {
    CcvtOptions o = options;
    o.metric = parse_metric(metric);
    o.init = init == "random" ? CcvtInit::kRandom : CcvtInit::kKMeansPlusPlus;
    return o;
  }
};

}  // namespace coverpath::cli
