// Loading and checking scenario files (idl/scenario.proto).
#pragma once

#include <string>
#include <vector>

#include "common/rng.h"
#include "common/text_proto.h"
#include "idl/scenario.pb.h"
#include "world/geometry.h"

namespace swarm {

// The largest swarm the decentralised island assignment takes (world/islands.h: its tables
// are N x N per agent and a step merges them in O(N^3)).
inline constexpr int kMaxDecentralisedAgents = 256;
// The central assignment solves an N-agent min-cost problem at every reset.
inline constexpr int kMaxCentralAgents = 512;

// Reads and validates a scenario; throws ConfigError "FILE:LINE: FIELD: REASON".
Scenario LoadScenario(const std::string& path);

// Checks ranges and geometry. `file` (may be null) supplies line numbers for messages.
void ValidateScenario(const Scenario& scenario, const TextProtoFile* file);

// The scenario the actors train on: `scenario` with its `training` fields merged in (and
// no `training` of its own).
Scenario TrainingScenario(const Scenario& scenario);

// The boxes of the scenario's random walls (random_walls) for one reset, drawn from `rng`.
std::vector<BoxSpec> DrawWalls(const Scenario& scenario, Rng* rng);

// The worlds training flies, from the scenario as trained (TrainingScenario): one per
// member of its mixture, each with the member's fields merged in (repeated ones appended),
// or the scenario itself when it has none. None holds a mixture.
std::vector<Scenario> MixtureMembers(const Scenario& trained);

// The members (indices into MixtureMembers) drawn at `progress` (0-1): those whose
// [from_progress, until_progress) holds it; at 1, those whose stage lasts to the end.
std::vector<int> MixtureStage(const std::vector<Scenario>& members, float progress);

// Voxel edge actually used: voxel_size, or arena_size / 50 when it is 0.
float EffectiveVoxelSize(const Scenario& scenario);

// Observation length per agent: P (3), sigmoid code (1), HVC (3 K), ToF (J), velocity (3),
// nearest-neighbour offsets (3 N); the size of ObservationLayout (world/world_model.h).
int ObservationSize(const Scenario& scenario);

}  // namespace swarm
