// Captured motion in: ANIMATION side FILE clip.glb [name|index] [START key], and the clip selection
// of HAND side file.glb ANIMATION name|index [START key] (docs/interop.md, "Importing animation").
// The file is read by the shot stage, which converts the clip to joint angles: here the command is
// checked as written, and the joint keys written after it are noted (they win over the clip).
#include "script/resolver.h"

#include <charconv>

namespace hf::script {

namespace {
// An unquoted word that is a whole number: an animation's index rather than its name.
std::optional<long> indexWord(const Token& token) {
  if (token.quoted || token.text.empty()) return std::nullopt;
  long value = 0;
  const char* end = token.text.data() + token.text.size();
  const auto [ptr, ec] = std::from_chars(token.text.data(), end, value);
  if (ec != std::errc() || ptr != end) return std::nullopt;
  return value;
}
}  // namespace

bool Resolver::readClipSelection(ArgReader& args, ClipDecl& clip, bool required) {
  if (!args.atEnd() && (args.peek()->quoted || args.peekUpper() != "START")) {
    const Token* which = args.word("animation name or index");
    clip.clipLoc = which->loc;
    clip.clipLength = which->length;
    if (const std::optional<long> index = indexWord(*which)) {
      if (*index < 0 || *index > 1'000'000) {
        args.fail(which->loc, which->length, args.keyword() + ": animation index " + which->text + " must be 0 or more (0 is the file's first)");
        return false;
      }
      clip.index = static_cast<int>(*index);
    } else {
      clip.name = which->text;
    }
  } else if (required) {
    args.fail(args.atEnd() ? args.command().endLoc : args.peek()->loc, 1, args.keyword() + ": ANIMATION needs the animation's name or index");
    return false;
  }
  if (!args.atEnd()) {
    static constexpr std::string_view kStart[] = {"START"};
    if (!args.choice("START", kStart)) return false;
    if (auto key = args.integer("keyframe the clip starts at", 0, kMaxKey)) clip.startKey = *key;
  }
  args.expectEnd();
  return args.ok();
}

// ANIMATION LEFT|RIGHT FILE clip.glb [name|index] [START key]
void Resolver::animation(ArgReader& args) {
  std::optional<Side> s = readSide(args);
  static constexpr std::string_view kFile[] = {"FILE"};
  if (!s || !args.choice("FILE", kFile)) return;
  const Token* file = args.word("the clip's .glb/.gltf file");
  if (!file) return;
  ClipDecl clip;
  clip.side = *s;
  clip.loc = args.command().name.loc;
  clip.fileLoc = file->loc;
  clip.fileLength = file->length;
  const std::string extension = toUpper(std::filesystem::path(file->text).extension().string());
  if (extension != ".GLB" && extension != ".GLTF") {
    args.fail(file->loc, file->length, "ANIMATION: expected a .glb/.gltf file, got '" + file->text + "'");
    return;
  }
  std::optional<std::filesystem::path> resolved = existingFile(args, *file);
  if (!resolved || !readClipSelection(args, clip, false)) return;
  clip.file = *resolved;
  program_.clips.push_back(std::move(clip));
}

void Resolver::noteClipOverrides(int trackIndex, const KeyLoop& keys) {
  for (ClipDecl& clip : program_.clips) clip.later.push_back({trackIndex, keys.first, keys.last, keys.step});
}

}  // namespace hf::script
