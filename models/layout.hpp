// settle/models: named blocks of a flat vector. A component *declares* its states and
// signals by name; the state vector, the HDF5 dataset names and the failure messages all
// come from that one declaration (ARCHITECTURE.md, after Drake's systems framework).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace settle::models {

struct Block {
  std::string name;
  int offset = 0;
  int rows = 1, cols = 1;
  std::string unit;
  std::string description;
  int size() const { return rows * cols; }
};

class Layout {
 public:
  // Append a block; returns its offset in the flat vector.
  int add(std::string name, int rows, int cols, std::string unit, std::string description) {
    for (const auto& b : blocks_)
      if (b.name == name) throw std::logic_error("duplicate block name " + name);
    Block b{std::move(name), size_, rows, cols, std::move(unit), std::move(description)};
    size_ += b.size();
    blocks_.push_back(std::move(b));
    return blocks_.back().offset;
  }
  int size() const { return size_; }
  const std::vector<Block>& blocks() const { return blocks_; }
  const Block* find(const std::string& name) const {
    for (const auto& b : blocks_) if (b.name == name) return &b;
    return nullptr;
  }
  // "q[1]" or "W_hat[3,0]" for flat index i.
  std::string label(int i) const {
    for (const auto& b : blocks_) {
      if (i >= b.offset && i < b.offset + b.size()) {
        const int k = i - b.offset;
        if (b.cols == 1) return b.name + "[" + std::to_string(k) + "]";
        // column-major storage (Eigen default): k = r + c * rows
        return b.name + "[" + std::to_string(k % b.rows) + "," + std::to_string(k / b.rows) + "]";
      }
    }
    return "x[" + std::to_string(i) + "]";
  }

 private:
  std::vector<Block> blocks_;
  int size_ = 0;
};

}  // namespace settle::models
