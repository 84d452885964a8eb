#pragma once
/// @file
/// Starts a program's components in dependency order and stops them in
/// reverse, so a database is open before the run that writes to it and
/// closed after it.

#include <cstddef>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

namespace boptgmm {

/// A stop action that threw, with the component it belongs to.
struct ComponentFailure {
  std::string component;
  std::string message;
};

/// Named components with dependencies, each with optional start and stop
/// actions. Dependencies may name components added later; they are checked
/// when an order is needed.
///
/// Start order: a component starts after all its dependencies; among the
/// components whose dependencies have all started, the one added first goes
/// first. So the order depends only on the calls to Add, never on hashing or
/// addresses, and with no dependencies it is the insertion order.
///
/// Stop order: exactly the reverse of the components actually started. A stop
/// that throws does not keep the others from stopping; its failure is
/// returned by StopAll and passed to the failure callback.
///
/// Single-threaded. Not copyable or movable (the actions usually capture
/// references to objects owned next to the graph).
class ComponentGraph {
 public:
  using Action = std::function<void()>;
  using FailureCallback = std::function<void(const ComponentFailure&)>;

  /// @param on_stop_failure called for every stop action that throws,
  ///        including those run while unwinding a failed StartAll and by the
  ///        destructor (where nothing could be returned). May be empty.
  explicit ComponentGraph(FailureCallback on_stop_failure = {});
  /// Stops whatever is still started (StopAll).
  ~ComponentGraph();
  ComponentGraph(const ComponentGraph&) = delete;
  ComponentGraph& operator=(const ComponentGraph&) = delete;
  ComponentGraph(ComponentGraph&&) = delete;
  ComponentGraph& operator=(ComponentGraph&&) = delete;

  /// Adds a component. Empty actions do nothing.
  /// @throws InvalidArgument if `name` is empty or already added, a
  ///         dependency is listed twice, or the graph has been started.
  void Add(std::string name, std::vector<std::string> dependencies, Action start = {},
           Action stop = {});

  /// The names in start order (see the class comment).
  /// @throws InvalidArgument on a dependency that names no component, or on
  ///         a cycle; the message names the components around the cycle.
  std::vector<std::string> StartOrder() const;

  /// Runs the start actions in StartOrder. If one throws, the components
  /// already started are stopped in reverse and the exception is rethrown.
  /// @throws InvalidArgument as StartOrder, or if already started; whatever a
  ///         start action throws.
  void StartAll();

  /// Runs the stop actions of the started components in reverse start order
  /// and returns the ones that threw. Afterwards nothing is started and the
  /// graph may be started again.
  std::vector<ComponentFailure> StopAll() noexcept;

  /// Writes the graph as Graphviz DOT: one node per component labelled with
  /// its name, one edge from each dependency to the component that needs it
  /// (so edges point along the start order).
  /// @throws InvalidArgument on a dependency that names no component.
  void WriteDot(std::ostream& out) const;

  std::size_t size() const;
  /// Names of the components currently started, in start order.
  std::vector<std::string> Started() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace boptgmm
