#include "hil/supervisor/topic_record.hpp"

#include <sqlite3.h>

#include <filesystem>
#include <string_view>
#include <vector>

namespace hil::supervisor {

namespace {

namespace fs = std::filesystem;

// A run of columns NAME_1 .. NAME_count holding one vector, NULL past its size.
struct Group {
  std::string name;
  int count;
};

// One table's columns in order: scalar columns (name and SQL type) and vector groups, interleaved
// as the schema lists them.
struct Column {
  std::string name;
  std::string type;  // "REAL", "INTEGER", "TEXT", or "" for a group
  int count = 0;     // a group's size
};

std::vector<Column> truth_columns(const RecordLayout& l) {
  return {{"seq", "INTEGER PRIMARY KEY"}, {"t", "REAL"}, {"received_s", "REAL"},
          {"owner", "TEXT"},              {"flags", "INTEGER"}, {"applied_answer", "INTEGER"},
          {"latency_us", "REAL"},         {"tick_late_us", "REAL"},     {"pose", "", l.pose}, {"pose_velocity", "", l.pose},
          {"pose_acceleration", "", l.pose}, {"joint_position", "", l.actuators}, {"encoder", "", l.actuators},
          {"joint_velocity", "", l.actuators}, {"command", "", l.actuators}, {"wrench", "", 6},
          {"diag", "", wire::kMaxDiagnostics}};
}
std::vector<Column> command_columns(const RecordLayout& l) {
  return {{"received_s", "REAL"}, {"answers", "INTEGER"}, {"controller", "TEXT"}, {"law", "TEXT"},
          {"strength", "INTEGER"}, {"compute_us", "REAL"}, {"force", "", l.actuators},
          {"diag", "", wire::kMaxDiagnostics}};
}
std::vector<Column> chunk_columns() {
  return {{"idx", "INTEGER PRIMARY KEY"}, {"start_time", "REAL"}, {"step", "REAL"}, {"first_sample", "INTEGER"},
          {"sample_count", "INTEGER"}, {"last", "INTEGER"}, {"plan_id", "TEXT"}, {"received_s", "REAL"}};
}
std::vector<Column> plan_columns(const RecordLayout& l) {
  return {{"k", "INTEGER PRIMARY KEY"}, {"chunk", "INTEGER"}, {"gcode_line", "INTEGER"},
          {"q", "", l.actuators}, {"qd", "", l.actuators}, {"qdd", "", l.actuators},
          {"pose", "", l.pose}, {"pose_velocity", "", l.pose}, {"pose_acceleration", "", l.pose}};
}
std::vector<Column> wrench_columns() {
  return {{"received_s", "REAL"}, {"id", "INTEGER"}, {"apply_time", "REAL"}, {"duration", "REAL"},
          {"force", "", 3}, {"torque", "", 3}, {"source", "TEXT"}};
}
std::vector<Column> control_columns() {
  return {{"received_s", "REAL"}, {"direction", "TEXT"}, {"id", "INTEGER"}, {"command", "TEXT"},
          {"target", "TEXT"}, {"argument", "TEXT"}, {"value", "REAL"}, {"at_time_s", "REAL"}};
}
std::vector<Column> status_columns() {
  return {{"received_s", "REAL"}, {"node", "TEXT"}, {"role", "TEXT"}, {"state", "TEXT"}, {"vendor", "TEXT"},
          {"sim_time", "REAL"}, {"samples", "INTEGER"}, {"offered_deadline_missed", "INTEGER"},
          {"requested_deadline_missed", "INTEGER"}, {"rejected_commands", "INTEGER"}, {"late_commands", "INTEGER"},
          {"saturated_commands", "INTEGER"}, {"matched_writers", "INTEGER"}, {"matched_readers", "INTEGER"},
          {"message", "TEXT"}, {"run_id", "TEXT"}};
}

std::string create_sql(const std::string& table, const std::vector<Column>& cols) {
  std::string sql = "CREATE TABLE " + table + " (";
  bool first = true;
  const auto add = [&](const std::string& def) {
    if (!first) sql += ", ";
    sql += def;
    first = false;
  };
  for (const auto& c : cols) {
    if (c.type.empty()) {
      for (int i = 1; i <= c.count; ++i) add(c.name + "_" + std::to_string(i) + " REAL");
    } else {
      add(c.name + " " + c.type);
    }
  }
  return sql + ")";
}

std::string insert_sql(const std::string& table, const std::vector<Column>& cols, bool or_ignore) {
  int n = 0;
  for (const auto& c : cols) n += c.type.empty() ? c.count : 1;
  std::string sql = std::string(or_ignore ? "INSERT OR IGNORE INTO " : "INSERT INTO ").append(table).append(" VALUES (");
  for (int i = 0; i < n; ++i) sql += i == 0 ? "?" : ",?";
  return sql + ")";
}

// Column names of a group, comma-separated, for SELECTs.
std::string group_names(const std::string& name, int count) {
  std::string s;
  for (int i = 1; i <= count; ++i) s.append(i == 1 ? "" : ",").append(name).append("_").append(std::to_string(i));
  return s;
}

// The writer's and the launcher's one way to set a meta value.
constexpr const char* kSetMetaSql = "INSERT OR REPLACE INTO meta VALUES (?, ?)";

[[noreturn]] void fail(sqlite3* db, const std::string& path, const std::string& what) {
  throw RecordError(path + ": " + what + ": " + (db != nullptr ? sqlite3_errmsg(db) : "out of memory"));
}

void exec(sqlite3* db, const std::string& path, const std::string& sql) {
  char* error = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string message = error != nullptr ? error : "?";
    sqlite3_free(error);
    throw RecordError(path + ": " + message + " (in: " + sql.substr(0, 80) + ")");
  }
}

// Sequence numbers fill SQLite's signed 64 bits; "none" (2^64 - 1) is stored as -1.
sqlite3_int64 to_sql(std::uint64_t v) { return static_cast<sqlite3_int64>(v); }
std::uint64_t from_sql(sqlite3_int64 v) { return static_cast<std::uint64_t>(v); }

// Binds statement parameters in order.
class Binder {
 public:
  explicit Binder(sqlite3_stmt* s) : s_(s) { sqlite3_reset(s_); }
  Binder& real(double v) {
    sqlite3_bind_double(s_, ++i_, v);
    return *this;
  }
  Binder& integer(sqlite3_int64 v) {
    sqlite3_bind_int64(s_, ++i_, v);
    return *this;
  }
  Binder& text(const std::string& v) {
    sqlite3_bind_text(s_, ++i_, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  template <typename Vector>
  Binder& group(const Vector& v, int count) {
    for (int k = 0; k < count; ++k) {
      if (k < static_cast<int>(v.size())) {
        sqlite3_bind_double(s_, ++i_, v[k]);
      } else {
        sqlite3_bind_null(s_, ++i_);
      }
    }
    return *this;
  }
  void step(sqlite3* db, const std::string& path, const char* table) {
    if (sqlite3_step(s_) != SQLITE_DONE) fail(db, path, std::string("cannot write to table ") + table);
  }

 private:
  sqlite3_stmt* s_;
  int i_ = 0;
};

// Reads result columns in order.
class Row {
 public:
  explicit Row(sqlite3_stmt* s) : s_(s) {}
  double real() { return sqlite3_column_double(s_, i_++); }
  sqlite3_int64 integer() { return sqlite3_column_int64(s_, i_++); }
  std::string text() {
    const auto* p = sqlite3_column_text(s_, i_);
    const int n = sqlite3_column_bytes(s_, i_++);
    return p != nullptr ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n)) : std::string();
  }
  // A group's leading non-NULL values.
  template <typename Vector>
  void group(Vector& v, int count) {
    int n = 0;
    while (n < count && sqlite3_column_type(s_, i_ + n) != SQLITE_NULL) ++n;
    v.resize(n);
    for (int k = 0; k < n; ++k) v[k] = sqlite3_column_double(s_, i_ + k);
    i_ += count;
  }
  void group(std::array<double, 3>& v) {
    for (auto& x : v) x = real();
  }

 private:
  sqlite3_stmt* s_;
  int i_ = 0;
};

struct StatementDeleter {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Statement = std::unique_ptr<sqlite3_stmt, StatementDeleter>;

Statement prepare(sqlite3* db, const std::string& path, const std::string& sql) {
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v3(db, sql.c_str(), static_cast<int>(sql.size()), SQLITE_PREPARE_PERSISTENT, &s, nullptr) !=
      SQLITE_OK) {
    fail(db, path, "cannot prepare " + sql.substr(0, 60));
  }
  return Statement(s);
}

// Runs `sql` and calls `f` on each row.
void query(sqlite3* db, const std::string& path, const std::string& sql, const std::function<void(Row&)>& f) {
  Statement s = prepare(db, path, sql);
  for (;;) {
    const int rc = sqlite3_step(s.get());
    if (rc == SQLITE_DONE) return;
    if (rc != SQLITE_ROW) fail(db, path, "cannot read (" + sql.substr(0, 60) + ")");
    Row row(s.get());
    f(row);
  }
}

constexpr std::uint64_t kCommitEvery = 8192;
constexpr auto kCommitPeriod = std::chrono::milliseconds(250);

}  // namespace

struct TopicRecord::Statements {
  Statement truth, command, chunk, plan, wrench, control, status, meta, begin, commit;
};

TopicRecord::TopicRecord(const std::string& path, const RecordLayout& layout,
                         const std::map<std::string, std::string>& meta)
    : path_(path), layout_(layout), opened_(std::chrono::steady_clock::now()), last_commit_(opened_) {
  std::error_code ec;
  fs::remove(path, ec);
  fs::remove(path + "-wal", ec);
  fs::remove(path + "-shm", ec);
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string why = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw RecordError("cannot write " + path + ": " + why);
  }
  // The write-ahead log keeps every committed row when the process dies (the kernel has them);
  // no fsync: only a crash of the machine itself could lose the last rows, and syncing cost a
  // default run 2-3 s of waiting on the disk. Large pages: rows of 70 values.
  exec(db_, path_, "PRAGMA page_size=16384; PRAGMA journal_mode=WAL; PRAGMA synchronous=OFF");
  exec(db_, path_, "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT)");
  exec(db_, path_, create_sql("truth", truth_columns(layout_)));
  exec(db_, path_, create_sql("commands", command_columns(layout_)));
  exec(db_, path_, create_sql("chunks", chunk_columns()));
  exec(db_, path_, create_sql("plan", plan_columns(layout_)));
  exec(db_, path_, create_sql("wrenches", wrench_columns()));
  exec(db_, path_, create_sql("run_control", control_columns()));
  exec(db_, path_, create_sql("node_status", status_columns()));
  // The joint state the controllers got at each step: the plant fills both messages from the same
  // state (plant_loop.cpp), so its record of the step holds every field of it.
  std::string view = "CREATE VIEW joint_states AS SELECT seq AS sequence_number, t AS sim_time";
  for (int i = 1; i <= layout_.actuators; ++i) view += ", encoder_" + std::to_string(i) + " AS position_" + std::to_string(i);
  for (int i = 1; i <= layout_.actuators; ++i) {
    view += ", command_" + std::to_string(i) + " AS applied_command_" + std::to_string(i);
  }
  view += ", applied_answer, owner AS applied_owner, flags FROM truth";
  exec(db_, path_, view);

  statements_ = std::make_unique<Statements>();
  auto& s = *statements_;
  s.truth = prepare(db_, path_, insert_sql("truth", truth_columns(layout_), true));
  s.command = prepare(db_, path_, insert_sql("commands", command_columns(layout_), false));
  s.chunk = prepare(db_, path_, insert_sql("chunks", chunk_columns(), true));
  s.plan = prepare(db_, path_, insert_sql("plan", plan_columns(layout_), true));
  s.wrench = prepare(db_, path_, insert_sql("wrenches", wrench_columns(), false));
  s.control = prepare(db_, path_, insert_sql("run_control", control_columns(), false));
  s.status = prepare(db_, path_, insert_sql("node_status", status_columns(), false));
  s.meta = prepare(db_, path_, kSetMetaSql);
  s.begin = prepare(db_, path_, "BEGIN");
  s.commit = prepare(db_, path_, "COMMIT");

  set_meta("format", std::to_string(kRecordFormat));
  set_meta("robot", layout_.robot);
  set_meta("actuators", std::to_string(layout_.actuators));
  set_meta("pose", std::to_string(layout_.pose));
  for (const auto& [k, v] : meta) set_meta(k, v);
  sqlite3_reset(s.begin.get());
  if (sqlite3_step(s.begin.get()) != SQLITE_DONE) fail(db_, path_, "cannot begin");
}

TopicRecord::~TopicRecord() {
  try {
    close();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw; close() reports
  }
}

double TopicRecord::received_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - opened_).count();
}

void TopicRecord::set_meta(const std::string& key, const std::string& value) {
  if (db_ == nullptr) return;  // closed: the run's results are written
  Binder(statements_->meta.get()).text(key).text(value).step(db_, path_, "meta");
}

void TopicRecord::commit() {
  sqlite3_reset(statements_->commit.get());
  if (sqlite3_step(statements_->commit.get()) != SQLITE_DONE) fail(db_, path_, "cannot commit");
  sqlite3_reset(statements_->begin.get());
  if (sqlite3_step(statements_->begin.get()) != SQLITE_DONE) fail(db_, path_, "cannot begin");
  pending_ = 0;
  last_commit_ = std::chrono::steady_clock::now();
}

void TopicRecord::row_done() {
  ++pending_;
  if (pending_ >= kCommitEvery || (pending_ % 64 == 0 && std::chrono::steady_clock::now() - last_commit_ > kCommitPeriod)) {
    commit();
  }
}

void TopicRecord::truth(const wire::PlantTruth& t) {
  if (db_ == nullptr) return;  // closed: the run's results are written
  const int n = layout_.actuators;
  const int d = layout_.pose;
  Binder(statements_->truth.get())
      .integer(to_sql(t.sequence_number))
      .real(t.sim_time)
      .real(received_s())
      .text(t.applied_owner)
      .integer(t.flags)
      .integer(to_sql(t.applied_answer))
      .real(t.command_latency_us)
      .real(t.tick_lateness_us)
      .group(t.pose, d)
      .group(t.pose_velocity, d)
      .group(t.pose_acceleration, d)
      .group(t.joint_positions, n)
      .group(t.encoder_positions, n)
      .group(t.joint_velocities, n)
      .group(t.applied_command, n)
      .group(t.contact_wrench, 6)
      .group(t.applied_diagnostics, wire::kMaxDiagnostics)
      .step(db_, path_, "truth");
  row_done();
}

void TopicRecord::command(const wire::TorqueCommand& c) {
  if (db_ == nullptr) return;  // closed: the run's results are written
  Binder(statements_->command.get())
      .real(received_s())
      .integer(to_sql(c.answers_sequence))
      .text(c.controller_id)
      .text(c.law)
      .integer(c.strength)
      .real(c.compute_time_us)
      .group(c.forces, layout_.actuators)
      .group(c.diagnostics, wire::kMaxDiagnostics)
      .step(db_, path_, "commands");
  row_done();
}

void TopicRecord::chunk(const wire::TrajectoryChunk& c) {
  if (db_ == nullptr) return;  // closed: the run's results are written
  Binder(statements_->chunk.get())
      .integer(c.index)
      .real(c.start_time)
      .real(c.step)
      .integer(to_sql(c.first_sample))
      .integer(static_cast<sqlite3_int64>(c.samples.size()))
      .integer(c.last ? 1 : 0)
      .text(c.plan_id)
      .real(received_s())
      .step(db_, path_, "chunks");
  const int n = layout_.actuators;
  const int d = layout_.pose;
  for (std::size_t i = 0; i < c.samples.size(); ++i) {
    const auto& s = c.samples[i];
    Binder(statements_->plan.get())
        .integer(to_sql(c.first_sample + i))
        .integer(c.index)
        .integer(s.gcode_line)
        .group(s.q, n)
        .group(s.qd, n)
        .group(s.qdd, n)
        .group(s.pose, d)
        .group(s.pose_velocity, d)
        .group(s.pose_acceleration, d)
        .step(db_, path_, "plan");
  }
  row_done();
}

void TopicRecord::wrench(const wire::ContactWrench& w) {
  if (db_ == nullptr) return;  // closed: the run's results are written
  Binder(statements_->wrench.get())
      .real(received_s())
      .integer(to_sql(w.id))
      .real(w.apply_time)
      .real(w.duration)
      .group(w.force, 3)
      .group(w.torque, 3)
      .text(w.source)
      .step(db_, path_, "wrenches");
  row_done();
}

void TopicRecord::run_control(const wire::RunControl& rc, bool sent) {
  if (db_ == nullptr) return;  // closed: the run's results are written
  Binder(statements_->control.get())
      .real(received_s())
      .text(sent ? "sent" : "received")
      .integer(to_sql(rc.id))
      .text(wire::command_name(rc.command))
      .text(rc.target)
      .text(rc.argument)
      .real(rc.value)
      .real(rc.at_time_s)
      .step(db_, path_, "run_control");
  row_done();
}

void TopicRecord::status(const wire::NodeStatus& s) {
  if (db_ == nullptr) return;  // closed: the run's results are written
  Binder(statements_->status.get())
      .real(received_s())
      .text(s.node)
      .text(wire::role_name(s.role))
      .text(wire::state_name(s.state))
      .text(s.vendor)
      .real(s.sim_time)
      .integer(to_sql(s.samples))
      .integer(s.offered_deadline_missed)
      .integer(s.requested_deadline_missed)
      .integer(s.rejected_commands)
      .integer(s.late_commands)
      .integer(s.saturated_commands)
      .integer(s.matched_writers)
      .integer(s.matched_readers)
      .text(s.message)
      .text(s.run_id)
      .step(db_, path_, "node_status");
  row_done();
}

void TopicRecord::close() {
  if (db_ == nullptr) return;
  sqlite3* db = db_;
  statements_->commit.reset();
  sqlite3_stmt* commit = nullptr;
  sqlite3_prepare_v2(db, "COMMIT", -1, &commit, nullptr);
  const int rc = sqlite3_step(commit);
  sqlite3_finalize(commit);
  statements_.reset();
  // One file for the user: the log folded back in.
  const int journal = sqlite3_exec(db, "PRAGMA journal_mode=DELETE", nullptr, nullptr, nullptr);
  const std::string why = sqlite3_errmsg(db);
  sqlite3_close(db);
  db_ = nullptr;
  if (rc != SQLITE_DONE || journal != SQLITE_OK) throw RecordError(path_ + ": cannot close the record: " + why);
}

// ---------------------------------------------------------------- reading

RecordReader::RecordReader(const std::string& path) : path_(path) {
  if (!fs::exists(path)) throw RecordError(path + ": no such record (hil run writes it as <results>/" + kRecordFile + ")");
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    const std::string why = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw RecordError("cannot read " + path + ": " + why);
  }
  // A record being written may hold a lock for a moment (its creation, a checkpoint).
  sqlite3_busy_timeout(db_, 2000);
  const std::string format = meta("format");
  if (format.empty()) throw RecordError(path + ": not a run record (no 'format' in its meta table)");
  if (format != std::to_string(kRecordFormat)) {
    throw RecordError(path + ": record format " + format + ", this build reads format " +
                      std::to_string(kRecordFormat));
  }
  layout_.robot = meta("robot");
  try {
    layout_.actuators = std::stoi(meta("actuators"));
    layout_.pose = std::stoi(meta("pose"));
  } catch (const std::exception&) {
    throw RecordError(path + ": meta 'actuators' and 'pose' must be integers");
  }
}

RecordReader::~RecordReader() { sqlite3_close(db_); }

void RecordReader::amend_meta(const std::string& key, const std::string& value) {
  const Statement s = prepare(db_, path_, kSetMetaSql);
  Binder(s.get()).text(key).text(value).step(db_, path_, "meta");
}

std::string RecordReader::meta(const std::string& key) const {
  std::string value;
  Statement s;
  try {
    s = prepare(db_, path_, "SELECT value FROM meta WHERE key = ?");
  } catch (const RecordError&) {
    throw RecordError(path_ + ": not a run record (no meta table)");
  }
  sqlite3_bind_text(s.get(), 1, key.data(), static_cast<int>(key.size()), SQLITE_TRANSIENT);
  if (sqlite3_step(s.get()) == SQLITE_ROW) value = Row(s.get()).text();
  return value;
}

std::uint64_t RecordReader::count(const std::string& table) const {
  std::uint64_t n = 0;
  query(db_, path_, "SELECT count(*) FROM " + table, [&](Row& r) { n = from_sql(r.integer()); });
  return n;
}

void RecordReader::each_truth(const std::function<void(const wire::PlantTruth&)>& f, std::uint64_t from) const {
  const int n = layout_.actuators;
  const int d = layout_.pose;
  wire::PlantTruth t;
  query(db_, path_,
        "SELECT seq, t, owner, flags, applied_answer, latency_us, tick_late_us, " + group_names("pose", d) + "," +
            group_names("pose_velocity", d) + "," + group_names("pose_acceleration", d) + "," +
            group_names("joint_position", n) + "," + group_names("encoder", n) + "," +
            group_names("joint_velocity", n) + "," + group_names("command", n) + "," + group_names("wrench", 6) + "," +
            group_names("diag", wire::kMaxDiagnostics) + " FROM truth WHERE seq >= " + std::to_string(from) +
            " ORDER BY seq",
        [&](Row& r) {
          t.sequence_number = from_sql(r.integer());
          t.sim_time = r.real();
          t.applied_owner = r.text();
          t.flags = static_cast<std::uint32_t>(r.integer());
          t.applied_answer = from_sql(r.integer());
          t.command_latency_us = r.real();
          t.tick_lateness_us = r.real();
          r.group(t.pose, d);
          r.group(t.pose_velocity, d);
          r.group(t.pose_acceleration, d);
          r.group(t.joint_positions, n);
          r.group(t.encoder_positions, n);
          r.group(t.joint_velocities, n);
          r.group(t.applied_command, n);
          for (int i = 0; i < 6; ++i) t.contact_wrench[i] = r.real();
          r.group(t.applied_diagnostics, wire::kMaxDiagnostics);
          f(t);
        });
}

void RecordReader::each_joint_state(const std::function<void(const wire::JointState&)>& f) const {
  const int n = layout_.actuators;
  wire::JointState js;
  query(db_, path_,
        "SELECT sequence_number, sim_time, " + group_names("position", n) + "," + group_names("applied_command", n) +
            ", applied_answer, applied_owner, flags FROM joint_states ORDER BY sequence_number",
        [&](Row& r) {
          js.sequence_number = from_sql(r.integer());
          js.sim_time = r.real();
          r.group(js.positions, n);
          r.group(js.applied_command, n);
          js.applied_answer = from_sql(r.integer());
          js.applied_owner = r.text();
          js.flags = static_cast<std::uint32_t>(r.integer());
          f(js);
        });
}

void RecordReader::each_command(const std::function<void(const wire::TorqueCommand&, double)>& f) const {
  wire::TorqueCommand c;
  query(db_, path_,
        "SELECT received_s, answers, controller, law, strength, compute_us, " +
            group_names("force", layout_.actuators) + "," + group_names("diag", wire::kMaxDiagnostics) +
            " FROM commands ORDER BY rowid",
        [&](Row& r) {
          const double received = r.real();
          c.answers_sequence = from_sql(r.integer());
          c.controller_id = r.text();
          c.law = r.text();
          c.strength = static_cast<std::uint32_t>(r.integer());
          c.compute_time_us = r.real();
          r.group(c.forces, layout_.actuators);
          r.group(c.diagnostics, wire::kMaxDiagnostics);
          f(c, received);
        });
}

void RecordReader::each_chunk(const std::function<void(const wire::TrajectoryChunk&)>& f) const {
  const int n = layout_.actuators;
  const int d = layout_.pose;
  std::vector<wire::TrajectoryChunk> headers;
  query(db_, path_, "SELECT idx, start_time, step, first_sample, last, plan_id FROM chunks ORDER BY idx", [&](Row& r) {
    wire::TrajectoryChunk c;
    c.index = static_cast<std::uint32_t>(r.integer());
    c.start_time = r.real();
    c.step = r.real();
    c.first_sample = from_sql(r.integer());
    c.last = r.integer() != 0;
    c.plan_id = r.text();
    headers.push_back(std::move(c));
  });
  Statement samples = prepare(db_, path_,
                              "SELECT gcode_line, " + group_names("q", n) + "," + group_names("qd", n) + "," +
                                  group_names("qdd", n) + "," + group_names("pose", d) + "," +
                                  group_names("pose_velocity", d) + "," + group_names("pose_acceleration", d) +
                                  " FROM plan WHERE chunk = ? ORDER BY k");
  for (auto& c : headers) {
    sqlite3_reset(samples.get());
    sqlite3_bind_int64(samples.get(), 1, c.index);
    int rc = 0;
    while ((rc = sqlite3_step(samples.get())) == SQLITE_ROW) {
      Row r(samples.get());
      wire::TrajectorySample s;
      s.gcode_line = static_cast<std::uint32_t>(r.integer());
      r.group(s.q, n);
      r.group(s.qd, n);
      r.group(s.qdd, n);
      r.group(s.pose, d);
      r.group(s.pose_velocity, d);
      r.group(s.pose_acceleration, d);
      c.samples.push_back(std::move(s));
    }
    if (rc != SQLITE_DONE) fail(db_, path_, "cannot read table plan");
    f(c);
    c.samples.clear();
  }
}

void RecordReader::each_wrench(const std::function<void(const wire::ContactWrench&, double)>& f) const {
  wire::ContactWrench w;
  query(db_, path_,
        "SELECT received_s, id, apply_time, duration, force_1, force_2, force_3, torque_1, torque_2, torque_3, source "
        "FROM wrenches ORDER BY rowid",
        [&](Row& r) {
          const double received = r.real();
          w.id = from_sql(r.integer());
          w.apply_time = r.real();
          w.duration = r.real();
          r.group(w.force);
          r.group(w.torque);
          w.source = r.text();
          f(w, received);
        });
}

void RecordReader::each_status(const std::function<void(const wire::NodeStatus&, double)>& f) const {
  const auto role_of = [](const std::string& name) {
    for (int i = 0; i <= static_cast<int>(wire::NodeRole::tool); ++i) {
      if (name == wire::role_name(static_cast<wire::NodeRole>(i))) return static_cast<wire::NodeRole>(i);
    }
    return wire::NodeRole::tool;
  };
  const auto state_of = [](const std::string& name) {
    for (int i = 0; i <= static_cast<int>(wire::NodeState::failed); ++i) {
      if (name == wire::state_name(static_cast<wire::NodeState>(i))) return static_cast<wire::NodeState>(i);
    }
    return wire::NodeState::starting;
  };
  wire::NodeStatus s;
  query(db_, path_,
        "SELECT received_s, node, role, state, vendor, sim_time, samples, offered_deadline_missed, "
        "requested_deadline_missed, rejected_commands, late_commands, saturated_commands, matched_writers, "
        "matched_readers, message, run_id FROM node_status ORDER BY rowid",
        [&](Row& r) {
          const double received = r.real();
          s.node = r.text();
          s.role = role_of(r.text());
          s.state = state_of(r.text());
          s.vendor = r.text();
          s.sim_time = r.real();
          s.samples = from_sql(r.integer());
          s.offered_deadline_missed = static_cast<std::uint32_t>(r.integer());
          s.requested_deadline_missed = static_cast<std::uint32_t>(r.integer());
          s.rejected_commands = static_cast<std::uint32_t>(r.integer());
          s.late_commands = static_cast<std::uint32_t>(r.integer());
          s.saturated_commands = static_cast<std::uint32_t>(r.integer());
          s.matched_writers = static_cast<std::uint32_t>(r.integer());
          s.matched_readers = static_cast<std::uint32_t>(r.integer());
          s.message = r.text();
          s.run_id = r.text();
          f(s, received);
        });
}

}  // namespace hil::supervisor
