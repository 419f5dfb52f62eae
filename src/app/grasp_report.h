// Internal to src/app: check --contacts' grasps. Per held object (an OBJECTS interval of the shot's
// program, or a hold a GRASP command wrote there), the holding hand's contacts on the object, one
// per phalanx and the palm (grasp/grasp_contacts.h), and their force-closure quality
// (grasp/grasp_quality.h), as text (per grasp, at the frame its hold starts) or JSON (per frame).
#pragma once

#include "app/commands.h"
#include "grasp/grasp_contacts.h"
#include "grasp/grasp_quality.h"
#include "shot/shot.h"

#include <string>
#include <vector>

namespace hf::app {

// One held object's grasp at one frame.
struct GraspMeasure {
  std::size_t hold = 0;                     // index into the shot's program().attachments
  bool handPosed = false;                   // false: the holding hand is missing or not posed
  std::vector<grasp::HandContact> contacts; // in part order
  grasp::WrenchReference reference;         // the object's centre of mass and largest radius, where the frame put it
  grasp::GraspQuality quality;
  std::string digitsWithoutContact;         // "RING, PINKY"; empty when every digit touches
};

class GraspReport {
 public:
  explicit GraspReport(const shot::Shot& shot);
  // Whether the shot holds anything at all.
  bool empty() const { return shot_.program().attachments.empty(); }
  // After shot.prepareFrame(frame): the grasp of hold `hold` as the frame left the hand and object.
  GraspMeasure measure(std::size_t hold) const;
  // The holds whose interval contains the time of `frame`.
  std::vector<std::size_t> activeAt(int frame) const;
  // The frame a hold starts at (its start time rounded to the nearest frame, within the shot).
  int startFrame(std::size_t hold) const;

 private:
  const shot::Shot& shot_;
  grasp::HandParts parts_[2];  // per script::Side, empty for a side without a hand
};

// The text section of check --contacts: per hold, at its start frame (prepared here), the contacts,
// the quality, and a warning line when it is not force closure; a line when nothing is held.
// Returns how many grasps are not force closure.
int printGrasps(shot::Shot& shot);

// check --contacts --format json: the document on stdout alone (docs/cli.md). Exit 0.
int reportContactsJson(shot::Shot& shot, const CheckOptions& options);

}  // namespace hf::app
