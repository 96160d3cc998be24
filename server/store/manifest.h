// The human-readable manifest.txt stored beside each model.pb: what a person
// running `cat` on the store needs to know about a version (kind, when it was
// made, from which data, with which hyper-parameters, how well it did). The
// server never reads it back; model.pb is the source of truth.
#pragma once

#include <string>

#include "percept/v1/model.pb.h"

namespace percept::server {

std::string FormatManifest(const v1::Model& model);

}  // namespace percept::server
