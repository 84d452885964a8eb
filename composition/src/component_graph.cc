#include "component_graph.h"

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/graphviz.hpp>
#include <boost/property_map/property_map.hpp>

#include <algorithm>
#include <exception>
#include <functional>
#include <map>
#include <queue>
#include <utility>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

// Vertex i is the i-th component added; an edge runs dependency -> dependent.
using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::bidirectionalS>;
using Vertex = boost::graph_traits<Graph>::vertex_descriptor;

struct Component {
  std::string name;
  std::vector<std::string> dependencies;
  ComponentGraph::Action start;
  ComponentGraph::Action stop;
};

std::string Quoted(const std::string& name) { return "'" + name + "'"; }

std::string DescribeException(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "unknown exception";
  }
}

}  // namespace

struct ComponentGraph::Impl {
  FailureCallback on_stop_failure;
  std::vector<Component> components;
  std::map<std::string, std::size_t> index_of;
  // Indices of the started components, in start order.
  std::vector<std::size_t> started;

  // The boost graph of the current components.
  // @throws InvalidArgument on an unknown dependency.
  Graph BuildGraph() const {
    Graph graph(components.size());
    for (std::size_t i = 0; i < components.size(); ++i) {
      for (const std::string& dependency : components[i].dependencies) {
        const auto found = index_of.find(dependency);
        if (found == index_of.end()) {
          throw InvalidArgument("component " + Quoted(components[i].name) +
                                " depends on " + Quoted(dependency) +
                                ", which was never added");
        }
        boost::add_edge(found->second, i, graph);
      }
    }
    return graph;
  }

  // Kahn's algorithm with the ready set ordered by insertion index, which
  // makes the order a function of the Add calls alone.
  std::vector<std::size_t> Order() const {
    const Graph graph = BuildGraph();
    const std::size_t n = components.size();
    std::vector<std::size_t> waiting_on(n);
    std::priority_queue<std::size_t, std::vector<std::size_t>, std::greater<>> ready;
    for (std::size_t v = 0; v < n; ++v) {
      waiting_on[v] = boost::in_degree(v, graph);
      if (waiting_on[v] == 0) ready.push(v);
    }
    std::vector<std::size_t> order;
    order.reserve(n);
    while (!ready.empty()) {
      const std::size_t v = ready.top();
      ready.pop();
      order.push_back(v);
      for (const auto edge : boost::make_iterator_range(boost::out_edges(v, graph))) {
        const Vertex dependent = boost::target(edge, graph);
        if (--waiting_on[dependent] == 0) ready.push(dependent);
      }
    }
    if (order.size() != n) throw InvalidArgument(DescribeCycle(order));
    return order;
  }

  // Every component left out of a stalled order waits on another one left
  // out, so following unplaced dependencies from the first of them must come
  // back to a component already visited: that loop is a cycle.
  std::string DescribeCycle(const std::vector<std::size_t>& placed) const {
    std::vector<bool> is_placed(components.size(), false);
    for (std::size_t v : placed) is_placed[v] = true;
    std::size_t current = 0;
    while (is_placed[current]) ++current;
    std::vector<std::size_t> path;
    std::vector<int> position(components.size(), -1);
    while (position[current] < 0) {
      position[current] = static_cast<int>(path.size());
      path.push_back(current);
      for (const std::string& dependency : components[current].dependencies) {
        const std::size_t d = index_of.at(dependency);
        if (!is_placed[d]) {
          current = d;
          break;
        }
      }
    }
    std::string cycle;
    for (std::size_t i = static_cast<std::size_t>(position[current]); i < path.size(); ++i) {
      cycle += Quoted(components[path[i]].name) + " -> ";
    }
    cycle += Quoted(components[current].name);
    return "components depend on each other in a cycle (each needs the next): " + cycle;
  }

  std::vector<ComponentFailure> StopStarted() noexcept {
    std::vector<ComponentFailure> failures;
    while (!started.empty()) {
      const Component& component = components[started.back()];
      started.pop_back();
      if (!component.stop) continue;
      try {
        component.stop();
      } catch (...) {
        try {
          failures.push_back({component.name, DescribeException(std::current_exception())});
          if (on_stop_failure) on_stop_failure(failures.back());
        } catch (...) {
          // Out of memory or a throwing callback: keep stopping the rest.
        }
      }
    }
    return failures;
  }
};

ComponentGraph::ComponentGraph(FailureCallback on_stop_failure)
    : impl_(std::make_unique<Impl>()) {
  impl_->on_stop_failure = std::move(on_stop_failure);
}

ComponentGraph::~ComponentGraph() { impl_->StopStarted(); }

void ComponentGraph::Add(std::string name, std::vector<std::string> dependencies, Action start,
                         Action stop) {
  if (name.empty()) throw InvalidArgument("a component needs a non-empty name");
  if (!impl_->started.empty()) {
    throw InvalidArgument("cannot add component " + Quoted(name) +
                          " while the graph is started; call StopAll first");
  }
  if (impl_->index_of.count(name) != 0) {
    throw InvalidArgument("component " + Quoted(name) + " was already added");
  }
  for (std::size_t i = 0; i < dependencies.size(); ++i) {
    if (std::find(dependencies.begin(), dependencies.begin() + i, dependencies[i]) !=
        dependencies.begin() + i) {
      throw InvalidArgument("component " + Quoted(name) + " lists dependency " +
                            Quoted(dependencies[i]) + " twice");
    }
  }
  impl_->index_of.emplace(name, impl_->components.size());
  impl_->components.push_back(
      {std::move(name), std::move(dependencies), std::move(start), std::move(stop)});
}

std::vector<std::string> ComponentGraph::StartOrder() const {
  std::vector<std::string> names;
  for (std::size_t v : impl_->Order()) names.push_back(impl_->components[v].name);
  return names;
}

void ComponentGraph::StartAll() {
  if (!impl_->started.empty()) {
    throw InvalidArgument("StartAll called on a started component graph; call StopAll first");
  }
  const std::vector<std::size_t> order = impl_->Order();
  impl_->started.reserve(order.size());
  for (std::size_t v : order) {
    const Component& component = impl_->components[v];
    try {
      if (component.start) component.start();
    } catch (...) {
      impl_->StopStarted();
      throw;
    }
    impl_->started.push_back(v);
  }
}

std::vector<ComponentFailure> ComponentGraph::StopAll() noexcept { return impl_->StopStarted(); }

namespace {

// Written right after "digraph G {", where DOT allows comments and graph
// attributes.
struct DotHeader {
  void operator()(std::ostream& out) const {
    out << "// bopt-gmm components; an edge runs from a dependency to the component that "
           "needs it,\n// so components start along the edges and stop against them.\n"
        << "rankdir=LR;\n";
  }
};

}  // namespace

void ComponentGraph::WriteDot(std::ostream& out) const {
  const Graph graph = impl_->BuildGraph();
  std::vector<std::string> names;
  names.reserve(impl_->components.size());
  for (const Component& component : impl_->components) names.push_back(component.name);
  const auto labels =
      boost::make_iterator_property_map(names.begin(), boost::get(boost::vertex_index, graph));
  boost::write_graphviz(out, graph, boost::make_label_writer(labels), boost::default_writer(),
                        DotHeader());
}

std::size_t ComponentGraph::size() const { return impl_->components.size(); }

std::vector<std::string> ComponentGraph::Started() const {
  std::vector<std::string> names;
  for (std::size_t v : impl_->started) names.push_back(impl_->components[v].name);
  return names;
}

}  // namespace boptgmm
