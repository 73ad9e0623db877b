// Samples per second through bridges, electronics and decoding (ideal saturated films, one grain
// per element), against the decoding alone (atan2 + unwrap) in the same run.
#include <benchmark/benchmark.h>

#include <cmath>

#include "xmrsim/sensor/bridge.h"
#include "xmrsim/sensor/decoder.h"
#include "xmrsim/sensor/electronics.h"

namespace {

using namespace xmr::sensor;

void BM_BridgeChain(benchmark::State& state) {
  BridgeOptions bo;
  bo.kind = state.range(0) == 0 ? BridgeKind::kAmr : BridgeKind::kTmr;
  const Bridges bridges(bo);
  ElectronicsOptions eo;
  eo.noise_density_V_per_sqrtHz = 50e-9;
  Electronics el(eo);
  PositionDecoder dec(2e-3);
  dec.Reset(0.0);
  std::vector<FilmState> films(8, SaturatedFilm(0));
  const std::vector<Eigen::Vector2d> fields(8, Eigen::Vector2d(3000, 0));
  double th = 0;
  for (auto _ : state) {
    th += 1e-3;
    for (auto& f : films) f.m[0] = Eigen::Vector3d(std::cos(th), std::sin(th), 0);
    const Eigen::Vector2d v = el.Process(bridges.Output(films, fields));
    benchmark::DoNotOptimize(dec.Update(std::atan2(v.y(), v.x())));
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_DecodeOnly(benchmark::State& state) {
  PositionDecoder dec(2e-3);
  dec.Reset(0.0);
  double th = 0;
  for (auto _ : state) {
    th += 1e-3;
    benchmark::DoNotOptimize(dec.Update(std::atan2(std::sin(th), std::cos(th))));
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK(BM_DecodeOnly);
BENCHMARK(BM_BridgeChain)->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
