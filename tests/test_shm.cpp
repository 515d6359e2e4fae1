// hil::shm on real POSIX shared memory and real processes: channel semantics, 10^7 frames
// across processes without a torn or reordered frame, exact drop counts, a writer killed with
// SIGKILL, garbage in the header and indices, permissions, stale and live segments.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fcntl.h>
#include <signal.h>
#include <string>
#include <thread>

#include "core/clock.hpp"
#include "tests/shm_test_layout.hpp"

using namespace hil;
using namespace hil::shm;
using namespace hil::testing;

namespace {

std::string unique_name(const char* what) {
  return "ehs-hil-test-" + std::to_string(::getpid()) + "-" + what;
}

pid_t spawn(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    const std::string exe = std::string(HIL_BIN_DIR) + "/shm_peer";
    argv.push_back(const_cast<char*>(exe.c_str()));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct TestSegment {
  explicit TestSegment(const char* what) : name(unique_name(what)) {
    auto s = Segment::create(name, test_layout_info());
    EXPECT_TRUE(s.has_value()) << s.error().message;
    seg.emplace(std::move(*s));
    layout = new (seg->payload()) TestLayout{};
    seg->mark_ready();
  }
  std::string name;
  std::optional<Segment> seg;
  TestLayout* layout;
};

}  // namespace

TEST(SpscRing, RejectPolicyRefusesWhenFullAndKeepsOrder) {
  using Ring = SpscRingStorage<TestFrame, 8, FullPolicy::kReject>;
  auto storage = std::make_unique<Ring>();
  RingWriter<Ring> w(storage.get());
  RingReader<Ring> r(storage.get());
  Stamped<TestFrame> f{};
  EXPECT_EQ(r.try_pop(f), ChannelStatus::kEmpty);
  for (std::uint64_t n = 1; n <= 8; ++n) EXPECT_EQ(w.try_push(make_frame(n)), ChannelStatus::kOk);
  EXPECT_EQ(w.try_push(make_frame(9)), ChannelStatus::kFull);
  EXPECT_EQ(r.rejected(), 1u);
  for (std::uint64_t n = 1; n <= 8; ++n) {
    ASSERT_EQ(r.try_pop(f), ChannelStatus::kOk);
    EXPECT_EQ(f.payload.n, n);
    EXPECT_EQ(f.seq, n);
    EXPECT_GT(f.stamp_ns, 0);
  }
  EXPECT_EQ(r.try_pop(f), ChannelStatus::kEmpty);
}

TEST(SpscRing, OverwritePolicyDiscardsOldestAndCountsExactly) {
  using Ring = SpscRingStorage<TestFrame, 8, FullPolicy::kOverwriteOldest>;
  auto storage = std::make_unique<Ring>();
  RingWriter<Ring> w(storage.get());
  RingReader<Ring> r(storage.get());
  for (std::uint64_t n = 1; n <= 18; ++n) EXPECT_EQ(w.try_push(make_frame(n)), ChannelStatus::kOk);
  EXPECT_EQ(r.dropped(), 10u);
  std::vector<std::uint64_t> got;
  r.drain([&](const auto& f) { got.push_back(f.payload.n); });
  ASSERT_EQ(got.size(), 8u);
  EXPECT_EQ(got.front(), 11u);
  EXPECT_EQ(got.back(), 18u);
}

TEST(SampledSignal, NewestValueFreshOrStaleWithSkipCount) {
  auto storage = std::make_unique<SampledSignalStorage<TestFrame, 4>>();
  SampledSignalWriter<TestFrame, 4> w(storage.get());
  SampledSignalReader<TestFrame, 4> r(storage.get());
  TestFrame f{};
  EXPECT_EQ(r.read(f).status, ChannelStatus::kEmpty);
  w.write(make_frame(1));
  auto i = r.read(f);
  EXPECT_EQ(i.status, ChannelStatus::kOk);
  EXPECT_TRUE(i.fresh);
  EXPECT_EQ(f.n, 1u);
  i = r.read(f);
  EXPECT_FALSE(i.fresh);  // zero-order hold: same value again
  EXPECT_EQ(f.n, 1u);
  for (std::uint64_t n = 2; n <= 4; ++n) w.write(make_frame(n));
  i = r.read(f);
  EXPECT_TRUE(i.fresh);
  EXPECT_EQ(f.n, 4u);
  EXPECT_EQ(i.skipped, 2u);
  EXPECT_EQ(i.seq, 4u);
}

// A frame whose tail is unused crosses as its head only: the words past it are neither
// written nor read (their lines stay with their core), and the reader's copy is zero there.
TEST(SampledSignal, OnlyTheHeadOfAFrameCrossesWhenThatIsAllItCarries) {
  auto storage = std::make_unique<SampledSignalStorage<TestFrame, 4>>();
  SampledSignalWriter<TestFrame, 4> w(storage.get());
  SampledSignalReader<TestFrame, 4> r(storage.get());
  constexpr std::size_t kHead = offsetof(TestFrame, data) + 2 * sizeof(std::uint64_t);
  TestFrame full = make_frame(7);
  for (std::uint64_t& d : full.data) d = 0xABCD;
  w.write(full, 0, kHead);
  // Past the head the slot holds what it held before (nothing: zero), not the value's tail.
  const auto& slot = storage->slots[1];
  constexpr std::size_t kHeadWords = (offsetof(shm::Stamped<TestFrame>, payload) + kHead) / 8;
  for (std::size_t i = kHeadWords; i < slot.words.size(); ++i) EXPECT_EQ(slot.words[i].load(), 0u);
  TestFrame got{};
  for (std::uint64_t& d : got.data) d = 0x1111;
  const auto i = r.read_at(1, got, kHead);
  ASSERT_EQ(i.status, ChannelStatus::kOk);
  EXPECT_EQ(got.n, 7u);
  EXPECT_EQ(got.data[0], 0xABCDu);
  EXPECT_EQ(got.data[1], 0xABCDu);
  EXPECT_EQ(got.data[2], 0x1111u);  // not carried: left as it was
  // A reader of the whole frame sees the head and zeros, consistently (same version).
  TestFrame whole{};
  ASSERT_EQ(r.read(whole).status, ChannelStatus::kOk);
  EXPECT_EQ(whole.data[1], 0xABCDu);
  EXPECT_EQ(whole.data[5], 0u);
}

TEST(SampledSignal, InOrderReadsTakeEachHeldFrameAndReportOneThatIsGone) {
  auto storage = std::make_unique<SampledSignalStorage<TestFrame, 4>>();
  SampledSignalWriter<TestFrame, 4> w(storage.get());
  SampledSignalReader<TestFrame, 4> r(storage.get());
  TestFrame f{};
  EXPECT_EQ(r.read_at(1, f).status, ChannelStatus::kEmpty);  // not yet published
  for (std::uint64_t n = 1; n <= 3; ++n) w.write(make_frame(n));
  for (std::uint64_t n = 1; n <= 3; ++n) {  // the writer two ahead: each frame still held
    const auto i = r.read_at(n, f);
    ASSERT_EQ(i.status, ChannelStatus::kOk);
    EXPECT_EQ(f.n, n);
    EXPECT_EQ(i.skipped, 0u);
  }
  EXPECT_EQ(r.read_at(4, f).status, ChannelStatus::kEmpty);
  EXPECT_EQ(r.read_at(0, f).status, ChannelStatus::kEmpty);
  for (std::uint64_t n = 4; n <= 8; ++n) w.write(make_frame(n));
  EXPECT_EQ(r.read_at(4, f).status, ChannelStatus::kBusy);  // slot now holds frame 8
  EXPECT_EQ(f.n, 3u);                                       // untouched
  EXPECT_EQ(r.read_at(8, f).status, ChannelStatus::kOk);
}

TEST(Segment, OwnerOnlyPermissionsAndExclusiveCreate) {
  TestSegment t("perm");
  struct stat st {};
  ASSERT_EQ(::stat(("/dev/shm/" + t.name).c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  auto again = Segment::create(t.name, test_layout_info());
  ASSERT_FALSE(again);
  EXPECT_NE(again.error().message.find("in use by a live rig"), std::string::npos)
      << again.error().message;
}

TEST(Segment, CleanShutdownRemovesTheName) {
  const std::string name = unique_name("clean");
  {
    auto s = Segment::create(name, test_layout_info());
    ASSERT_TRUE(s.has_value());
  }
  struct stat st {};
  EXPECT_NE(::stat(("/dev/shm/" + name).c_str(), &st), 0);
}

TEST(Segment, StaleSegmentOfADeadCreatorIsReplaced) {
  const std::string name = unique_name("stale");
  const pid_t child = fork();
  if (child == 0) {
    auto s = Segment::create(name, test_layout_info());
    _exit(s ? 0 : 1);  // dies without its destructor: the segment stays behind
  }
  ASSERT_EQ(wait_exit(child), 0);
  auto s = Segment::create(name, test_layout_info());
  ASSERT_TRUE(s.has_value()) << s.error().message;
  EXPECT_EQ(s->header().fields.creator_pid, ::getpid());
}

TEST(Segment, ForeignOrCorruptedSegmentsAreRefused) {
  // A foreign object with the rig's name.
  const std::string name = unique_name("foreign");
  const int fd = shm_open(("/" + name).c_str(), O_CREAT | O_RDWR, 0600);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(ftruncate(fd, 4096), 0);
  ASSERT_EQ(write(fd, "not a rig", 9), 9);
  close(fd);
  auto c = Segment::create(name, test_layout_info());
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("not an ehs-hil segment"), std::string::npos)
      << c.error().message;
  auto o = Segment::open(name, test_layout_info());
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().message.find("bad magic"), std::string::npos) << o.error().message;
  Segment::remove(name);

  // Our segment with a wrong layout version or a garbled field.
  TestSegment t("corrupt");
  auto& f = t.seg->header().fields;
  const auto saved = f;
  f.layout.layout_version = 99;
  o = Segment::open(t.name, test_layout_info());
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().message.find("layout_version is 99"), std::string::npos) << o.error().message;
  f = saved;
  f.total_size = 1ULL << 40;
  o = Segment::open(t.name, test_layout_info());
  ASSERT_FALSE(o);
  EXPECT_NE(o.error().message.find("total_size"), std::string::npos);
  f = saved;
  f.layout.type_sizes[0] = 65;
  EXPECT_FALSE(Segment::open(t.name, test_layout_info()));
  f = saved;
  EXPECT_TRUE(Segment::open(t.name, test_layout_info()).has_value());
}

TEST(Segment, GarbageIndicesGiveAnErrorStatusNotACrash) {
  TestSegment t("indices");
  auto& ring = t.layout->ring_overwrite;
  RingWriter<OverwriteRing> w(&ring);
  RingReader<OverwriteRing> r(&ring);
  ASSERT_EQ(w.try_push(make_frame(1)), ChannelStatus::kOk);
  ring.tail.store(1ULL << 50);  // impossible: tail beyond head
  Stamped<TestFrame> f{};
  EXPECT_EQ(r.try_pop(f), ChannelStatus::kCorrupt);
  ring.head.store(5000);  // impossible: more than capacity unread
  ring.tail.store(0);
  RingReader<OverwriteRing> fresh_reader(&ring);
  EXPECT_EQ(fresh_reader.try_pop(f), ChannelStatus::kCorrupt);
  // A slot whose frame sequence does not match its index.
  ring.head.store(1);
  ring.tail.store(0);
  ring.slots[0].words[0].store(77);
  EXPECT_EQ(r.try_pop(f), ChannelStatus::kCorrupt);
  // Latest-value: a published sequence with no matching slot version is never returned.
  t.layout->signal.published.store(123456);
  SampledSignalReader<TestFrame, 4> sr(&t.layout->signal);
  TestFrame tf{};
  EXPECT_EQ(sr.read(tf).status, ChannelStatus::kBusy);
}

TEST(TwoProcesses, TenMillionFramesNoTearNoReorder) {
  TestSegment t("ring");
  constexpr std::uint64_t kCount = 10'000'000;
  const pid_t writer = spawn({"ring", t.name, std::to_string(kCount), "reject"});
  RingReader<RejectRing> r(&t.layout->ring_reject);
  std::uint64_t expect = 1, bad = 0;
  Stamped<TestFrame> f{};
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (expect <= kCount && std::chrono::steady_clock::now() < give_up) {
    const auto st = r.try_pop(f);
    if (st != ChannelStatus::kOk) {
      ASSERT_NE(st, ChannelStatus::kCorrupt);
      continue;
    }
    if (f.payload.n != expect || f.seq != expect || checksum_of(f.payload) != f.payload.checksum)
      ++bad;
    ++expect;
  }
  EXPECT_EQ(wait_exit(writer), 0);
  EXPECT_EQ(expect, kCount + 1);
  EXPECT_EQ(bad, 0u);
}

TEST(TwoProcesses, OverwriteDropCountEqualsSequenceGaps) {
  TestSegment t("overwrite");
  constexpr std::uint64_t kCount = 10'000'000;
  const pid_t writer = spawn({"ring", t.name, std::to_string(kCount), "overwrite"});
  RingReader<OverwriteRing> r(&t.layout->ring_overwrite);
  std::uint64_t last = 0, gaps = 0, bad = 0, received = 0;
  Stamped<TestFrame> f{};
  auto consume = [&](const Stamped<TestFrame>& fr) {
    if (checksum_of(fr.payload) != fr.payload.checksum || fr.payload.n != fr.seq || fr.seq <= last)
      ++bad;
    gaps += fr.seq - last - 1;
    last = fr.seq;
    ++received;
  };
  int status = 0;
  pid_t done = 0;
  std::uint64_t spin = 0;
  while (done == 0) {
    if (r.try_pop(f) == ChannelStatus::kOk) consume(f);
    if (++spin % 64 == 0) std::this_thread::yield();  // a slower reader, so frames are dropped
    if (spin % 4096 == 0) done = waitpid(writer, &status, WNOHANG);
  }
  while (r.try_pop(f) == ChannelStatus::kOk) consume(f);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(last, kCount);
  EXPECT_EQ(gaps, r.dropped());
  EXPECT_EQ(received + r.dropped(), kCount);
}

TEST(TwoProcesses, LatestValueNeverTorn) {
  TestSegment t("signal");
  constexpr std::uint64_t kCount = 3'000'000;
  const pid_t writer = spawn({"signal", t.name, std::to_string(kCount)});
  SampledSignalReader<TestFrame, 4> r(&t.layout->signal);
  TestFrame f{};
  std::uint64_t last = 0, bad = 0, reads = 0;
  // A dead or stuck writer must fail the test, not hang it until ctest's timeout.
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (last < kCount && std::chrono::steady_clock::now() < give_up) {
    const auto i = r.read(f);
    if (i.status != ChannelStatus::kOk) continue;
    ++reads;
    if (checksum_of(f) != f.checksum || f.n != i.seq || i.seq < last) ++bad;
    last = i.seq;
  }
  if (last < kCount) kill(writer, SIGKILL);
  ASSERT_EQ(last, kCount) << "the writer stopped after frame " << last << " (60 s deadline)";
  EXPECT_EQ(wait_exit(writer), 0);
  EXPECT_EQ(bad, 0u);
  EXPECT_GT(reads, 100u);
}

TEST(TwoProcesses, KilledWriterIsReportedDeadAndARestartReattaches) {
  TestSegment t("kill");
  Liveness me(t.seg->header(), Side::kController, 20'000'000);
  pid_t writer = spawn({"beat", t.name});
  const auto until_state = [&](PeerState want, int timeout_ms) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < end) {
      if (me.peer(monotonic_ns()) == want) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  };
  ASSERT_TRUE(until_state(PeerState::kAlive, 5000));
  SampledSignalReader<TestFrame, 4> r(&t.layout->signal);
  TestFrame f{};
  const auto first_frame_by = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (r.read(f).status != ChannelStatus::kOk &&
         std::chrono::steady_clock::now() < first_frame_by) {
  }
  if (r.read(f).status != ChannelStatus::kOk) {
    kill(writer, SIGKILL);
    waitpid(writer, nullptr, 0);
    FAIL() << "the writer wrote no frame within 5 s";
  }
  kill(writer, SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  waitpid(writer, nullptr, 0);  // the launcher reaps its children; so do we
  ASSERT_TRUE(until_state(PeerState::kDead, 1000));
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                      std::chrono::steady_clock::now() - killed)
                      .count();
  EXPECT_LE(ms, 100) << "peer death reported after " << ms << " ms";
  // The channel is still consistent, and a restarted writer continues where the old one was.
  const auto before = r.read(f);
  EXPECT_EQ(before.status, ChannelStatus::kOk);
  EXPECT_EQ(checksum_of(f), f.checksum);
  writer = spawn({"beat", t.name});
  ASSERT_TRUE(until_state(PeerState::kAlive, 5000));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const auto after = r.read(f);
  EXPECT_TRUE(after.fresh);
  EXPECT_GT(after.seq, before.seq);
  EXPECT_EQ(checksum_of(f), f.checksum);
  kill(writer, SIGKILL);
  waitpid(writer, nullptr, 0);
}

TEST(Doorbell, SpinThenBlockWakesAcrossProcessesAndTimesOut) {
  TestSegment t("doorbell");
  Doorbell bell(t.seg->header(), Side::kController);
  std::atomic<bool> flag{false};
  const std::int64_t t0 = monotonic_ns();
  EXPECT_FALSE(bell.wait([&] { return flag.load(); }, 100, 2'000'000, 20'000'000));
  EXPECT_GE(monotonic_ns() - t0, 20'000'000);
  std::thread ringer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    flag = true;
    Doorbell(t.seg->header(), Side::kController).ring();
  });
  EXPECT_TRUE(bell.wait([&] { return flag.load(); }, 100, 1'000'000'000, 2'000'000'000));
  ringer.join();
}
