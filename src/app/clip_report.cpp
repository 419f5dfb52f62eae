// check's report of the imported animation clips: per clip its span, and per joint the largest
// residual of the projection onto the paper's angles (docs/interop.md, "Importing animation").
#include "app/commands.h"
#include "shot/shot.h"

#include <cstdio>

namespace hf::app {

void reportClips(const shot::Shot& shot, std::FILE* out) {
  for (const shot::Shot::ClipReport& report : shot.clips()) {
    const script::ClipDecl& decl = shot.program().clips[report.clip];
    const std::string name = report.animation.empty() ? std::to_string(report.animationIndex) : "'" + report.animation + "'";
    std::fprintf(out, "%.*s:%d: ANIMATION %s %s from %s: %d frames, %.4g s to %.4g s\n", static_cast<int>(decl.loc.file.size()), decl.loc.file.data(), decl.loc.line,
                 std::string(script::kSideNames[static_cast<int>(decl.side)]).c_str(), name.c_str(), decl.file.string().c_str(), report.frames,
                 report.start, report.stop);
    std::fprintf(out, "  largest residual per joint (degrees: what the joint's angles cannot express, projected out)\n");
    for (const hand::ClipJointReport& joint : report.joints)
      std::fprintf(out, "  %-24s %8.3f  at %.4g s%s\n", script::jointName(joint.joint).c_str(), joint.maxResidual, joint.maxResidualTime,
                   joint.beyondLimit > 0 ? ("  (past its limits in " + std::to_string(joint.beyondLimit) + " frames)").c_str() : "");
  }
}

}  // namespace hf::app
