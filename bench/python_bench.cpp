// The Python package's vectorised calls, measured from an embedded
// interpreter as a Python user calls them: rowpilot.ik and rowpilot.fk over
// 10^6 rows (target: ik well under a second), and Trajectory.to_numpy of the
// vineyard's plan.

#include <benchmark/benchmark.h>
#include <pybind11/embed.h>

namespace py = pybind11;

namespace {

// One interpreter for the run, the package from the build tree.
py::module_& rowpilot() {
  static py::scoped_interpreter interpreter;
  static py::module_ module = [] {
    py::module_::import("sys").attr("path").attr("insert")(0, ROWPILOT_PYTHON_DIR);
    return py::module_::import("rowpilot");
  }();
  return module;
}

py::object vehicle() { return rowpilot().attr("Vehicle").attr("load")(ROWPILOT_SOURCE_DIR "/examples/vehicles/paper_prototype.yaml"); }

// n random twists in the robot's working range (vx, vy in m/s, omega in rad/s).
py::object twists(py::ssize_t n) {
  py::module_ np = py::module_::import("numpy");
  py::object rng = np.attr("random").attr("default_rng")(1);
  return np.attr("column_stack")(
      py::make_tuple(rng.attr("uniform")(-1.0, 1.0, n), rng.attr("uniform")(-0.3, 0.3, n), rng.attr("uniform")(-1.0, 1.0, n)));
}

void BM_PythonIk(benchmark::State& state) {
  const py::object v = vehicle(), t = twists(state.range(0));
  const py::object ik = rowpilot().attr("ik");
  for (auto _ : state) {
    py::object r = ik(v, t);
    benchmark::DoNotOptimize(r.ptr());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_PythonIk)->Arg(1000000)->Unit(benchmark::kMillisecond);

void BM_PythonFk(benchmark::State& state) {
  const py::object v = vehicle();
  const py::tuple wheels = rowpilot().attr("ik")(v, twists(state.range(0)));
  const py::object fk = rowpilot().attr("fk");
  for (auto _ : state) {
    py::object r = fk(v, wheels[0], wheels[1]);
    benchmark::DoNotOptimize(r.ptr());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_PythonFk)->Arg(1000000)->Unit(benchmark::kMillisecond);

void BM_PythonVineyardToNumpy(benchmark::State& state) {
  const py::object v = vehicle();
  const py::object field = rowpilot().attr("Field").attr("load")(ROWPILOT_SOURCE_DIR "/examples/fields/jojos_vineyard.geojson", v);
  py::dict options;
  options["max_reverse_m"] = 3.0;
  const py::object plan = rowpilot().attr("plan")(field, **options);
  for (auto _ : state) {
    py::object a = plan.attr("to_numpy")();
    benchmark::DoNotOptimize(a.ptr());
  }
  state.counters["samples"] = static_cast<double>(py::len(plan));
}
BENCHMARK(BM_PythonVineyardToNumpy)->Unit(benchmark::kMillisecond);

}  // namespace
