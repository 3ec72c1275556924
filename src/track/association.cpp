#include "track/association.hpp"

namespace parry::track {

double associate(const AssociationCosts& costs, double unassigned, int track_to_detection[kMaxAssociationTracks]) {
    constexpr int kSets = 1 << kMaxAssociationDetections;
    // best[t][s]: least cost of tracks t.. given the detections in s are taken; choice: its detection.
    double best[kMaxAssociationTracks + 1][kSets];
    std::int8_t choice[kMaxAssociationTracks][kSets];
    const int tracks = costs.tracks < kMaxAssociationTracks ? costs.tracks : kMaxAssociationTracks;
    const int detections = costs.detections < kMaxAssociationDetections ? costs.detections : kMaxAssociationDetections;
    const int sets = 1 << detections;
    for (int s = 0; s < sets; ++s) best[tracks][s] = 0.0;
    for (int t = tracks - 1; t >= 0; --t) {
        for (int s = 0; s < sets; ++s) {
            double least = unassigned + best[t + 1][s];
            int pick = -1;
            for (int d = 0; d < detections; ++d) {
                if ((s & (1 << d)) != 0 || !(costs.cost[t][d] < unassigned)) continue;
                const double c = costs.cost[t][d] + best[t + 1][s | (1 << d)];
                if (c < least) {
                    least = c;
                    pick = d;
                }
            }
            best[t][s] = least;
            choice[t][s] = static_cast<std::int8_t>(pick);
        }
    }
    int taken = 0;
    for (int t = 0; t < kMaxAssociationTracks; ++t) {
        track_to_detection[t] = -1;
        if (t >= tracks) continue;
        track_to_detection[t] = choice[t][taken];
        if (choice[t][taken] >= 0) taken |= 1 << choice[t][taken];
    }
    return best[0][0];
}

}  // namespace parry::track
