// How the CLI prints server objects: aligned text for people, JSON (proto3
// JSON mapping, snake_case field names, defaults included) for scripts.
#pragma once

#include <string>
#include <vector>

#include <google/protobuf/message.h>
#include <google/protobuf/timestamp.pb.h>

#include "percept/v1/perception.pb.h"

namespace percept::cli {

std::string ToJson(const google::protobuf::Message& message);

// "2024-05-01 12:00:03" in local time; "-" when unset.
std::string FormatTime(const google::protobuf::Timestamp& time);

// One row per model version: name, version, kind, state, classes, created.
std::string ModelTable(const std::vector<v1::ModelInfo>& models);
// Every field of one version, one per line.
std::string ModelDetails(const v1::ModelInfo& info);

std::string JobTable(const std::vector<v1::Job>& jobs);
std::string JobDetails(const v1::Job& job);

}  // namespace percept::cli
