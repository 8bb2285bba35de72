#!/usr/bin/env python3
"""How many lines it takes to guide examples/minimal: the code lines (blank and comment-only
lines aside) of minimal.hpp that differ from its twin without the guide, which this script
builds by taking each piece of the integration out again. Fails if a piece is no longer found
(the example changed: update the pieces here) or the count exceeds the limit.

  scripts/integration-lines.py [--limit N] [ROOT]
"""
import argparse
import difflib
import sys
from pathlib import Path

# (guided text, its cosine-only twin), whole lines where a piece goes; each must occur in
# minimal.hpp.
PIECES = [
    ("using Learner = rlpg::PathLearner<rlpg::Guide<>>;\n\n", ""),
    ("    rlpg::Guide<>* guide; // null: plain cosine sampling\n", ""),
    ("int depth, Learner& learner, Random& random) const {", "int depth, Random& random) const {"),
    ("            learner.escape(0.0f); // a closed room: only if a ray slips through an edge\n", ""),
    ("            learner.pass_through(emitted, m.albedo);\n", ""),
    ("radiance(next, depth + 1, learner, random)", "radiance(next, depth + 1, random)"),
    ("        const rlpg::Guide<>::Vertex v = guide ? guide->vertex(p, n) : rlpg::Guide<>::Vertex();\n"
     "        learner.arrive(emitted, v.reflected(m.albedo)); // the previous vertex learns\n", ""),
    ("        const auto cosine_pdf = [&](const Vec& w) { return std::max(0.0f, glm::dot(w, n)) / pi; };\n"
     "        const rlpg::MixtureSample next = v.sample_mixture(\n"
     "            v.share(), random.uniform(), random.uniform2(),\n"
     "            [&] { return cosine_sample(n, random); }, cosine_pdf);\n",
     "        const rlpg::BsdfDirection next = cosine_sample(n, random);\n"),
    ("        learner.scatter(v, next, sampled); // where the path arrives, x learns Q and its share\n",
     ""),
    ("radiance(bounce, depth + 1, learner, random)", "radiance(bounce, depth + 1, random)"),
    ("inline rlpg::Guide<> make_guide(const Scene& scene) {\n"
     "    rlpg::GuideSettings settings;\n"
     "    settings.refinement.memory_budget = std::size_t(4) << 20;\n"
     "    const auto [lo, hi] = bounds(scene);\n"
     "    return rlpg::Guide<>(lo, hi, 64, settings);\n"
     "}\n", ""),
    ("int spp, rlpg::Guide<>* guide,\n                    std::uint64_t seed = 1, double seconds = 0) {",
     "int spp, std::uint64_t seed = 1,\n                    double seconds = 0) {"),
    ("    const Tracer tracer{scene, guide};", "    const Tracer tracer{scene};"),
    ("                Learner learner(guide); // without a guide, one that learns nothing\n", ""),
    ("tracer.radiance(ray, 0, learner, random)", "tracer.radiance(ray, 0, random)"),
    ("        if (guide) {\n"
     "            guide->end_pass(); // sampling takes in what the pass taught; states refined\n"
     "        }\n", ""),
]


def code_lines(text):
    return [line for line in text.splitlines()
            if line.strip() and not line.strip().startswith("//")]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=30)
    parser.add_argument("root", nargs="?", default=Path(__file__).resolve().parent.parent,
                        type=Path)
    args = parser.parse_args()
    guided = (args.root / "examples/minimal/minimal.hpp").read_text()
    twin = guided
    for piece, replacement in PIECES:
        if piece not in twin:
            sys.exit(f"integration-lines: not in minimal.hpp any more:\n{piece}")
        twin = twin.replace(piece, replacement, 1)
    diff = difflib.ndiff(code_lines(twin), code_lines(guided))
    changed = [line[2:] for line in diff if line.startswith("+ ")]
    for line in changed:
        print(line)
    print(f"{len(changed)} lines of minimal.hpp guide it (at most {args.limit})")
    return 0 if len(changed) <= args.limit else 1


if __name__ == "__main__":
    sys.exit(main())
