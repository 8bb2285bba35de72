// Guide::load on any bytes: it refuses with a reason or yields a valid guide whose saved form
// loads back to the same bytes; never a crash, a hang or an allocation beyond the input's size.
#include <rlpg/guide.hpp>

#include <sstream>
#include <string>

#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using Guide = rlpg::Guide<rlpg::HemispherePatches<2, 4>>;
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    std::string error;
    const std::optional<Guide> guide = Guide::load(in, &error);
    if (!guide) {
        rlpg_fuzz::require(error.rfind("rlpg::Guide::load: ", 0) == 0, "a reason is given");
        return 0;
    }
    rlpg_fuzz::require(guide->validate(), "a loaded guide is valid");
    std::ostringstream once;
    guide->save(once);
    std::istringstream again_in(once.str());
    const std::optional<Guide> again = Guide::load(again_in);
    rlpg_fuzz::require(again.has_value(), "a saved guide loads");
    std::ostringstream twice;
    again->save(twice);
    rlpg_fuzz::require(once.str() == twice.str(), "save and load round-trip bit for bit");
    return 0;
}
