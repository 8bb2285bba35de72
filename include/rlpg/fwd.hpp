#pragma once
/// @file
/// Forward declarations, for headers that only name rlpg's types.

#include <cstdint>

namespace rlpg {
template <class Float>
struct Frame;
template <unsigned CosCount, unsigned PhiCount, bool FullSphere>
struct PatchGrid;
struct StatePoint;
struct StateIndexSettings;
class StateIndex;
using StateId = std::uint32_t;
struct LearningRate;
template <unsigned Columns>
class QTable;
template <unsigned Size>
class Cdf;
struct GuideSettings;
struct RefinementSettings;
struct RefinementPlan;
struct Arrival;
struct ShareSettings;
class ShareLearner;
struct WeightWindowSettings;
class WeightWindow;
template <class Patches>
class Guide;
class UpdateBuffer;
template <class Guide>
class PathLearner;
} // namespace rlpg
