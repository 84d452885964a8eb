#include "boptgmm/domain/optimizer/random_forest.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>
#include <utility>  // index_sequence

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

// SMAC's VERY_SMALL_NUMBER: the log_y offset and the variance floor.
constexpr double kVerySmall = 1e-10;

// Widest batch of trees PredictPoint walks together.
constexpr int kMaxBatch = 16;

// Relative margin by which a split's gain must beat the best so far.
constexpr double kTieTolerance = 1e-10;

// One tree node, 16 bytes. The right child is always left + 1. A leaf points
// to itself with an infinite threshold, so a walk can take a fixed number of
// steps without asking whether it has arrived.
struct ForestNode {
  double threshold = std::numeric_limits<double>::infinity();
  int feature = 0;
  int left = 0;
};

// ln(e^a + e^b) without overflow.
double LogAddExp(double a, double b) {
  const double hi = std::max(a, b);
  const double lo = std::min(a, b);
  return hi + std::log1p(std::exp(lo - hi));
}

// A split threshold strictly between lo < hi, so that lo goes left and hi
// goes right even when the midpoint rounds onto hi.
double Midpoint(double lo, double hi) {
  const double mid = lo + 0.5 * (hi - lo);
  return mid < hi ? mid : lo;
}

// Sorts sample indices by (value, index) with a stable LSD radix sort on
// order-preserving 64-bit keys (digits shared by all keys are skipped): it
// cut the presort, which runs D times a fit, from ~15 % of a fit at
// N = 200, D = 50 with std::sort to ~5 %.
class RadixSorter {
 public:
  explicit RadixSorter(int n) : a_(n), b_(n) {}

  // order[0..n) = indices of values[0..n) sorted by (value, index).
  void Sort(const double* values, int* order) {
    const int n = static_cast<int>(a_.size());
    std::array<std::array<int, 256>, 8> histograms{};
    for (int i = 0; i < n; ++i) {
      // −0 keys as +0: the two compare equal, and the scan and the binary
      // searches over these orders treat equal values as one.
      const double v = values[i] == 0.0 ? 0.0 : values[i];
      std::uint64_t bits;
      std::memcpy(&bits, &v, sizeof bits);
      // Flip negatives entirely and positives' sign bit: unsigned order = numeric order.
      const std::uint64_t key = (bits >> 63) != 0 ? ~bits : bits | (std::uint64_t{1} << 63);
      a_[i] = {key, i};
      for (int digit = 0; digit < 8; ++digit) ++histograms[digit][(key >> (8 * digit)) & 0xFF];
    }
    for (int digit = 0; digit < 8; ++digit) {
      std::array<int, 256>& histogram = histograms[digit];
      const int shift = 8 * digit;
      if (histogram[(a_[0].key >> shift) & 0xFF] == n) continue;  // one bucket: nothing moves
      int start = 0;
      for (int& bucket : histogram) {
        const int size = bucket;
        bucket = start;
        start += size;
      }
      for (int i = 0; i < n; ++i) b_[histogram[(a_[i].key >> shift) & 0xFF]++] = a_[i];
      a_.swap(b_);
    }
    for (int i = 0; i < n; ++i) order[i] = a_[i].index;
  }

 private:
  struct Keyed {
    std::uint64_t key;
    int index;
  };
  std::vector<Keyed> a_;
  std::vector<Keyed> b_;
};

// Grows the trees of one forest. Holds every working buffer, sized once, so
// growing a tree allocates nothing beyond the forest's own node vectors.
//
// Each feature keeps the tree's distinct samples sorted by (value, sample
// index), and every node owns the same contiguous range [begin, end) in each
// of these D orderings: a split scans the ranges once and partitions them
// stably, so nothing is sorted after the one presort per forest. Only sample
// indices are moved; values are read from x's (contiguous) columns.
class TreeGrower {
 public:
  TreeGrower(const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
             const RandomForestOptions& options)
      : x_(x),
        y_(y),
        options_(options),
        n_(static_cast<int>(x.rows())),
        d_(static_cast<int>(x.cols())),
        features_per_split_(FeaturesPerSplit(options.max_features_ratio, d_)),
        presorted_(static_cast<std::size_t>(n_) * d_),
        count_(n_),
        count_as_double_(n_),
        weighted_y_(n_),
        goes_left_(n_),
        // + 1: DrawSample's last write may land one past the last range.
        orders_{std::vector<int>(static_cast<std::size_t>(n_) * d_ + 1),
                std::vector<int>(static_cast<std::size_t>(n_) * d_ + 1)},
        spill_(n_),
        positions_(n_),
        features_(d_) {
    RadixSorter sorter(n_);
    for (int f = 0; f < d_; ++f) sorter.Sort(Column(f), presorted_.data() + Offset(f, n_));
  }

  // Appends one tree to the node vectors; returns its depth (longest path).
  int Grow(RandomEngine& rng, std::vector<ForestNode>* nodes, std::vector<double>* values) {
    const int distinct = DrawSample(rng);
    int total_count = 0;
    double total_sum = 0.0;
    for (int i = 0; i < n_; ++i) {
      total_count += count_[i];
      total_sum += weighted_y_[i];
    }

    std::vector<Pending>& stack = stack_;
    stack.clear();
    const Pending root{AddNode(nodes, values), 0, distinct, 0, total_count, total_sum, 0};
    if (IsLeaf(Order(0, 0, distinct), root)) {
      MakeLeaf(Order(0, 0, distinct), root, nodes, values);
      return 0;
    }
    stack.push_back(root);
    int depth = 0;
    while (!stack.empty()) {
      const Pending node = stack.back();
      stack.pop_back();

      const Split split = FindSplit(node, distinct, rng);
      if (split.feature < 0) {  // no threshold separates the samples
        MakeLeaf(Order(node.buffer, 0, distinct), node, nodes, values);
        continue;
      }
      const int left = AddNode(nodes, values);
      AddNode(nodes, values);
      (*nodes)[node.index] = {split.threshold, split.feature, left};
      depth = std::max(depth, node.depth + 1);
      const int middle = split.last_left + 1;
      Pending children[2] = {
          {left, node.begin, middle, node.depth + 1, split.left_count, split.left_sum,
           node.buffer},
          {left + 1, middle, node.end, node.depth + 1, node.count - split.left_count,
           node.sum - split.left_sum, node.buffer}};
      // The split feature's ordering already holds both children contiguously:
      // enough for leaves, so the other orderings are only partitioned when a
      // child will be split further.
      const int* split_ids = Order(node.buffer, split.feature, distinct);
      const bool leaf[2] = {IsLeaf(split_ids, children[0]), IsLeaf(split_ids, children[1])};
      if (!(leaf[0] && leaf[1])) {
        children[0].buffer = children[1].buffer = Partition(node, split, distinct);
      }
      // Right first so the left subtree is grown first.
      for (int c = 1; c >= 0; --c) {
        if (leaf[c]) {
          MakeLeaf(split_ids, children[c], nodes, values);
        } else {
          stack.push_back(children[c]);
        }
      }
    }
    return depth;
  }

 private:
  struct Pending {
    int index;
    int begin;
    int end;
    int depth;
    int count;   // samples in the node, counting bootstrap repeats
    double sum;  // sum of y over them
    int buffer;  // which of orders_ holds the node's orderings
  };
  struct Split {
    int feature = -1;
    int last_left = 0;  // position (in the feature's ordering) of the last left sample
    double threshold = 0.0;
    int left_count = 0;
    double left_sum = 0.0;
    double bar = -1.0;  // c² / (w_l w_r) · (1 + kTieTolerance); every gain clears −1
  };

  static int FeaturesPerSplit(double ratio, int d) {
    return std::clamp(static_cast<int>(std::floor(ratio * d)), 1, d);
  }
  static std::size_t Offset(int feature, int stride) {
    return static_cast<std::size_t>(feature) * static_cast<std::size_t>(stride);
  }
  static int AddNode(std::vector<ForestNode>* nodes, std::vector<double>* values) {
    nodes->emplace_back();
    values->push_back(0.0);
    return static_cast<int>(nodes->size()) - 1;
  }
  const double* Column(int feature) const { return x_.data() + Offset(feature, n_); }
  int* Order(int buffer, int feature, int distinct) {
    return orders_[buffer].data() + Offset(feature, distinct);
  }

  // Draws the tree's sample and lays out its distinct members per feature.
  // Repeats become weights: they share every feature value, so no threshold
  // can separate them and a weighted sample grows the same tree.
  int DrawSample(RandomEngine& rng) {
    if (options_.bootstrap) {
      std::fill(count_.begin(), count_.end(), 0);
      for (int i = 0; i < n_; ++i) ++count_[UniformIndex(rng, static_cast<std::uint64_t>(n_))];
    } else {
      std::fill(count_.begin(), count_.end(), 1);
    }
    int distinct = 0;
    for (int i = 0; i < n_; ++i) {
      count_as_double_[i] = count_[i];
      weighted_y_[i] = count_[i] * y_[i];
      distinct += count_[i] > 0 ? 1 : 0;
    }
    for (int f = 0; f < d_; ++f) {
      const int* order = presorted_.data() + Offset(f, n_);
      int* ids = Order(0, f, distinct);
      // Branch-free filter: always write, advance only past drawn samples.
      // The last write may land one past the range, hence orders_' slack.
      int k = 0;
      for (int j = 0; j < n_; ++j) {
        const int i = order[j];
        ids[k] = i;
        k += count_[i] > 0 ? 1 : 0;
      }
    }
    return distinct;
  }

  // The split minimising the weighted squared error of the children, or
  // feature = -1 when no threshold separates the node's samples.
  Split FindSplit(const Pending& node, int distinct, RandomEngine& rng) {
    Split best;
    if (features_per_split_ < d_) {
      // Partial Fisher-Yates: the first features_per_split_ entries are the draw.
      std::iota(features_.begin(), features_.end(), 0);
      for (int i = 0; i < features_per_split_; ++i) {
        const auto j = i + static_cast<int>(
                               UniformIndex(rng, static_cast<std::uint64_t>(d_ - i)));
        std::swap(features_[i], features_[j]);
      }
    }

    for (int c = 0; c < features_per_split_; ++c) {
      const int f = features_per_split_ < d_ ? features_[c] : c;
      if (options_.min_samples_leaf <= 1) {
        ScanFeature<false>(node, f, distinct, &best);
      } else {
        ScanFeature<true>(node, f, distinct, &best);
      }
    }
    return best;
  }

  // Updates *best with feature f's best threshold in the node.
  //
  // Minimising the children's squared error = maximising the between-child
  // sum of squares, gain = c² W / (w_l w_r) with c = sum_l − w_l · mean (W is
  // fixed per node, so c² / (w_l w_r) ranks the same), compared
  // cross-multiplied to keep divisions out of the scan. A candidate must
  // beat the best so far by a relative kTieTolerance, so that exact ties (e.g.
  // two features inducing the same partition, whose sums are rounded in
  // different orders) go to the first candidate. Counts are carried as
  // doubles (exact: they are small integers) to keep conversions out too.
  template <bool kCheckLeafSize>
  void ScanFeature(const Pending& node, int f, int distinct, Split* best) {
    const int* ids = Order(node.buffer, f, distinct);
    const double* column = Column(f);
    if (column[ids[node.begin]] == column[ids[node.end - 1]]) return;
    const double* count = count_as_double_.data();
    const double* weighted_y = weighted_y_.data();
    const double total = node.count;
    const double mean = node.sum / total;
    const double min_leaf = options_.min_samples_leaf;
    double bar = best->bar;
    double left_count = 0.0;
    double left_sum = 0.0;
    int id = ids[node.begin];
    double value = column[id];
    for (int k = node.begin; k < node.end - 1; ++k) {
      left_count += count[id];
      left_sum += weighted_y[id];
      const int next_id = ids[k + 1];
      const double next_value = column[next_id];
      const double this_value = value;
      id = next_id;
      value = next_value;
      if (next_value == this_value) continue;
      const double right_count = total - left_count;
      if (kCheckLeafSize && (left_count < min_leaf || right_count < min_leaf)) continue;
      const double centred = left_sum - left_count * mean;
      const double counts_product = left_count * right_count;
      if (centred * centred > bar * counts_product) {
        bar = centred * centred / counts_product * (1.0 + kTieTolerance);
        best->feature = f;
        best->last_left = k;
        best->threshold = Midpoint(this_value, next_value);
        best->left_count = static_cast<int>(left_count);
        best->left_sum = left_sum;
      }
    }
    best->bar = bar;
  }

  // Whether a node is a leaf without looking for a split; `ids` is any
  // ordering in which the node's samples are contiguous.
  bool IsLeaf(const int* ids, const Pending& node) const {
    if (node.end - node.begin < 2 || node.count < options_.min_samples_split ||
        node.depth >= options_.max_depth) {
      return true;
    }
    const double first = y_[ids[node.begin]];
    for (int k = node.begin + 1; k < node.end; ++k) {
      if (y_[ids[k]] != first) return false;
    }
    return true;  // all targets equal
  }

  void MakeLeaf(const int* ids, const Pending& node, std::vector<ForestNode>* nodes,
                std::vector<double>* values) const {
    (*values)[node.index] = LeafValue(ids, node);
    (*nodes)[node.index] = {std::numeric_limits<double>::infinity(), 0, node.index};
  }

  // Stable partition of every feature's range so both children own
  // contiguous ranges again (left child first); returns the buffer of
  // orders_ that now holds them.
  int Partition(const Pending& node, const Split& split, int distinct) {
    const int n = node.end - node.begin;
    const int n_left = split.last_left + 1 - node.begin;
    const bool left_is_smaller = 2 * n_left <= n;
    const int smaller = left_is_smaller ? n_left : n - n_left;
    if (smaller * kFewMovers <= n) {
      PartitionFew(node, split, distinct, left_is_smaller, smaller);
      return node.buffer;
    }
    const int* split_ids = Order(node.buffer, split.feature, distinct);
    for (int k = node.begin; k < node.end; ++k) {
      goes_left_[split_ids[k]] = k <= split.last_left ? 1 : 0;
    }
    // Branch-free, from one buffer into the other: the sizes of both sides
    // are known, so each sample is stored once at its side's cursor.
    const int target = 1 - node.buffer;
    for (int f = 0; f < d_; ++f) {
      const int* from = Order(node.buffer, f, distinct);
      int* to = Order(target, f, distinct);
      int left = node.begin;
      int right = node.begin + n_left;
      for (int k = node.begin; k < node.end; ++k) {
        const int id = from[k];
        const int goes_left = goes_left_[id];
        // A mask rather than ?: so the compiler cannot emit an (unpredictable) branch.
        const int mask = -goes_left;
        to[(left & mask) | (right & ~mask)] = id;
        left += goes_left;
        right += 1 - goes_left;
      }
    }
    return target;
  }

  // Partition in place when one child takes only a few samples (trees peel
  // outliers off one at a time): find those few in each ordering by binary
  // search on (value, index), then slide the blocks between them with memmove.
  void PartitionFew(const Pending& node, const Split& split, int distinct,
                    bool left_is_smaller, int few) {
    const int* split_ids = Order(node.buffer, split.feature, distinct);
    const int* movers = split_ids + (left_is_smaller ? node.begin : node.end - few);
    for (int f = 0; f < d_; ++f) {
      if (f == split.feature) continue;
      int* ids = Order(node.buffer, f, distinct);
      const double* column = Column(f);
      for (int j = 0; j < few; ++j) {
        const int target = movers[j];
        const double target_value = column[target];
        positions_[j] = static_cast<int>(
            std::lower_bound(ids + node.begin, ids + node.end, target,
                             [&](int id, int) {
                               const double v = column[id];
                               return v < target_value || (v == target_value && id < target);
                             }) -
            ids);
      }
      std::sort(positions_.begin(), positions_.begin() + few);
      for (int j = 0; j < few; ++j) spill_[j] = ids[positions_[j]];
      if (left_is_smaller) {
        // Right-child samples slide towards the end, the movers fill the front.
        int write_end = node.end;
        int read_end = node.end;
        for (int j = few - 1; j >= 0; --j) {
          const int block = read_end - (positions_[j] + 1);
          std::memmove(ids + write_end - block, ids + positions_[j] + 1,
                       static_cast<std::size_t>(block) * sizeof(int));
          write_end -= block;
          read_end = positions_[j];
        }
        std::memmove(ids + write_end - (read_end - node.begin), ids + node.begin,
                     static_cast<std::size_t>(read_end - node.begin) * sizeof(int));
        std::copy(spill_.begin(), spill_.begin() + few, ids + node.begin);
      } else {
        // Left-child samples slide towards the front, the movers fill the end.
        int write = node.begin;
        int read = node.begin;
        for (int j = 0; j < few; ++j) {
          const int block = positions_[j] - read;
          std::memmove(ids + write, ids + read, static_cast<std::size_t>(block) * sizeof(int));
          write += block;
          read = positions_[j] + 1;
        }
        std::memmove(ids + write, ids + read,
                     static_cast<std::size_t>(node.end - read) * sizeof(int));
        std::copy(spill_.begin(), spill_.begin() + few, ids + node.end - few);
      }
    }
  }

  double LeafValue(const int* ids, const Pending& node) const {
    if (!options_.log_y) return node.sum / node.count;
    // ln(mean(e^y) + 1e-10), shifted by the largest y so e^y cannot overflow.
    double top = -std::numeric_limits<double>::infinity();
    double bottom = std::numeric_limits<double>::infinity();
    for (int k = node.begin; k < node.end; ++k) {
      top = std::max(top, y_[ids[k]]);
      bottom = std::min(bottom, y_[ids[k]]);
    }
    double mean_scaled = 1.0;  // e^(y − top) averaged; exactly 1 in a pure leaf
    if (bottom < top) {
      double scaled = 0.0;
      for (int k = node.begin; k < node.end; ++k) {
        scaled += count_[ids[k]] * std::exp(y_[ids[k]] - top);
      }
      mean_scaled = scaled / node.count;
    }
    return LogAddExp(top + std::log(mean_scaled), std::log(kVerySmall));
  }

  // PartitionFew handles splits whose smaller child has at most n / kFewMovers
  // of the node's n samples: per feature it costs ~log2 n per mover plus a
  // memmove, the branch-free partition a few cycles per sample.
  static constexpr int kFewMovers = 16;

  const Eigen::MatrixXd& x_;
  const Eigen::VectorXd& y_;
  const RandomForestOptions& options_;
  const int n_;
  const int d_;
  const int features_per_split_;
  std::vector<int> presorted_;  // per feature, all N samples by (value, index)
  std::vector<int> count_;      // bootstrap multiplicity per sample
  std::vector<double> count_as_double_;
  std::vector<double> weighted_y_;
  std::vector<std::uint8_t> goes_left_;
  // Per feature, the tree's distinct samples in order; two copies, as a
  // partition reads one and writes the other.
  std::array<std::vector<int>, 2> orders_;
  std::vector<int> spill_;
  std::vector<int> positions_;
  std::vector<int> features_;
  std::vector<Pending> stack_;
};

}  // namespace

struct RandomForest::Trees {
  // Trees first .. first + width − 1, walked together for `steps` steps.
  struct Batch {
    int first;
    int width;  // 1 .. kMaxBatch
    int steps;
  };
  int input_dim = 0;
  int num_trees = 0;
  std::vector<Batch> batches;
  std::vector<ForestNode> nodes;  // every tree's nodes, tree after tree
  std::vector<double> values;     // per node; used at leaves
  std::vector<int> roots;         // per tree, the index of its root
  std::vector<int> depths;        // per tree, its longest root-to-leaf path
};

namespace {

// Walks kWidth trees in lockstep for a fixed number of steps (their deepest
// leaf's depth) and returns their leaves in `leaves`. The walks are
// independent, so with a compile-time width they live in registers and the
// CPU overlaps kWidth chains of dependent loads instead of waiting on one,
// with no unpredictable "arrived?" branch.
template <int kWidth>
void WalkBatch(const ForestNode* nodes, const int* roots, int steps, const double* x,
               int* leaves) noexcept {
  int at[kWidth];
  for (int j = 0; j < kWidth; ++j) at[j] = roots[j];
  for (int s = 0; s < steps; ++s) {
    for (int j = 0; j < kWidth; ++j) {
      const ForestNode& node = nodes[at[j]];
      at[j] = node.left + (x[node.feature] > node.threshold ? 1 : 0);
    }
  }
  for (int j = 0; j < kWidth; ++j) leaves[j] = at[j];
}

using BatchWalker = void (*)(const ForestNode*, const int*, int, const double*, int*);

template <std::size_t... kWidthsMinusOne>
constexpr std::array<BatchWalker, sizeof...(kWidthsMinusOne)> MakeBatchWalkers(
    std::index_sequence<kWidthsMinusOne...>) {
  return {&WalkBatch<static_cast<int>(kWidthsMinusOne) + 1>...};
}

// kBatchWalkers[w - 1] walks a batch of width w.
constexpr auto kBatchWalkers = MakeBatchWalkers(std::make_index_sequence<kMaxBatch>{});

template <typename TreesT>
ForestPrediction PredictPoint(const TreesT& trees, const double* x) noexcept {
  const ForestNode* nodes = trees.nodes.data();
  double shift = 0.0;  // the first tree's value; keeps the variance sum exact-ish
  double sum = 0.0;
  double sum_sq = 0.0;
  for (const auto& batch : trees.batches) {
    int leaves[kMaxBatch];
    kBatchWalkers[batch.width - 1](nodes, trees.roots.data() + batch.first, batch.steps, x,
                                   leaves);
    if (batch.first == 0) shift = trees.values[leaves[0]];
    for (int j = 0; j < batch.width; ++j) {
      const double d = trees.values[leaves[j]] - shift;
      sum += d;
      sum_sq += d * d;
    }
  }
  const double mean_shifted = sum / trees.num_trees;
  const double variance = sum_sq / trees.num_trees - mean_shifted * mean_shifted;
  return {shift + mean_shifted, std::max(variance, kVerySmall)};
}

}  // namespace

bool RandomForestOptions::IsValid(std::string* error) const {
  std::string message;
  if (num_trees < 1) {
    message = "num_trees = " + std::to_string(num_trees) + " must be >= 1";
  } else if (!(max_features_ratio > 0.0 && max_features_ratio <= 1.0)) {
    message = "max_features_ratio = " + std::to_string(max_features_ratio) +
              " must be in (0, 1]";
  } else if (min_samples_split < 1) {
    message = "min_samples_split = " + std::to_string(min_samples_split) + " must be >= 1";
  } else if (min_samples_leaf < 1) {
    message = "min_samples_leaf = " + std::to_string(min_samples_leaf) + " must be >= 1";
  } else if (max_depth < 1) {
    message = "max_depth = " + std::to_string(max_depth) + " must be >= 1";
  }
  if (error != nullptr) *error = message;
  return message.empty();
}

RandomForest RandomForest::Fit(const Eigen::MatrixXd& x, const Eigen::VectorXd& y,
                               const RandomForestOptions& options, RandomEngine& rng) {
  std::string error;
  if (!options.IsValid(&error)) throw InvalidArgument("RandomForest::Fit: " + error);
  if (x.rows() == 0 || x.cols() == 0) {
    throw InvalidArgument("RandomForest::Fit: x is " + std::to_string(x.rows()) + " x " +
                          std::to_string(x.cols()) + "; need at least one row and column");
  }
  if (y.size() != x.rows()) {
    throw InvalidArgument("RandomForest::Fit: y has " + std::to_string(y.size()) +
                          " entries but x has " + std::to_string(x.rows()) + " rows");
  }
  if (!x.allFinite() || !y.allFinite()) {
    throw InvalidArgument("RandomForest::Fit: x or y contains a NaN or infinite value");
  }

  auto trees = std::make_shared<Trees>();
  trees->input_dim = static_cast<int>(x.cols());
  trees->num_trees = options.num_trees;
  // A fully grown tree over N distinct samples has at most 2N - 1 nodes.
  const std::size_t node_bound = 2 * static_cast<std::size_t>(x.rows());
  trees->nodes.reserve(node_bound * options.num_trees);
  trees->values.reserve(node_bound * options.num_trees);

  TreeGrower grower(x, y, options);
  const std::uint64_t base_seed = rng();
  for (int t = 0; t < options.num_trees; ++t) {
    RandomEngine tree_rng(DeriveSeed(base_seed, static_cast<std::uint64_t>(t)));
    trees->roots.push_back(static_cast<int>(trees->nodes.size()));
    trees->depths.push_back(grower.Grow(tree_rng, &trees->nodes, &trees->values));
  }

  // As few batches as kMaxBatch allows, of near-equal widths: a narrow batch
  // would leave too few walks to overlap.
  const int num_batches = (options.num_trees + kMaxBatch - 1) / kMaxBatch;
  const int base_width = options.num_trees / num_batches;
  const int wider = options.num_trees % num_batches;  // batches that take one more
  for (int b = 0, first = 0; b < num_batches; ++b) {
    const int width = base_width + (b < wider ? 1 : 0);
    const int steps = *std::max_element(trees->depths.begin() + first,
                                        trees->depths.begin() + first + width);
    trees->batches.push_back({first, width, steps});
    first += width;
  }

  RandomForest forest;
  forest.trees_ = std::move(trees);
  return forest;
}

int RandomForest::input_dim() const { return trees_ ? trees_->input_dim : 0; }

int RandomForest::num_trees() const { return trees_ ? trees_->num_trees : 0; }

int RandomForest::num_nodes() const {
  return trees_ ? static_cast<int>(trees_->nodes.size()) : 0;
}

ForestPrediction RandomForest::Predict(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  if (!trees_) throw InvalidArgument("RandomForest::Predict: the forest is empty (not fitted)");
  if (x.size() != trees_->input_dim) {
    throw InvalidArgument("RandomForest::Predict: x has " + std::to_string(x.size()) +
                          " entries, the forest expects " + std::to_string(trees_->input_dim));
  }
  return PredictPoint(*trees_, x.data());
}

void RandomForest::PredictMany(const Eigen::MatrixXd& x, Eigen::VectorXd* mean,
                               Eigen::VectorXd* variance) const {
  if (!trees_) {
    throw InvalidArgument("RandomForest::PredictMany: the forest is empty (not fitted)");
  }
  if (mean == nullptr || variance == nullptr) {
    throw InvalidArgument("RandomForest::PredictMany: mean and variance must not be null");
  }
  const int d = trees_->input_dim;
  if (x.cols() != d) {
    throw InvalidArgument("RandomForest::PredictMany: x has " + std::to_string(x.cols()) +
                          " columns, the forest expects " + std::to_string(d));
  }
  const Eigen::Index m = x.rows();
  mean->resize(m);
  variance->resize(m);
  // Rows of a column-major matrix are strided; copying a block of them into
  // row-major order turns every tree walk's feature loads into L1 hits.
  // 8–32 rows measured alike; 64 was ~20 % slower at D = 50.
  constexpr Eigen::Index kBlockRows = 16;
  std::vector<double> block(static_cast<std::size_t>(kBlockRows * d));
  for (Eigen::Index first = 0; first < m; first += kBlockRows) {
    const Eigen::Index rows = std::min(kBlockRows, m - first);
    for (int f = 0; f < d; ++f) {
      const double* column = x.data() + f * m + first;
      for (Eigen::Index r = 0; r < rows; ++r) block[r * d + f] = column[r];
    }
    for (Eigen::Index r = 0; r < rows; ++r) {
      const ForestPrediction p = PredictPoint(*trees_, block.data() + r * d);
      (*mean)[first + r] = p.mean;
      (*variance)[first + r] = p.variance;
    }
  }
}

}  // namespace boptgmm
