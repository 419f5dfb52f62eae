// What is in the scene: LIGHT, OBJECT, MATERIAL (docs/language.md).
#include "script/resolver.h"

#include <algorithm>

namespace hf::script {

// LIGHT name POINT x y z | SUN dx dy dz | SPOT x y z dx dy dz [ANGLE deg] [SOFTNESS deg]
//       | AREA x y z ux uy uz vx vy vz, then [INTENSITY i] [COLOR r g b]
void Resolver::light(ArgReader& args) {
  if (!admitDeclaration(args, program_.lights.size(), limits_.lights, "lights", lightsRefused_)) return;
  const Token* name = args.word("light name");
  static constexpr std::string_view kKinds[] = {"POINT", "SUN", "SPOT", "AREA"};
  std::optional<std::string> kind = args.choice("light type", kKinds);
  if (!kind) return;
  LightDecl light;
  light.loc = args.command().name.loc;
  light.name = name->text;
  if (*kind == "AREA") {
    light.kind = LightKind::Area;
    const Token* first = args.peek();
    std::optional<Vec3f> corner = args.vec3("corner");
    std::optional<Vec3f> u = corner ? args.vec3("edge u") : std::nullopt;
    std::optional<Vec3f> v = u ? args.vec3("edge v") : std::nullopt;
    if (!v) return;
    if ((*u % *v).length() < 1e-12f) {
      args.fail(first->loc, first->length, "LIGHT: the AREA light's edges u and v must span a rectangle (not zero, not parallel)");
      return;
    }
    light.position = *corner;
    light.edgeU = *u;
    light.edgeV = *v;
    light.intensity = 30;
  } else if (*kind == "POINT") {
    light.kind = LightKind::Point;
    std::optional<Vec3f> p = args.vec3("position");
    if (!p) return;
    light.position = *p;
    light.intensity = 30;
  } else if (*kind == "SPOT") {
    light.kind = LightKind::Spot;
    std::optional<Vec3f> p = args.vec3("position");
    const Token* first = args.peek();
    std::optional<Vec3f> d = p ? args.vec3("direction") : std::nullopt;
    if (!d) return;
    if (d->length() < 1e-12f) {
      args.fail(first->loc, first->length, "LIGHT: SPOT direction must not be zero");
      return;
    }
    light.position = *p;
    light.direction = d->normalized();
    light.intensity = 30;
  } else {
    light.kind = LightKind::Sun;
    const Token* first = args.peek();
    std::optional<Vec3f> d = args.vec3("direction");
    if (!d) return;
    if (d->length() < 1e-12f) {
      args.fail(first->loc, first->length, "LIGHT: SUN direction must not be zero");
      return;
    }
    light.direction = d->normalized();
    light.intensity = 3;
  }
  const bool spot = light.kind == LightKind::Spot;
  const Token* softnessToken = nullptr;  // SOFTNESS's number, checked against the angle at the end
  double angle = light.coneAngle, softness = light.coneSoftness;
  while (args.ok() && !args.atEnd()) {
    static constexpr std::string_view kOptions[] = {"INTENSITY", "COLOR"};
    static constexpr std::string_view kSpotOptions[] = {"INTENSITY", "COLOR", "ANGLE", "SOFTNESS"};
    const Token* optionToken = args.peek();
    const std::string upper = args.peekUpper();
    if (!spot && !optionToken->quoted && (upper == "ANGLE" || upper == "SOFTNESS")) {
      args.fail(optionToken->loc, optionToken->length, "LIGHT: " + upper + " is for SPOT lights, not " + *kind);
      return;
    }
    std::optional<std::string> option = spot ? args.choice("light option", kSpotOptions) : args.choice("light option", kOptions);
    if (!option) return;
    if (*option == "INTENSITY") {
      std::optional<double> i = args.number("intensity", 0, 1e9);
      if (i) light.intensity = static_cast<float>(*i);
    } else if (*option == "COLOR") {
      std::optional<Color3f> c = args.color("light colour");
      if (c) light.color = *c;
    } else if (*option == "ANGLE") {
      std::optional<double> a = args.number("cone angle (degrees)", 0.01, 90);
      if (a) angle = *a;
    } else {
      softnessToken = args.peek();
      std::optional<double> s = args.number("cone softness (degrees)", 0, 90);
      if (s) softness = *s;
    }
  }
  if (!args.ok()) return;
  if (spot && softnessToken && softness > angle) {
    args.fail(softnessToken->loc, softnessToken->length, "LIGHT: SOFTNESS " + softnessToken->text + " is more than the cone's ANGLE of " +
                                                             ArgReader::formatNumber(angle) + " degrees");
    return;
  }
  // Without SOFTNESS a cone narrower than the default softness fades over its whole angle.
  if (spot && !softnessToken) softness = std::min(softness, angle);
  light.coneAngle = static_cast<float>(angle);
  light.coneSoftness = static_cast<float>(softness);
  const auto [existing, added] = lightIndex_.try_emplace(toUpper(light.name), program_.lights.size());
  if (!added) {
    const LightDecl& other = program_.lights[existing->second];
    args.fail(name->loc, name->length, "LIGHT: a light named '" + light.name + "' already exists (line " + std::to_string(other.loc.line) + ")");
    return;
  }
  program_.lights.push_back(light);
}

void Resolver::object(ArgReader& args) {
  if (!admitDeclaration(args, program_.objects.size(), limits_.objects, "objects", objectsRefused_)) {
    // Known, so that its references give no second error.
    if (!args.atEnd()) objectIndex_.try_emplace(toUpper(args.command().args[0].text), -1);
    return;
  }
  const Token* name = args.word("object name");
  if (name && isReservedMaterialTarget(name->text)) {
    args.fail(name->loc, name->length, "OBJECT: '" + name->text + "' cannot name an object: " + toUpper(name->text) +
                                           " is reserved for the hands' " + toLowerWord(toUpper(name->text)) + " (MATERIAL " + toUpper(name->text) + ")");
    return;
  }
  const Token* source = args.word("object file or shape (SPHERE, BOX, CYLINDER, PLANE)");
  if (!args.ok()) return;
  ObjectDecl object;
  object.loc = args.command().name.loc;
  object.name = name->text;
  std::string shape = toUpper(source->text);
  if (!source->quoted && shape == "SPHERE") {
    object.shape = ObjectShape::Sphere;
    std::optional<double> r = args.number("sphere radius", 1e-6, 1e6);
    if (!r) return;
    object.radius = static_cast<float>(*r);
  } else if (!source->quoted && shape == "BOX") {
    object.shape = ObjectShape::Box;
    std::optional<double> x = args.number("box size x", 1e-6, 1e6);
    std::optional<double> y = args.number("box size y", 1e-6, 1e6);
    std::optional<double> z = args.number("box size z", 1e-6, 1e6);
    if (!args.ok()) return;
    object.size = Vec3f(static_cast<float>(*x), static_cast<float>(*y), static_cast<float>(*z));
  } else if (!source->quoted && shape == "CYLINDER") {
    object.shape = ObjectShape::Cylinder;
    std::optional<double> r = args.number("cylinder radius", 1e-6, 1e6);
    std::optional<double> h = r ? args.number("cylinder height", 1e-6, 1e6) : std::nullopt;
    if (!args.ok() || !h) return;
    object.radius = static_cast<float>(*r);
    object.height = static_cast<float>(*h);
  } else if (!source->quoted && shape == "PLANE") {
    object.shape = ObjectShape::Plane;
    object.size = Vec3f(20.0f);
    std::string next = args.peekUpper();
    if (!args.atEnd() && next != "AT" && next != "ROTATE" && next != "SCALE" && next != "COLOR") {
      std::optional<double> size = args.number("plane size", 1e-6, 1e6);
      if (!size) return;
      object.size = Vec3f(static_cast<float>(*size));
    }
  } else {
    object.shape = ObjectShape::File;
    std::filesystem::path file(source->text);
    object.file = file.is_absolute() ? file : scriptDir_ / file;
    object.fileLoc = source->loc;
    std::string extension = toUpper(file.extension().string());
    if (extension != ".GLB" && extension != ".GLTF") {
      static constexpr std::string_view kShapes[] = {"SPHERE", "BOX", "CYLINDER", "PLANE"};
      std::string hint = didYouMean(source->text, kShapes);
      args.fail(source->loc, source->length, "OBJECT: '" + source->text + "' is neither a .glb/.gltf file nor SPHERE, BOX, CYLINDER or PLANE" + hint);
      return;
    }
    std::error_code ec;
    if (!std::filesystem::is_regular_file(object.file, ec)) {
      args.fail(source->loc, source->length, "OBJECT: cannot find file '" + object.file.string() + "'");
      return;
    }
  }
  while (args.ok() && !args.atEnd()) {
    static constexpr std::string_view kOptions[] = {"AT", "ROTATE", "SCALE", "COLOR"};
    std::optional<std::string> option = args.choice("object option", kOptions);
    if (!option) return;
    if (*option == "AT") {
      if (auto v = args.vec3("position")) object.at = *v;
    } else if (*option == "ROTATE") {
      if (auto v = args.vec3("rotation (degrees)")) object.rotate = *v;
    } else if (*option == "SCALE") {
      if (auto s = args.number("scale", 1e-6, 1e6)) object.scale = static_cast<float>(*s);
    } else {
      if (auto c = args.color("object colour")) object.color = *c;
    }
  }
  if (!args.ok()) return;
  const auto [existing, added] = objectIndex_.try_emplace(toUpper(object.name), static_cast<int>(program_.objects.size()));
  if (!added) {
    if (existing->second >= 0) {
      const ObjectDecl& other = program_.objects[static_cast<std::size_t>(existing->second)];
      args.fail(name->loc, name->length, "OBJECT: an object named '" + object.name + "' already exists (line " + std::to_string(other.loc.line) + ")");
    }
    return;
  }
  program_.objects.push_back(std::move(object));
}

bool Resolver::isReservedMaterialTarget(std::string_view name) {
  std::string upper = toUpper(name);
  return std::find(std::begin(kMaterialTargets), std::end(kMaterialTargets), upper) != std::end(kMaterialTargets);
}

// MATERIAL object|SKIN|NAILS setting...: BASECOLOR r g b, METALLIC m, ROUGHNESS r, WRAP w,
// SUBSURFACE r g b, TEXTURE file, NORMALMAP file, NORMALSCALE s, ALPHACUTOFF c
void Resolver::material(ArgReader& args) {
  const Token* name = args.word("object name (or SKIN or NAILS)");
  if (!name) return;
  MaterialDecl decl;
  decl.object = name->text;
  const std::string upper = toUpper(name->text);
  decl.target = upper == "SKIN" ? MaterialTarget::Skin : upper == "NAILS" ? MaterialTarget::Nails : MaterialTarget::Object;
  decl.loc = args.command().name.loc;
  if (args.atEnd()) {
    args.fail(args.command().endLoc, 1,
              "MATERIAL: missing a setting (BASECOLOR, METALLIC, ROUGHNESS, WRAP, SUBSURFACE, TEXTURE, NORMALMAP, NORMALSCALE or ALPHACUTOFF)");
    return;
  }
  while (args.ok() && !args.atEnd()) {
    static constexpr std::string_view kSettings[] = {"BASECOLOR", "METALLIC", "ROUGHNESS", "WRAP", "SUBSURFACE",
                                                     "TEXTURE", "NORMALMAP", "NORMALSCALE", "ALPHACUTOFF"};
    std::optional<std::string> setting = args.choice("material setting", kSettings);
    if (!setting) return;
    if (*setting == "BASECOLOR") {
      if (auto c = args.color("base colour")) decl.baseColor = *c;
    } else if (*setting == "METALLIC") {
      if (auto v = args.number("metallic", 0, 1)) decl.metallic = static_cast<float>(*v);
    } else if (*setting == "ROUGHNESS") {
      if (auto v = args.number("roughness", 0, 1)) decl.roughness = static_cast<float>(*v);
    } else if (*setting == "WRAP") {
      if (auto v = args.number("wrap", 0, 1)) decl.wrap = static_cast<float>(*v);
    } else if (*setting == "SUBSURFACE") {
      if (auto c = args.color("subsurface colour")) decl.subsurfaceColor = *c;
    } else if (*setting == "TEXTURE" || *setting == "NORMALMAP") {
      const bool texture = *setting == "TEXTURE";
      const Token* fileToken = args.word(texture ? "texture file" : "normal map file");
      if (!fileToken) return;
      std::optional<std::filesystem::path> file = existingFile(args, *fileToken);
      if (!file) return;
      (texture ? decl.texture : decl.normalMap) = *file;
      (texture ? decl.textureLoc : decl.normalMapLoc) = fileToken->loc;
    } else if (*setting == "NORMALSCALE") {
      if (auto v = args.number("normal scale", 0, 10)) decl.normalScale = static_cast<float>(*v);
    } else if (auto v = args.number("alpha cutoff", 0, 1)) {
      decl.alphaCutoff = static_cast<float>(*v);
    }
  }
  if (!args.ok()) return;
  if (decl.target == MaterialTarget::Object)
    pendingObjectRefs_.push_back({name->loc, name->length, name->text, args.command().expansion, true});
  program_.materials.push_back(decl);
}

}  // namespace hf::script
