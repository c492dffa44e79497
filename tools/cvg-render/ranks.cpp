#include "ranks.hpp"

#include <climits>
#include <new>

namespace pbvo::tools {

namespace {

std::string describe(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const std::bad_alloc&) {
    return "out of memory";
  } catch (const std::exception& x) {
    return x.what();
  } catch (...) {
    return "unknown error";
  }
}

}  // namespace

Ranks::Ranks() {
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
}

void Ranks::agree(const std::exception_ptr& error) const {
  const int first = lowestWhere(error != nullptr);
  if (first == size) return;
  const int failed = error ? 1 : 0;
  int failures = 0;
  MPI_Allreduce(&failed, &failures, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  std::string message;
  if (rank == first) {
    message = describe(error);
    if (failures < size)
      message += "\n(on rank " + std::to_string(first) + " of " + std::to_string(size) + ")";
  }
  int length = static_cast<int>(message.size());
  MPI_Bcast(&length, 1, MPI_INT, first, MPI_COMM_WORLD);
  message.resize(static_cast<std::size_t>(length));
  MPI_Bcast(message.data(), length, MPI_CHAR, first, MPI_COMM_WORLD);
  throw AgreedFailure(message);
}

int Ranks::lowestWhere(bool mine) const {
  const int candidate = mine ? rank : size;
  int lowest = size;
  MPI_Allreduce(&candidate, &lowest, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  return lowest;
}

void Ranks::allMin(std::vector<double>& v) const {
  MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_DOUBLE, MPI_MIN,
                MPI_COMM_WORLD);
}

void Ranks::allSum(std::vector<double>& v, const char* what) const {
  MPI_Allreduce(MPI_IN_PLACE, v.data(), toInt(v.size(), what), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
}

std::vector<int> Ranks::broadcast(std::vector<int> v) const {
  int n = static_cast<int>(v.size());
  MPI_Bcast(&n, 1, MPI_INT, 0, MPI_COMM_WORLD);
  v.resize(static_cast<std::size_t>(n));
  MPI_Bcast(v.data(), n, MPI_INT, 0, MPI_COMM_WORLD);
  return v;
}

int toInt(std::size_t n, const char* what) {
  if (n > static_cast<std::size_t>(INT_MAX))
    throw Error(std::string("distributed render: ") + what + " of " + std::to_string(n) +
                " exceeds MPI's int count");
  return static_cast<int>(n);
}

AllToAll::AllToAll(int ranks)
    : sendCounts(static_cast<std::size_t>(ranks)),
      sendOffsets(static_cast<std::size_t>(ranks)),
      recvCounts(static_cast<std::size_t>(ranks)),
      recvOffsets(static_cast<std::size_t>(ranks)) {}

void AllToAll::run(const void* send, void* recv, MPI_Datatype type) const {
  MPI_Alltoallv(send, sendCounts.data(), sendOffsets.data(), type, recv, recvCounts.data(),
                recvOffsets.data(), type, MPI_COMM_WORLD);
}

RecordType::RecordType(std::size_t bytes) {
  MPI_Type_contiguous(toInt(bytes, "a record"), MPI_BYTE, &type_);
  MPI_Type_commit(&type_);
}

RecordType::~RecordType() {
  MPI_Type_free(&type_);
}

}  // namespace pbvo::tools
