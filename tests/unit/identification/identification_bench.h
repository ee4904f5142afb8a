// The bench the Identification* tests share (test_identification.cpp): the configuration with
// the designed excitation, and the fit of its 62 s clean run, each made once per process.
#pragma once

#include "config/config.h"
#include "identification/fit.h"

namespace armctl {
namespace identification_test {

const Config& designed_config();
const FitResult& designed_fit();

}  // namespace identification_test
}  // namespace armctl
