// tandem-can-storm: an error-frame storm on a SocketCAN interface for the HIL. Writes COUNT
// error frames (CAN_ERR_FLAG | CAN_ERR_PROT, a bit error: counted by a receiver, no change of
// controller state) as fast as the interface takes them, retrying while the queue is full, and
// prints how many went out and how long it took.
//
//   tandem-can-storm IFACE COUNT
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: tandem-can-storm IFACE COUNT\n");
    return 2;
  }
  char* end = nullptr;
  const long count = std::strtol(argv[2], &end, 10);
  if (end == argv[2] || *end != '\0' || count < 1) {
    std::fprintf(stderr, "tandem-can-storm: COUNT: expected an integer >= 1, got '%s'\n", argv[2]);
    return 2;
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) {
    std::fprintf(stderr, "tandem-can-storm: socket: %s\n", std::strerror(errno));
    return 1;
  }
  ifreq ifr{};
  std::snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", argv[1]);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    std::fprintf(stderr, "tandem-can-storm: %s: %s\n", argv[1], std::strerror(errno));
    return 1;
  }
  const int no_filter = 0;  // send only
  ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, nullptr, no_filter);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
    std::fprintf(stderr, "tandem-can-storm: bind %s: %s\n", argv[1], std::strerror(errno));
    return 1;
  }
  can_frame f{};
  f.can_id = CAN_ERR_FLAG | CAN_ERR_PROT;
  f.len = CAN_ERR_DLC;
  f.data[2] = CAN_ERR_PROT_BIT;
  const auto t0 = std::chrono::steady_clock::now();
  long sent = 0, full = 0;
  while (sent < count) {
    if (::write(fd, &f, sizeof f) == static_cast<ssize_t>(sizeof f)) {
      ++sent;
    } else if (errno == ENOBUFS || errno == EAGAIN) {
      ++full;
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    } else if (errno != EINTR) {
      std::fprintf(stderr, "tandem-can-storm: write: %s\n", std::strerror(errno));
      return 1;
    }
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("storm sent=%ld queue_full=%ld seconds=%.3f\n", sent, full, s);
  ::close(fd);
  return 0;
}
