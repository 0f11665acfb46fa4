#include "lanes.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace ldem {
namespace {

#if defined(__x86_64__) || defined(__i386__)
LaneSet detect_lane_set() {
  const bool avx512 = __builtin_cpu_supports("avx512f") != 0;
  const bool avx = __builtin_cpu_supports("avx") != 0;
  const char* forced = std::getenv("LDEM_LANES");
  if (forced == nullptr || *forced == '\0') {
    return avx512 ? LaneSet::avx512 : avx ? LaneSet::avx : LaneSet::sse2;
  }
  const std::string name = forced;
  if (name == "sse2") return LaneSet::sse2;
  if (name == "avx" && avx) return LaneSet::avx;
  if (name == "avx512" && avx512) return LaneSet::avx512;
  if (name == "avx" || name == "avx512") {
    throw std::invalid_argument("environment variable LDEM_LANES = " + name +
                                ": this CPU does not have " + (name == "avx" ? "AVX" : "AVX-512F"));
  }
  throw std::invalid_argument("environment variable LDEM_LANES = " + name +
                              ": expected sse2, avx or avx512 (the lane width of the vector loops: "
                              "particle bonds, bar lanes, the critical step's product; unset, the "
                              "widest this CPU has)");
}
#else
LaneSet detect_lane_set() {
  // Off x86 there is one lane set, the 2-lane one: LDEM_LANES may only name it.
  const char* forced = std::getenv("LDEM_LANES");
  if (forced != nullptr && *forced != '\0' && std::string(forced) != "sse2") {
    throw std::invalid_argument(std::string("environment variable LDEM_LANES = ") + forced +
                                ": this build has only the 2-lane loops (sse2)");
  }
  return LaneSet::sse2;
}
#endif

}  // namespace

LaneSet lane_set() {
  static const LaneSet set = detect_lane_set();
  return set;
}

void check_lane_override() {
  lane_set();
}

}  // namespace ldem
