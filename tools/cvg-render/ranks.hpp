// The ranks of a distributed render: how they fail together, and the MPI calls they share.
//
// Errors. Each step ends in an agreement (MPI_Allreduce of the lowest failing rank, whose message
// it then broadcasts), and every other collective follows one, so a rank that fails makes every
// rank stop at the same step: rank 0 prints the message once, every rank exits with 2, and no
// file is written. MPI errors themselves abort the job (MPI's default handler).
#pragma once

#include <mpi.h>

#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>
#include <vector>

#include "pbvo/core/error.hpp"

namespace pbvo::tools {

/// @brief An error of some rank that every rank has been told of, at the same step.
class AgreedFailure : public Error {
 public:
  explicit AgreedFailure(const std::string& message) : Error(message) {}
};

/// @brief The ranks, their agreements and the bytes this rank sent.
class Ranks {
 public:
  Ranks();
  int rank = 0, size = 1;
  std::uint64_t exchangeBytes = 0, compositeBytes = 0;

  /// Every rank calls agree at the same points, with the error of its step or none. If any rank
  /// failed, the lowest failing rank's message reaches every rank, which throws it (as an
  /// AgreedFailure); the message names that rank unless every rank failed (an error of the
  /// scene, or one agreed before).
  void agree(const std::exception_ptr& error) const;

  /// Runs one step of every rank, then agrees on it.
  template <class F>
  void step(F&& f) const {
    std::exception_ptr error;
    try {
      f();
    } catch (const AgreedFailure&) {
      throw;
    } catch (...) {
      error = std::current_exception();
    }
    agree(error);
  }

  /// The lowest rank for which `mine` holds, or size if it holds on none.
  int lowestWhere(bool mine) const;
  /// min over the ranks, element by element (max as min of the negated values).
  void allMin(std::vector<double>& v) const;
  /// The sum over the ranks, element by element; `what` names v in the message of a count
  /// too large for MPI.
  void allSum(std::vector<double>& v, const char* what) const;
  /// Rank 0's `v` on every rank.
  std::vector<int> broadcast(std::vector<int> v) const;
};

/// @brief `n` as an MPI count. @throws Error if it exceeds int.
int toInt(std::size_t n, const char* what);

/// @brief The counts and offsets of one MPI_Alltoallv, one of each per rank, in elements of its
/// datatype.
struct AllToAll {
  explicit AllToAll(int ranks);
  std::vector<int> sendCounts, sendOffsets, recvCounts, recvOffsets;
  /// MPI_Alltoallv from `send` to `recv` over every rank.
  void run(const void* send, void* recv, MPI_Datatype type) const;
};

/// @brief An MPI datatype of `bytes` contiguous bytes (one point record), freed with the object.
class RecordType {
 public:
  explicit RecordType(std::size_t bytes);
  ~RecordType();
  RecordType(const RecordType&) = delete;
  RecordType& operator=(const RecordType&) = delete;
  MPI_Datatype get() const { return type_; }

 private:
  MPI_Datatype type_;
};

}  // namespace pbvo::tools
