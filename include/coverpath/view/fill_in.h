#pragma once
//! \file fill_in.h
//! Fill-in viewpoints: the shots that blow what the clusters' own viewpoints
//! leave unblown. Candidate aim points are placed on the faces still not
//! blown; each candidate, with a jet along its face's normal or along the
//! mean normal of the unblown faces around it (corrected by the candidate set
//! where the straight ray is blocked), blows the faces within geodesic r_c
//! whose normals lie within θ0 of the reversed jet and whose line to the tip
//! is clear (the three conditions of metrics/delivered_coverage.h). A lazy
//! greedy set cover by unblown area picks shots until the target is met;
//! then the shots that others have made redundant are dropped.
//! Rounds place denser candidates on what is left.

#include "coverpath/core/nozzle.h"
#include "coverpath/core/surface_point.h"
#include "coverpath/geodesic/exact_geodesic.h"
#include "coverpath/metrics/delivered_coverage.h"
#include "coverpath/segment/ccvt.h"
#include "coverpath/view/candidate_rays.h"
#include "coverpath/view/ray_caster.h"
#include "coverpath/view/viewpoints.h"

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace coverpath {

struct FillInOptions {
  //! Stop when the blown area plus the unblowable area reaches this share of
  //! the part's area (%).
  double target_pct = 99.5;
  double radius_m = Nozzle::kDefaultRadius;  //!< r_c
  double max_angle_rad = Nozzle::kDefaultMaxAngle;     //!< θ0
  double standoff_m = Nozzle::kDefaultStandoff;                      //!< r_s
  double offset_m = 1e-7;  //!< segments start this far off a face, along its normal
  //! First round's spacing of candidate aim points, as a share of r_c (or of
  //! an eighth of the bounding-box diagonal, when that is smaller); each
  //! further round halves it (0: every unblown face is an aim).
  double spacing_rel = 0.5;
  std::int32_t rounds = 3;
  //! Aim points may lie on any face within this share of r_c of an unblown
  //! face, not only on unblown ones: between two gaps, one shot blows both.
  //! 0: on unblown faces only. On the Bunny 0.3 saves 2 of 58 shots and
  //! doubles the candidates, 1.0 saves 4 and takes 9 times as long; greedy
  //! set cover is not monotone in its candidates, and on a checkerboard of
  //! gaps 0.5 takes 42 shots where 0 takes 38.
  double aim_reach_rel = 0.0;
  //! At most this many aim points a round: the spacing grows until they fit.
  std::int64_t max_aims_per_round = 5000;
  //! Passes of move_aims_into_gaps before the fill-in, in the pipeline (0:
  //! the clusters' aims stay where the segmentation put them).
  std::int32_t move_passes = 4;
  //! ... and only when the clusters' shots already blow this share of the
  //! area (%, unblowable counted as done). Below it the open area is whole
  //! walls and features, not slivers between footprints, and moving aims
  //! costs more than it saves: on the extruder body (72 % before) 9 s for 2
  //! shots of 515; on the spool holder (85 %) 0.25 s for 28 of 430.
  double move_min_pct = 80.0;
  //! After the fill-in, leave out the viewpoints the others make redundant
  //! while the target holds (redundant_viewpoints), in the pipeline.
  bool drop_redundant = true;
  //! ... with the fill-in aimed this much above the target first (%, of the
  //! area; capped at 100): its extra shots make more earlier ones redundant.
  //! On the printed parts 0.2 leaves 5–9 % fewer viewpoints than 0 (the
  //! extruder body 455 against 495), on the Bunny and igea as many; 0.4
  //! gains little more.
  double overshoot_pct = 0.2;
  //! Then (with drop_redundant) at most this many rounds of tighten_shots,
  //! in the pipeline (0: none). On the Bunny 8 rounds leave 463 viewpoints where the fill-in
  //! less the redundant ones left 496.
  std::int32_t tighten_rounds = 8;
  //! ... with its move searches costing at most this many faces, counted as
  //! the faces of each searched shot's disc (the Bunny's 8 rounds cost 1.4
  //! million; a dense scan's discs hold thousands of faces, and igea's budget
  //! runs out in its third round). Deterministic: where it stops does not
  //! depend on the machine.
  std::int64_t tighten_work = 3'000'000;
  //! ... and only on plans that meet their target, of at least this many
  //! viewpoints: on a part a few
  //! footprints across every disc holds most of it, each search costs seconds
  //! and there is little to leave out (bumpy_cube: 36 s to leave out 1 of 7).
  std::int32_t tighten_min_viewpoints = 20;
};

//! One fill-in shot.
struct FillInShot {
  SurfacePoint aim;                                  //!< the face centroid it aims at
  Eigen::Vector3d aim_point = Eigen::Vector3d::Zero();  //!< (m)
  Eigen::Vector3d ray = Eigen::Vector3d::UnitZ();    //!< unit, from the surface out to the nozzle tip
  //! Closer than r_s, where r_s is blocked for every jet (its footprint
  //! then Nozzle::radius_at this); 0: at r_s.
  double standoff_m = 0.0;
  ViewStatus status = ViewStatus::kClear;            //!< kCorrected when the candidate set moved the ray
  std::vector<std::int32_t> faces;                   //!< every face it blows, ascending
  std::vector<std::int32_t> new_faces;               //!< those no earlier shot blew, ascending
  //! The aim point's exact geodesic disc of radius r_c (what `faces` was
  //! chosen from; coverage is measured on it).
  std::shared_ptr<const GeodesicDisc> disc;
};

struct FillInResult {
  std::vector<FillInShot> shots;  //!< in picking order
  std::int64_t candidates = 0;    //!< candidate shots evaluated, over all rounds
  std::int32_t rounds = 0;        //!< rounds run
  std::int64_t pruned = 0;        //!< picked, then dropped as redundant (others blow what it did)
  double before_pct = 0.0;        //!< blown + unblowable area share before (%)
  double after_pct = 0.0;         //!< and after
  bool reached = false;           //!< after_pct ≥ target_pct
  double seconds = 0.0;
};

//! `blown` per face: 1 where the planned viewpoints already blow it;
//! `unblowable` per face (may be empty); `no_aim` per face: 1 where no
//! candidate may aim (the existing generators' faces; may be empty).
//! `clear_jets` per face (may be empty): a jet that reaches it (zero: none),
//! as unblowable_faces finds them; an aim face's own one is a third jet of
//! its candidates, for faces that only a narrow opening lets a jet reach,
//! at its own standoff when r_s is blocked (then with the footprint radius
//! scaled to it: Nozzle::radius_at).
//! Parallel over candidates, deterministic. Throws OptionError for a target
//! outside [0, 100] or non-positive lengths.
FillInResult choose_fill_in(const TriMesh& mesh, const RayCaster& caster, const CandidateRays& rays,
                            std::span<const std::uint8_t> blown, std::span<const std::uint8_t> unblowable,
                            std::span<const std::uint8_t> no_aim, const FillInOptions& options = {},
                            std::span<const ClearJet> clear_jets = {});

//! What move_aims_into_gaps did.
struct AimMoves {
  std::int32_t moved = 0;   //!< moves made (a cluster moves at most once a pass)
  std::int32_t passes = 0;  //!< passes run
  std::int32_t gaps = 0;    //!< unblown patches (edge-connected open faces) before the first pass
  double before_pct = 0.0;  //!< blown + unblowable area share before (%)
  double after_pct = 0.0;   //!< and after
  double seconds = 0.0;
  //! The pipeline keeps the moves only when the fill-in then needs fewer
  //! shots than from the aims where they were (greedy set cover is not
  //! monotone: on a thin-walled part moved aims can cost shots).
  bool kept = true;
};

//! Before the fill-in: the clusters' own shots leave gaps (mostly where three
//! footprints nearly meet), and a shot moved a little towards a gap often
//! closes it without opening another. Per gap, the six nearest aims are
//! tried a tenth to nine tenths of the way towards its centre, with their own
//! jets (the cluster's normal, kept): each try priced on the Euclidean ball
//! of radius r_c without lines of sight (optimistic), the best two on their
//! exact geodesic discs with them; a move is made
//! only when it blows more open area than it leaves, counted on what every
//! shot blows, biggest gains first. Passes repeat while moves are made. A
//! moved cluster's generator goes to the new aim face (the face joins the
//! cluster), and its disc in `discs` is replaced. Only clusters whose
//! viewpoint is clear on its normal's ray are moved, and nothing moves when
//! less than options.move_min_pct is blown to begin with. `viewpoints` by cluster
//! id, as the view stage gives them; `options` gives the nozzle. Parallel,
//! deterministic.
AimMoves move_aims_into_gaps(const TriMesh& mesh, const RayCaster& caster, Segmentation& seg,
                             std::span<const Viewpoint> viewpoints, GeodesicDiscs& discs,
                             std::span<const std::uint8_t> unblowable, const FillInOptions& options,
                             std::int32_t passes = FillInOptions{}.move_passes);

//! Clusters whose shot leaves their own generator face unblown, where that
//! face has a clear jet (`clear_jets`, as unblowable_faces finds them), turn
//! to it: aimed at the face's centroid along that jet, at its standoff (the
//! footprint shrunk to match), when that blows more open area than the area
//! only their shot blows now. A cluster whose ray is blocked otherwise keeps
//! its generator face from every fill-in shot (a face carries one aim), so on
//! a part of large faces nothing would blow it. In cluster order, each
//! against the turns before it; `discs` and the clusters' generators,
//! normals and standoffs change. Returns how many turned. Deterministic.
std::int32_t turn_to_clear_jets(const TriMesh& mesh, const RayCaster& caster, Segmentation& seg,
                                std::span<const Viewpoint> viewpoints, GeodesicDiscs& discs,
                                std::span<const std::uint8_t> unblowable, std::span<const ClearJet> clear_jets,
                                const FillInOptions& options);

//! What tighten_shots did.
struct Tightening {
  std::int32_t rounds = 0;             //!< rounds run
  std::int32_t tried = 0;              //!< shots left out on trial, over all rounds
  std::int32_t moved = 0;              //!< moves kept, over all rounds
  std::vector<std::int32_t> dropped;   //!< clusters left out, ascending (drop_clusters takes them)
  double before_pct = 0.0;             //!< blown + unblowable area share before (%)
  double after_pct = 0.0;              //!< and after, without the dropped
  std::int64_t work = 0;               //!< the move searches' cost, in disc faces (FillInOptions::tighten_work)
  double seconds = 0.0;
  //! The pipeline keeps the tightened plan only when the view stage, which
  //! measures it again, finds the target (or the coverage before) held.
  bool kept = true;
};

//! After the fill-in: the same target with fewer shots. First the shots the
//! others make redundant are left out (the one that alone blows least first,
//! while the blown area plus the unblowable stays at or above `target_pct`).
//! Then each round leaves out, on trial, the weakest shots not yet tried (one
//! in fifty) and lets every shot within 3 r_c of a change move to where it
//! blows the most that no other shot does: 24 aims on its tangent plane up to
//! r_c/3 away, each with its jet kept or along the mean normal of the faces
//! its footprint would cover there, priced on the Euclidean ball, the best
//! two on their exact geodesic discs with lines of sight; biggest gains
//! first, in up to three passes. The shots on trial that the target still
//! needs come back (the ones the moves covered least first); if it is still
//! not met the shots move again, and if then not, the round is undone. Rounds
//! stop after `rounds`, when every shot has been tried, or once the searches
//! have cost options.tighten_work faces. Moved clusters' generators,
//! normals (the new jets) and `discs` are updated; the dropped ones are
//! returned for drop_clusters. Parallel, deterministic.
Tightening tighten_shots(const TriMesh& mesh, const RayCaster& caster, Segmentation& seg,
                         std::span<const Viewpoint> viewpoints, GeodesicDiscs& discs,
                         std::span<const std::uint8_t> unblowable, const FillInOptions& options, double target_pct,
                         std::int32_t rounds);

//! The segmentation with one more cluster per fill-in shot, appended in
//! picking order: a fill-in cluster takes the faces its shot is the first to
//! blow and its aim face, its generator is the aim point and its normal the
//! shot's ray and its standoff the shot's, so the view stage gives it exactly
//! that shot. The other
//! clusters keep their generators and normals (their shots are unchanged);
//! their areas, face counts and neighbours are updated. The segmentation's
//! metrics are left as the CCVT computed them.
Segmentation with_fill_in(const TriMesh& mesh, Segmentation seg, const FillInResult& fill_in);

//! After the fill-in: shots that the others make (nearly) redundant. `blown`
//! per viewpoint (by cluster id) lists the faces its shot blows. Repeatedly
//! the viewpoint whose shot alone blows the least area (then the higher id)
//! is left out, while the area blown by the rest plus the unblowable stays at
//! or above `target_pct` of the part's; a viewpoint whose `keep` is set is
//! never left out. Returns those left out, ascending. Deterministic.
std::vector<std::int32_t> redundant_viewpoints(const TriMesh& mesh, std::span<const std::vector<std::int32_t>> blown,
                                               std::span<const std::uint8_t> unblowable, double target_pct,
                                               std::span<const std::uint8_t> keep = {});

//! The segmentation without the clusters `drop` (ascending ids): each one's
//! faces join the adjacent cluster of the same part that shares the longest
//! border with it (a cluster none of the same part touches, even through
//! other dropped ones, stays). The others keep their generators, normals and
//! order, renumbered densely; `new_id` gets, per old id, the new one or -1.
//! Returns how many were dropped.
std::int32_t drop_clusters(const TriMesh& mesh, Segmentation& seg, std::span<const std::int32_t> drop,
                           std::vector<std::int32_t>& new_id);

}  // namespace coverpath
