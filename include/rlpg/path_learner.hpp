#pragma once
/// @file
/// What a path teaches the guide: the targets of the learning rule, built from the events of a
/// path as the renderer traces it (scatter, pass_through, arrive, escape, kill), so that no
/// renderer has to work out what Q means. The target of Q(x, w) is what reaches the next
/// guided vertex y through the vertices the guide does not handle, times their weights, plus
/// y's bounce term and what y's light sample found where Q(y) leaves it out; in RGB, reduced
/// once (docs/design.md, What a path teaches). Updates go to the guide at once or, given an
/// UpdateBuffer, wait there until the renderer applies the buffers in a fixed order.
///
/// Concurrency: a PathLearner is one path's at a time (copy it when the path splits); learners
/// of different paths may update one guide at once; an UpdateBuffer is one thread's at a time.

#include <cstddef>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

#include "rlpg/assert.hpp"
#include "rlpg/guide.hpp"

namespace rlpg {

/// Updates held back for a deterministic order: one buffer per unit of work (a tile), applied
/// in the work's order after every thread has finished.
class UpdateBuffer {
  public:
    void push(StateId state, unsigned patch, const glm::vec3& target, float share_gradient = 0.0f) {
        updates_.push_back({state, patch, target, share_gradient});
    }
    /// Applies the updates in the order they came, then forgets them. Exclusive with other
    /// users of this buffer; may run concurrently with other updates of the guide.
    template <class Guide>
    void apply(Guide& guide) {
        for (const Update& u : updates_) {
            const auto by_state = states(guide);
            by_state.update(u.state, u.patch, u.target);
            by_state.learn_share(u.state, u.share_gradient);
        }
        updates_.clear();
    }
    [[nodiscard]] std::size_t size() const { return updates_.size(); }

  private:
    struct Update {
        StateId state;
        unsigned patch;
        glm::vec3 target;
        float share_gradient;
    };
    std::vector<Update> updates_;
};

/// The MIS weights an image gave what a path found, for LearnedRadiance::mis_weighted (the
/// other settings ignore them): `emitted`, the weight of the emission a direction reached
/// against the light sample that could have found it; `light_sample`, the weight of a
/// vertex's light sample against the directions that could have. 1 where nothing else could
/// find it (no light sampling, a delta lobe's direction). In [0, 1]; a NaN makes the target
/// NaN, which the update rejects and counts (GuideStatistics::rejected_targets).
struct MisWeights {
    float emitted = 1.0f;
    float light_sample = 1.0f;
};

/// @tparam Guide an rlpg::Guide<Patches>.
template <class Guide>
class PathLearner {
  public:
    using Vertex = typename Guide::Vertex;

    /// A learner that learns nothing (a frozen guide): every call is a no-op.
    PathLearner() = default;
    /// Updates `guide` at once, or appends them to `buffer` if given.
    explicit PathLearner(Guide& guide, UpdateBuffer* buffer = nullptr)
        : guide_(&guide), buffer_(buffer) {}
    /// Updates `*guide` at once; for a null guide, learns nothing (with empty vertices).
    explicit PathLearner(Guide* guide) : guide_(guide) {}

    /// The path leaves guided vertex x through `patch` (MixtureSample::patch,
    /// DirectionSample::patch or x.patch(direction)). `light_sampled`: x took a light sample,
    /// so that under LearnedRadiance::unsampled the emission the path reaches next stays out
    /// of the target, and under mis_weighted enters times its MIS weight. Starts loading the entry
    /// the update will change: call it before tracing the ray. Every earlier update of this path
    /// must have been made (arrive, escape or kill), else it asserts.
    void scatter(const Vertex& x, unsigned patch, bool light_sampled = false) {
        if (!guide_) {
            return;
        }
        RLPG_ASSERT(!pending_, "scatter() with an update pending: arrive(), escape() or kill() "
                               "it at the vertex first");
        RLPG_ASSERT(x.guide() == guide_, "a vertex of another guide, or an empty one");
        state_ = x.state();
        patch_ = patch;
        carry_ = glm::vec3(1.0f);
        carried_ = glm::vec3(0.0f);
        direct_ = light_sampled && guide_->settings().learns != LearnedRadiance::all;
        share_factor_ = 0.0f;
        pending_ = true;
        states(*guide_).prefetch_update(state_, patch_);
    }
    /// The same for a direction that x.sample_mixture() drew, whose sampled weight is `weight`
    /// (f_s cos / m.pdf; an RGB weight is reduced): under ShareSettings::learned the state
    /// learns its share from it as well. A delta lobe's draw teaches no share.
    void scatter(const Vertex& x, const MixtureSample& m, float weight,
                 bool light_sampled = false) {
        scatter(x, m.patch, light_sampled);
        if (guide_ && guide_->settings().share.learned && !m.delta) {
            share_factor_ =
                ShareLearner::gradient_factor(weight, m.guide_pdf, m.pdf, m.share, x.share());
        }
    }
    void scatter(const Vertex& x, const MixtureSample& m, const glm::vec3& weight,
                 bool light_sampled = false) {
        scatter(x, m, guide_ ? reduced(weight) : 0.0f, light_sampled);
    }

    /// The path went through a vertex the guide does not handle, which emits `emitted` towards
    /// it and was left with sampled weight f cos / pdf (`weight`; a delta lobe's throughput
    /// factor over its probability). `delta_light`: the unweighted estimate of its light
    /// sample when that came from a delta light (see arrive), else 0. `mis.emitted`: the MIS
    /// weight the image gave `emitted` (see MisWeights).
    void pass_through(const glm::vec3& emitted, const glm::vec3& weight,
                      const glm::vec3& delta_light = glm::vec3(0.0f), MisWeights mis = {}) {
        if (pending_) {
            add_emission(emitted, mis.emitted);
            carried_ += carry_ * delta_light;
            carry_ *= weight;
            direct_ = false;
        }
    }
    void pass_through(float emitted, float weight, float delta_light = 0.0f, MisWeights mis = {}) {
        pass_through(glm::vec3(emitted), glm::vec3(weight), glm::vec3(delta_light), mis);
    }

    /// The path reached guided vertex y, which emits `emitted` towards it; `reflected` is
    /// y.reflected(...), `light_sample` the unweighted estimate of y's light sample (entering
    /// where Q(y) leaves it out: LearnedRadiance), `delta_light` that of a light no ray can hit
    /// (then light_sample is 0; it enters under every setting). Makes the pending update.
    void arrive(const glm::vec3& emitted, const glm::vec3& reflected,
                const glm::vec3& light_sample = glm::vec3(0.0f),
                const glm::vec3& delta_light = glm::vec3(0.0f), MisWeights mis = {}) {
        if (pending_) {
            add_emission(emitted, mis.emitted);
            const LearnedRadiance learns = guide_->settings().learns;
            const float light_weight = learns == LearnedRadiance::unsampled      ? 1.0f
                                       : learns == LearnedRadiance::mis_weighted ? mis.light_sample
                                                                                 : 0.0f;
            finish(carried_ + carry_ * (reflected + light_weight * light_sample + delta_light));
        }
    }
    void arrive(float emitted, float reflected, float light_sample = 0.0f, float delta_light = 0.0f,
                MisWeights mis = {}) {
        arrive(glm::vec3(emitted), glm::vec3(reflected), glm::vec3(light_sample),
               glm::vec3(delta_light), mis);
    }

    /// The path ended where nothing after it reflects: it left the scene, where the
    /// environment sends `environment` along it (0 for none), or met a light that ends it,
    /// which sends that. The image weighs it by `mis_weight`; it counts as a light that x's
    /// light sample finds. Makes the pending update.
    void escape(const glm::vec3& environment, float mis_weight = 1.0f) {
        arrive(environment, glm::vec3(0.0f), glm::vec3(0.0f), glm::vec3(0.0f), {mis_weight, 1.0f});
    }
    void escape(float environment = 0.0f, float mis_weight = 1.0f) {
        escape(glm::vec3(environment), mis_weight);
    }

    /// The path ended without a complete estimate: the pending update is dropped.
    void kill() { pending_ = false; }

    /// An update waits for the path's next guided vertex (or its end).
    [[nodiscard]] bool pending() const { return pending_; }
    /// Whether this learner teaches a guide at all.
    [[nodiscard]] bool learning() const { return guide_ != nullptr; }

  private:
    [[nodiscard]] float reduced(const glm::vec3& rgb) const {
        return reduce(rgb, guide_->settings().reduction);
    }
    /// Emission reached straight from x, which x's light sample could find too, enters as
    /// the setting says; any other as it is.
    void add_emission(const glm::vec3& emitted, float mis_weight) {
        const bool weighted = guide_->settings().learns == LearnedRadiance::mis_weighted;
        const float weight = !direct_ ? 1.0f : weighted ? mis_weight : 0.0f;
        carried_ += carry_ * weight * emitted;
    }
    void finish(const glm::vec3& target) {
        pending_ = false;
        const float share_gradient = share_factor_ * reduced(target);
        if (buffer_) {
            buffer_->push(state_, patch_, target, share_gradient);
        } else {
            const auto by_state = states(*guide_);
            by_state.update(state_, patch_, target);
            by_state.learn_share(state_, share_gradient);
        }
    }

    Guide* guide_ = nullptr;
    UpdateBuffer* buffer_ = nullptr;
    StateId state_ = 0;
    unsigned patch_ = 0;
    glm::vec3 carry_{1.0f};
    glm::vec3 carried_{0.0f};
    float share_factor_ = 0.0f; ///< ShareLearner::gradient_factor, 0 for none
    bool direct_ = false;
    bool pending_ = false;
};

/// What a path from a light teaches: the light it carries through delta vertices (glass,
/// mirrors) to the first guided vertex x, where no light sample finds it, is radiance arriving
/// at x from where the path came. Camera paths find such light by chance; a light path brings it
/// to x at once. Its direction is drawn where the light is, not uniformly in the patch, so the
/// entry it teaches leans towards it, as a guide wants (docs/design.md, Light paths).
///
/// Concurrency: one path's at a time; learners of different paths may update one guide at once.
template <class Guide>
class LightPathLearner {
  public:
    /// A path leaving a light with `emitted` radiance.
    LightPathLearner(Guide& guide, const glm::vec3& emitted) : guide_(&guide), carried_(emitted) {}

    /// The path went through a delta vertex, which left it `weight` (the lobe's throughput
    /// factor over its probability).
    void pass_through(const glm::vec3& weight) {
        carried_ *= weight;
        delta_ = true;
    }
    /// The path reached guided vertex x (unit shading normal facing the path) from
    /// `towards_light`, the unit direction back along the path. Teaches Q(x, towards_light)
    /// what it carries if a delta vertex came before, and ends the path (returns whether it
    /// taught): light sampling finds the rest.
    bool arrive(const glm::vec3& position, const glm::vec3& normal,
                const glm::vec3& towards_light) {
        Guide* guide = std::exchange(guide_, nullptr);
        if (!delta_ || !guide) {
            return false;
        }
        const auto by_state = states(*guide);
        const StateId x = by_state.lookup(position, normal);
        const UpdateStatus status = by_state.update(x, normal, towards_light, carried_);
        return status == UpdateStatus::stored || status == UpdateStatus::clamped;
    }

  private:
    Guide* guide_;
    glm::vec3 carried_;
    bool delta_ = false;
};

} // namespace rlpg
