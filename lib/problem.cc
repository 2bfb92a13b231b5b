#include "lib/problem.h"

namespace boundcheck {

const char* ToString(DisturbanceLaw law) {
  switch (law) {
    case DisturbanceLaw::kGaussian: return "gaussian";
    case DisturbanceLaw::kStudentT: return "student-t";
  }
  return "?";
}

const char* ToString(ExcitationLaw law) {
  switch (law) {
    case ExcitationLaw::kUniformBall: return "uniform-ball";
  }
  return "?";
}

}  // namespace boundcheck
