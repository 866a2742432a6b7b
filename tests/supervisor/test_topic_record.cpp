// The run record (supervisor/include/hil/supervisor/topic_record.hpp): every topic's messages
// come back field for field, what a dying writer committed is on disk, and a file that is not a
// record is refused by name.

#include "../dds/samples.hpp"
#include "hil/supervisor/topic_record.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace {

namespace fs = std::filesystem;
using namespace hil;
using supervisor::RecordError;
using supervisor::RecordLayout;
using supervisor::RecordReader;
using supervisor::TopicRecord;

// The wire's bounds, so the shared samples fit their columns (a robot's record has its own sizes).
const RecordLayout kLayout{"spider4", wire::kMaxActuators, wire::kMaxPose};

fs::path temp_file(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("hil-record-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::string sql_text(const fs::path& file, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  std::string out;
  sqlite3_exec(
      db, sql.c_str(),
      [](void* o, int n, char** values, char**) {
        auto* s = static_cast<std::string*>(o);
        for (int i = 0; i < n; ++i) s->append(i == 0 ? "" : "|").append(values[i] != nullptr ? values[i] : "NULL");
        s->append("\n");
        return 0;
      },
      &out, nullptr);
  sqlite3_close(db);
  return out;
}

TEST(TopicRecord, EveryTopicComesBackFieldForField) {
  const fs::path file = temp_file("round-trip.sqlite");
  constexpr int kMessages = 12;
  {
    TopicRecord record(file.string(), kLayout, {{"scenario", "x.yaml"}});
    for (int k = 0; k < kMessages; ++k) {
      wire::PlantTruth t;
      test::make(t, 3, k);
      t.pose.conservativeResize(std::min<Eigen::Index>(t.pose.size(), wire::kMaxPose));
      record.truth(t);
      wire::TorqueCommand c;
      test::make(c, 3, k);
      if (k == 1) c.answers_sequence = wire::kAnswersNothing;  // a presence: 2^64 − 1
      record.command(c);
      wire::TrajectoryChunk ch;
      test::make(ch, 3, k);
      record.chunk(ch);
      if (k == 2) record.chunk(ch);  // redelivered: recorded once
      wire::ContactWrench w;
      test::make(w, 3, k);
      record.wrench(w);
      wire::NodeStatus s;
      test::make(s, 3, k);
      record.status(s);
      wire::RunControl rc;
      test::make(rc, 3, k);
      record.run_control(rc, k % 2 == 0);
    }
    record.close();
  }
  EXPECT_FALSE(fs::exists(file.string() + "-wal")) << "a closed record is one file";

  const RecordReader reader(file.string());
  EXPECT_EQ(reader.meta("scenario"), "x.yaml");
  EXPECT_EQ(reader.meta("robot"), "spider4");
  EXPECT_EQ(reader.layout().actuators, wire::kMaxActuators);

  int k = 0;
  reader.each_truth([&](const wire::PlantTruth& got) {
    wire::PlantTruth expected;
    test::make(expected, 3, k++);
    expected.pose.conservativeResize(std::min<Eigen::Index>(expected.pose.size(), wire::kMaxPose));
    EXPECT_EQ(test::diff(expected, got), "") << "truth " << k - 1;
  });
  EXPECT_EQ(k, kMessages);
  k = 0;
  reader.each_command([&](const wire::TorqueCommand& got, double received_s) {
    wire::TorqueCommand expected;
    test::make(expected, 3, k);
    if (k == 1) expected.answers_sequence = wire::kAnswersNothing;
    ++k;
    EXPECT_EQ(test::diff(expected, got), "") << "command " << k - 1;
    EXPECT_GE(received_s, 0.0);
  });
  EXPECT_EQ(k, kMessages);
  k = 0;
  reader.each_chunk([&](const wire::TrajectoryChunk& got) {
    wire::TrajectoryChunk expected;
    test::make(expected, 3, k++);
    EXPECT_EQ(test::diff(expected, got), "") << "chunk " << k - 1;
  });
  EXPECT_EQ(k, kMessages) << "a redelivered chunk is recorded once";
  k = 0;
  reader.each_wrench([&](const wire::ContactWrench& got, double) {
    wire::ContactWrench expected;
    test::make(expected, 3, k++);
    EXPECT_EQ(test::diff(expected, got), "");
  });
  EXPECT_EQ(k, kMessages);
  k = 0;
  reader.each_status([&](const wire::NodeStatus& got, double) {
    wire::NodeStatus expected;
    test::make(expected, 3, k++);
    EXPECT_EQ(test::diff(expected, got), "");
  });
  EXPECT_EQ(k, kMessages);
  // Readable without this code: names, not enum numbers, and the joint states as a view.
  EXPECT_EQ(sql_text(file, "SELECT direction, command FROM run_control WHERE rowid <= 4"),
            "sent|configure\nreceived|start\nsent|stop\nreceived|swap\n");
  wire::PlantTruth t3;
  test::make(t3, 3, 3);
  EXPECT_EQ(sql_text(file, "SELECT applied_owner, applied_answer FROM joint_states WHERE sequence_number = " +
                               std::to_string(t3.sequence_number)),
            t3.applied_owner + "|" + std::to_string(t3.applied_answer) + "\n");
  // The joint states the plant published are its truth's fields of the same step.
  k = 0;
  reader.each_joint_state([&](const wire::JointState& js) {
    wire::PlantTruth t;
    test::make(t, 3, k++);
    EXPECT_EQ(js.sequence_number, t.sequence_number);
    EXPECT_EQ(js.positions, t.encoder_positions);
    EXPECT_EQ(js.applied_command, t.applied_command);
    EXPECT_EQ(js.applied_answer, t.applied_answer);
    EXPECT_EQ(js.applied_owner, t.applied_owner);
    EXPECT_EQ(js.flags, t.flags);
  });
  EXPECT_EQ(k, kMessages);
}

// A supervisor killed mid-run (SIGKILL: no destructor, no close) leaves every committed row:
// commits come every 8192 rows or 250 ms, so of 20,000 truths at least 16,384 are on disk, in
// order and intact, and the file opens.
TEST(TopicRecord, AWriterThatDiesLeavesEveryCommittedRow) {
  const fs::path file = temp_file("killed.sqlite");
  constexpr int kWritten = 20000;
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    TopicRecord record(file.string(), kLayout, {});
    for (int k = 0; k < kWritten; ++k) {
      wire::PlantTruth t;
      test::make(t, 0, k % 50);
      t.sequence_number = static_cast<std::uint64_t>(k);
      t.pose.conservativeResize(std::min<Eigen::Index>(t.pose.size(), wire::kMaxPose));
      record.truth(t);
    }
    ::kill(::getpid(), SIGKILL);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_TRUE(fs::exists(file.string() + "-wal")) << "the rows are in the write-ahead log";

  const RecordReader reader(file.string());
  std::uint64_t next = 0;
  reader.each_truth([&](const wire::PlantTruth& got) {
    wire::PlantTruth expected;
    test::make(expected, 0, static_cast<int>(next % 50));
    expected.sequence_number = next;
    expected.pose.conservativeResize(std::min<Eigen::Index>(expected.pose.size(), wire::kMaxPose));
    EXPECT_EQ(test::diff(expected, got), "") << "row " << next;
    ++next;
  });
  EXPECT_GE(next, 16384U);
  EXPECT_LE(next, static_cast<std::uint64_t>(kWritten));
}

TEST(TopicRecord, AFileThatIsNotARecordIsRefusedByName) {
  const fs::path text = temp_file("not-a-record.sqlite");
  std::ofstream(text) << "time,x\n0,1\n";
  try {
    const RecordReader reader(text.string());
    FAIL() << "read a text file as a record";
  } catch (const RecordError& e) {
    EXPECT_NE(std::string(e.what()).find(text.string()), std::string::npos) << e.what();
  }
  const fs::path missing = temp_file("missing.sqlite");
  EXPECT_THROW(RecordReader(missing.string()), RecordError);

  const fs::path other = temp_file("other-format.sqlite");
  {
    TopicRecord record(other.string(), kLayout, {});
    record.set_meta("format", "999");
    record.close();
  }
  try {
    const RecordReader reader(other.string());
    FAIL() << "read a record of another format";
  } catch (const RecordError& e) {
    EXPECT_NE(std::string(e.what()).find("format 999"), std::string::npos) << e.what();
  }
}

}  // namespace
