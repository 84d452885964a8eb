// ComponentGraph: deterministic start order, reverse stops, unwinding, cycles, DOT.

#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/domain/errors.h"
#include "component_graph.h"

namespace boptgmm {
namespace {

using Names = std::vector<std::string>;

// Adds a component that records its start and stop in `log`.
void AddLogged(ComponentGraph& graph, const std::string& name, Names dependencies, Names& log) {
  graph.Add(
      name, std::move(dependencies), [&log, name] { log.push_back("start " + name); },
      [&log, name] { log.push_back("stop " + name); });
}

TEST_CASE("Components start after their dependencies, ties in insertion order",
          "[composition][component_graph]") {
  ComponentGraph graph;
  Names log;
  // Added out of dependency order on purpose: dependencies may come later.
  AddLogged(graph, "optimiser", {"store", "task"}, log);
  AddLogged(graph, "logger", {}, log);
  AddLogged(graph, "task", {"logger"}, log);
  AddLogged(graph, "store", {"logger"}, log);
  AddLogged(graph, "signals", {}, log);
  AddLogged(graph, "progress", {"logger"}, log);
  // Ready at first: logger (index 1) and signals (4); logger goes. Then task
  // (2), store (3) and progress (5) are ready too and the lowest index goes
  // each time: task, store, which makes optimiser (0) ready and first in line.
  const Names expected = {"logger", "task", "store", "optimiser", "signals", "progress"};
  CHECK(graph.StartOrder() == expected);
  CHECK(graph.size() == 6);

  graph.StartAll();
  CHECK(graph.Started() == expected);
  CHECK(graph.StopAll().empty());
  CHECK(graph.Started().empty());
  CHECK(log == Names{"start logger", "start task", "start store", "start optimiser",
                     "start signals", "start progress", "stop progress", "stop signals",
                     "stop optimiser", "stop store", "stop task", "stop logger"});

  // Without dependencies the order is the insertion order.
  ComponentGraph flat;
  for (const char* name : {"c", "a", "b"}) flat.Add(name, {});
  CHECK(flat.StartOrder() == Names{"c", "a", "b"});
}

TEST_CASE("The destructor stops what is started, in reverse", "[composition][component_graph]") {
  Names log;
  {
    ComponentGraph graph;
    AddLogged(graph, "db", {}, log);
    AddLogged(graph, "run", {"db"}, log);
    graph.StartAll();
  }
  CHECK(log == Names{"start db", "start run", "stop run", "stop db"});
}

TEST_CASE("A failing start stops the started ones in reverse and rethrows",
          "[composition][component_graph]") {
  Names log;
  ComponentGraph graph;
  AddLogged(graph, "a", {}, log);
  AddLogged(graph, "b", {"a"}, log);
  graph.Add(
      "robot", {"b"}, [] { throw std::runtime_error("robot not reachable at 10.0.0.2"); },
      [&log] { log.push_back("stop robot"); });
  AddLogged(graph, "d", {"robot"}, log);
  CHECK_THROWS_WITH(graph.StartAll(), "robot not reachable at 10.0.0.2");
  // The failed component itself is not stopped; d never started.
  CHECK(log == Names{"start a", "start b", "stop b", "stop a"});
  CHECK(graph.Started().empty());
}

TEST_CASE("Stop failures are collected and do not keep the rest from stopping",
          "[composition][component_graph]") {
  Names log;
  std::vector<ComponentFailure> reported;
  ComponentGraph graph([&reported](const ComponentFailure& f) { reported.push_back(f); });
  AddLogged(graph, "a", {}, log);
  graph.Add("b", {"a"}, {}, [] { throw std::runtime_error("flush failed"); });
  graph.Add("c", {"b"}, {}, [] { throw 42; });
  AddLogged(graph, "d", {"c"}, log);
  graph.StartAll();
  const std::vector<ComponentFailure> failures = graph.StopAll();
  REQUIRE(failures.size() == 2);
  CHECK(failures[0].component == "c");
  CHECK(failures[0].message == "unknown exception");
  CHECK(failures[1].component == "b");
  CHECK(failures[1].message == "flush failed");
  CHECK(log == Names{"start a", "start d", "stop d", "stop a"});
  REQUIRE(reported.size() == 2);
  CHECK(reported[1].component == "b");
  // Stopped, so it may start again.
  graph.StartAll();
  CHECK(graph.Started().size() == 4);
}

TEST_CASE("Cycles and unknown dependencies are refused with the names involved",
          "[composition][component_graph]") {
  ComponentGraph graph;
  graph.Add("logger", {});
  graph.Add("store", {"logger", "optimiser"});
  graph.Add("task", {"store"});
  graph.Add("optimiser", {"task"});
  graph.Add("report", {"store"});
  CHECK_THROWS_AS(graph.StartOrder(), InvalidArgument);
  CHECK_THROWS_WITH(graph.StartAll(),
                    "components depend on each other in a cycle (each needs the next): "
                    "'store' -> 'optimiser' -> 'task' -> 'store'");
  CHECK(graph.Started().empty());

  ComponentGraph self;
  self.Add("a", {"a"});
  CHECK_THROWS_WITH(self.StartOrder(), Catch::Contains("'a' -> 'a'"));

  ComponentGraph unknown;
  unknown.Add("run", {"db"});
  CHECK_THROWS_WITH(unknown.StartOrder(),
                    "component 'run' depends on 'db', which was never added");
  std::ostringstream dot;
  CHECK_THROWS_AS(unknown.WriteDot(dot), InvalidArgument);
}

TEST_CASE("Add refuses duplicates and changes while started", "[composition][component_graph]") {
  ComponentGraph graph;
  graph.Add("a", {});
  CHECK_THROWS_WITH(graph.Add("a", {}), "component 'a' was already added");
  CHECK_THROWS_AS(graph.Add("", {}), InvalidArgument);
  CHECK_THROWS_WITH(graph.Add("b", {"a", "a"}), "component 'b' lists dependency 'a' twice");
  graph.StartAll();
  CHECK_THROWS_AS(graph.Add("c", {"a"}), InvalidArgument);
  CHECK_THROWS_AS(graph.StartAll(), InvalidArgument);
  CHECK(graph.size() == 1);
}

TEST_CASE("DOT output has every component and every dependency edge",
          "[composition][component_graph]") {
  ComponentGraph graph;
  graph.Add("logger", {});
  graph.Add("trial-store", {"logger"});
  graph.Add("task", {"logger"});
  graph.Add("optimise", {"trial-store", "task"});
  std::ostringstream out;
  graph.WriteDot(out);
  CHECK(out.str() ==
        "digraph G {\n"
        "// bopt-gmm components; an edge runs from a dependency to the component that needs "
        "it,\n// so components start along the edges and stop against them.\n"
        "rankdir=LR;\n"
        "0[label=logger];\n"
        "1[label=\"trial-store\"];\n"
        "2[label=task];\n"
        "3[label=optimise];\n"
        "0->1 ;\n"
        "0->2 ;\n"
        "1->3 ;\n"
        "2->3 ;\n"
        "}\n");
}

}  // namespace
}  // namespace boptgmm
