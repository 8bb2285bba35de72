// Must not compile: a guide over the whole sphere could not learn transmission (guide.hpp).
#include <rlpg/guide.hpp>

int main() {
    rlpg::Guide<rlpg::SpherePatches<8, 16>> guide({{{0, 0, 0}, {0, 0, 1}}});
    return int(guide.index().size());
}
