#pragma once
//! \file table1.h
//! The paper's Table I: coverage, overlap, RSD and F_unreach of the four CCVT
//! energies (l1, l2, l1n, l2n) and the random-viewpoint baseline with as many
//! viewpoints as ours (bl) and three times as many (bl3), per mesh, with the
//! paper's parameters (α2 = 0.93, α3 = 1/1.9, α4 = 7, r_c = 5·√2 mm, m = A/σe).
//! Also the data of its Fig. 3 (cluster-area SD) and Fig. 4 (energy per iteration).

#include "coverpath/core/nozzle.h"
#include "coverpath/io/json.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/metrics/coverage.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace coverpath {

struct Table1Row {
  std::string mesh;    //!< file name
  std::string method;  //!< l1, l2, l1n, l2n, bl, bl3
  CoverageMetrics coverage;
  //! The baseline's are of its nearest-viewpoint clusters (baseline.h).
  std::optional<double> rsd_pct, f_unreach_pct, area_sd_m2;
  std::vector<double> energy_history;                        //!< CCVT methods: E after each assignment (Fig. 4)
  double seconds = 0.0;
};

struct Table1Options {
  double nozzle_radius_m = Nozzle::kDefaultRadius;
  std::uint64_t seed = 1;
};

//! All six methods on one mesh (the baselines get l1n's viewpoint count).
std::vector<Table1Row> table1_rows(const LoadedMesh& mesh, const Table1Options& options = {});

//! Beyond Table I: a part planned to the coverage target (docs/metrics.md),
//! as `coverpath bench table1 --coverage-target` adds it.
struct CoverageTargetRow {
  std::string mesh;
  std::string method;                  //!< shape or fill-in
  double target_pct = 0.0;
  std::int64_t segmented = 0, fill_in = 0;  //!< viewpoints: from the CCVT, and added
  double covering_bound = 0.0;         //!< 2π/(3√3)·A/σe
  double coverage_pct = 0.0, overlap_pct = 0.0;   //!< geodesic, of every aim point
  double planned_pct = 0.0, planned_overlap_pct = 0.0, planned_or_unblowable_pct = 0.0, unblowable_pct = 0.0;
  std::optional<double> delivered_pct;  //!< with the robot stage
  double f_unreach_pct = 0.0;          //!< of the CCVT's clusters
  double seconds = 0.0;
};
std::string coverage_target_markdown(const std::vector<CoverageTargetRow>& rows);
Json coverage_target_json(const std::vector<CoverageTargetRow>& rows);

//! table1.md: the paper's layout, one block of columns per criterion.
std::string table1_markdown(const std::vector<Table1Row>& rows);
//! table1.json: every row with every figure, plus the options.
Json table1_json(const std::vector<Table1Row>& rows, const Table1Options& options);

}  // namespace coverpath
