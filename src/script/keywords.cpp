#include "script/keywords.h"

#include <algorithm>

namespace hf::script {

namespace {
constexpr std::string_view kCommands[] = {
    // The paper's commands (section 9).
    "SHOULDER", "ELBOW", "WRIST", "FINGER1", "FINGER23", "OBJECTS", "AUTO_WRIST", "AUTO_F_1", "AUTO_F_2_3",
    // Scene and production commands (DESIGN 3.2).
    "FPS", "KEY", "FRAMES", "HAND", "ACTOR", "OBJECT", "CAMERA", "LIGHT", "MATERIAL", "DEFORM", "RIG", "RESOLUTION",
    "SAMPLES", "OUTPUT", "BACKGROUND", "AMBIENT", "ENVIRONMENT", "OCCLUSION", "JOINT", "INCLUDE", "DEFINE", "END",
    // The asset policy (docs/language.md, "Asset policy").
    "ASSETS",
    // The contact-aware skin on held objects (docs/grasping.md, "Contact-aware skin").
    "CONTACT_SKIN",
    // Motion blur (docs/language.md, "Camera").
    "SHUTTER",
    // The arm's inverse kinematics (docs/grasping.md, "REACH").
    "REACH",
    // The autograsp (docs/grasping.md, "GRASP").
    "GRASP",
    // Captured motion in (docs/interop.md, "Importing animation").
    "ANIMATION",
};
}  // namespace

std::span<const std::string_view> builtinCommands() { return kCommands; }

bool isBuiltinCommand(std::string_view upperName) {
  return std::find(std::begin(kCommands), std::end(kCommands), upperName) != std::end(kCommands);
}

}  // namespace hf::script
