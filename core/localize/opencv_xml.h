// OpenCV cascade files: our cascades written in OpenCV's cascade XML (the
// format opencv_traincascade writes: stageType BOOST, featureType HAAR,
// trees as internalNodes "left right feature threshold" and leafValues),
// so cv::CascadeClassifier runs them; and OpenCV Haar cascades read into a
// Cascade, in that format or the old one (haartraining: <size>, stages of
// <trees> whose nodes carry their feature, threshold and left/right
// values or nodes; stage trees with <parent>/<next> are read as the
// linear cascade of their stages in file order, as cv::CascadeClassifier
// converts them).
//
// Stage thresholds: cv::CascadeClassifier subtracts 1e-5 from every stage
// threshold it reads; the writer adds it and the reader subtracts it, so a
// cascade evaluates the same in both detectors.
#pragma once

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/localize/cascade.h"

namespace percept::localize {

absl::Status WriteOpenCvCascade(const Cascade& cascade, const std::string& path);
// The XML text (what WriteOpenCvCascade writes).
absl::StatusOr<std::string> OpenCvCascadeXml(const Cascade& cascade);

// INVALID_ARGUMENT naming what is wrong for a malformed file (not XML,
// neither format, missing or bad fields, indices out of range), NOT_FOUND
// for a missing file.
absl::StatusOr<Cascade> ReadOpenCvCascade(const std::string& path);
absl::StatusOr<Cascade> ParseOpenCvCascade(const std::string& xml);

}  // namespace percept::localize
