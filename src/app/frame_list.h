// Frame lists for --frames: "12", "1-100", "1-100x2" (every second frame), and comma lists of
// those ("1-10,20,30-40x5"). Frames come out ascending with duplicates removed.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hf::app {

// nullopt with `error` set (naming the offending part) when the list is malformed.
std::optional<std::vector<int>> parseFrameList(std::string_view spec, std::string* error);

// `count` frames of `frames` spread evenly from the first to the last, both included (all of
// them when there are no more than `count`). For a quick look at a shot, and for golden tests.
std::vector<int> spreadFrames(const std::vector<int>& frames, int count);

// Ascending frames as a list parseFrameList reads back: runs of consecutive frames as ranges,
// "1-3,5,8-9"; "" for none.
std::string formatFrameList(const std::vector<int>& frames);

}  // namespace hf::app
