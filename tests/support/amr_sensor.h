#pragma once
// The typical AMR sensor on the paper's 2 mm pole scale, shared by tests and benchmarks: the
// scale, read head, film and bridges of the built-in amr_default scenario (one definition:
// sim::DefaultScenario, which scenarios/amr_default.yaml reproduces).

#include "xmrsim/scale/multipole_scale.h"
#include "xmrsim/scale/read_head.h"
#include "xmrsim/sensor/bridge.h"
#include "xmrsim/sensor/stoner_wohlfarth.h"
#include "xmrsim/sim/scenario.h"

namespace xmr::testing {

struct AmrSensor {
  scale::MultipoleScaleOptions scale;  // 2 mm poles, Br 0.25 T
  scale::ReadHeadOptions head;         // at 1.3 mm
  sensor::FilmOptions film;            // permalloy strips, the edge-domain quadrature
  sensor::BridgeOptions bridge;        // two AMR Wheatstone bridges
};

inline AmrSensor TypicalAmrSensor() {
  const sim::Scenario s = sim::DefaultScenario();
  sensor::BridgeOptions b = s.bridge;
  b.kind = sensor::BridgeKind::kAmr;
  return {s.scale, s.head, s.film, b};
}

}  // namespace xmr::testing
