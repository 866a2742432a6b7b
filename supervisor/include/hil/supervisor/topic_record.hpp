#pragma once
// Every topic of a run in one SQLite file, `record.sqlite` in its results folder, transport-free:
// the plant's records (and the joint states they carry), every controller's commands, the plan,
// the contact wrenches, run control and the nodes' status. The schema, one table per topic with a
// column per value, is documented in supervisor/RECORD.md; `sqlite3 record.sqlite` reads it.
//
// Rows are committed every kCommitEvery rows or kCommitPeriod, whichever comes first, so a run
// that dies leaves all but its last fraction of a second on disk (write-ahead log, which the next
// reader recovers). `hil replay` reads it back with RecordReader.

#include "hil/dds/wire.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

struct sqlite3;
struct sqlite3_stmt;

namespace hil::supervisor {

class RecordError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The file's name in a results folder.
inline constexpr const char* kRecordFile = "record.sqlite";
// Raised when the schema changes so that an older reader would misread it.
inline constexpr int kRecordFormat = 2;

// How many values each per-robot column group has: a column per actuator and per pose
// coordinate.
struct RecordLayout {
  std::string robot;
  int actuators = 0;
  int pose = 0;
};

class TopicRecord {
 public:
  // Creates (replaces) `path`, writes the layout and `meta` (key → text) into its meta table.
  // Throws RecordError naming the file.
  TopicRecord(const std::string& path, const RecordLayout& layout, const std::map<std::string, std::string>& meta);
  ~TopicRecord();
  TopicRecord(const TopicRecord&) = delete;
  TopicRecord& operator=(const TopicRecord&) = delete;

  void truth(const wire::PlantTruth& t);
  void command(const wire::TorqueCommand& c);
  void chunk(const wire::TrajectoryChunk& c);
  void wrench(const wire::ContactWrench& w);
  // `sent`: by this process (the supervisor's own commands), else received (a tool's request).
  void run_control(const wire::RunControl& rc, bool sent);
  void status(const wire::NodeStatus& s);
  void set_meta(const std::string& key, const std::string& value);

  // Commits what is pending and leaves one self-contained file (no write-ahead log beside it).
  void close();
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  struct Statements;
  void row_done();
  void commit();
  [[nodiscard]] double received_s() const;

  std::string path_;
  RecordLayout layout_;
  sqlite3* db_ = nullptr;
  std::unique_ptr<Statements> statements_;
  std::chrono::steady_clock::time_point opened_;
  std::chrono::steady_clock::time_point last_commit_;
  std::uint64_t pending_ = 0;
};

// Reads a record back, in the order the rows were written. Throws RecordError naming the file
// (and the table) when it is not a record of this format.
class RecordReader {
 public:
  explicit RecordReader(const std::string& path);
  ~RecordReader();
  RecordReader(const RecordReader&) = delete;
  RecordReader& operator=(const RecordReader&) = delete;

  [[nodiscard]] const RecordLayout& layout() const { return layout_; }
  // The meta table's value, or "" when the key is absent.
  [[nodiscard]] std::string meta(const std::string& key) const;
  // Sets a meta value of a closed record: the launcher's account of what happened after the
  // supervisor wrote it (a process's death), so the record and summary.json say the same.
  void amend_meta(const std::string& key, const std::string& value);
  [[nodiscard]] std::uint64_t count(const std::string& table) const;

  // By sequence number, from step `from` on.
  void each_truth(const std::function<void(const wire::PlantTruth&)>& f, std::uint64_t from = 0) const;
  // The joint state the plant published at each step, rebuilt from its record of the step.
  void each_joint_state(const std::function<void(const wire::JointState&)>& f) const;
  // As they arrived, with the seconds since the record was opened.
  void each_command(const std::function<void(const wire::TorqueCommand&, double received_s)>& f) const;
  // The plan, chunk by chunk, in index order.
  void each_chunk(const std::function<void(const wire::TrajectoryChunk&)>& f) const;
  void each_wrench(const std::function<void(const wire::ContactWrench&, double received_s)>& f) const;
  void each_status(const std::function<void(const wire::NodeStatus&, double received_s)>& f) const;

 private:
  std::string path_;
  RecordLayout layout_;
  sqlite3* db_ = nullptr;
};

}  // namespace hil::supervisor
