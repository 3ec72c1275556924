#pragma once
// Which detection of a frame belongs to which track: the assignment of detections to tracks
// (each at most once) of least total cost, where a track left without a detection costs
// `unassigned`, and a pair whose cost is not below `unassigned` (outside the gate) is never made.
// Exact, by dynamic programming over the tracks with the set of detections taken so far
// (kMaxTracks x 2^kMaxDetections states): a greedy nearest-first pass can hand a track the
// detection its neighbour needed when two balls cross.
#include <cstdint>

namespace parry::track {

inline constexpr int kMaxAssociationTracks = 4;
inline constexpr int kMaxAssociationDetections = 8;

struct AssociationCosts {
    int tracks = 0;
    int detections = 0;
    // cost[t][d]: e.g. the squared Mahalanobis distance of detection d from track t's prediction.
    double cost[kMaxAssociationTracks][kMaxAssociationDetections] = {};
};

// `track_to_detection[t]`: the detection given to track t, or -1. Returns the total cost.
double associate(const AssociationCosts& costs, double unassigned, int track_to_detection[kMaxAssociationTracks]);

}  // namespace parry::track
