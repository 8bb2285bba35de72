#pragma once
/// @file
/// rlpg: path guiding by reinforcement learning (Dahm and Keller, "Learning Light Transport the
/// Reinforced Way", 2017). Include this for everything.

#include "rlpg/assert.hpp"
#include "rlpg/colour.hpp"
#include "rlpg/frame.hpp"
#include "rlpg/guide.hpp"
#include "rlpg/patches.hpp"
#include "rlpg/path_learner.hpp"
#include "rlpg/points.hpp"
#include "rlpg/q_table.hpp"
#include "rlpg/refinement.hpp"
#include "rlpg/roulette.hpp"
#include "rlpg/sampler.hpp"
#include "rlpg/share.hpp"
#include "rlpg/state_index.hpp"
#include "rlpg/update.hpp"
#include "rlpg/version.hpp"
