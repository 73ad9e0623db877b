// Field points per second: the 2D Fourier series against the strip superposition and the 3D
// cuboid chain, all on the same 1024 points over two poles of the typical AMR sensor's scale
// (tests/support/ amr_sensor.h: p = 2 mm at 1.3 mm).
#include <benchmark/benchmark.h>

#include "tests/support/amr_sensor.h"
#include "xmrsim/scale/cuboid_scale.h"
#include "xmrsim/scale/multipole_scale.h"

namespace {

using namespace xmr::scale;

Points Row() {  // over two poles at the typical AMR sensor's distance
  const auto sensor = xmr::testing::TypicalAmrSensor();
  const double p = sensor.scale.pole_length_m, z = sensor.head.distance_m;
  Points r(3, 1024);
  for (int i = 0; i < 1024; ++i) r.col(i) << -p + 2 * p * i / 1023.0, 0.0, z;
  return r;
}

void Run(benchmark::State& state, const FieldSource& f) {
  const Points r = Row();
  Points h(3, r.cols());
  for (auto _ : state) {
    f.Field(r, h);
    benchmark::DoNotOptimize(h.data());
  }
  state.counters["points_per_s"] = benchmark::Counter(
      static_cast<double>(r.cols() * state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Series(benchmark::State& state) { Run(state, MultipoleSeries(MultipoleScaleOptions{})); }
void BM_Strips(benchmark::State& state) {
  const MultipoleScaleOptions o;
  Run(state, StripScale(o, MakePoleLayout(o, static_cast<int>(state.range(0)))));
}
void BM_Cuboids(benchmark::State& state) {
  const MultipoleScaleOptions o;
  Run(state, CuboidScale(o, MakePoleLayout(o, static_cast<int>(state.range(0))), 5e-3));
}

BENCHMARK(BM_Series);
BENCHMARK(BM_Strips)->Arg(21)->Arg(201);
BENCHMARK(BM_Cuboids)->Arg(21)->Arg(201);

}  // namespace

BENCHMARK_MAIN();
