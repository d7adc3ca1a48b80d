#include "voxmocap/live/line_outputs.h"

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <fcntl.h>
#include <netdb.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <unistd.h>

namespace voxmocap::live {

namespace {

std::string ErrnoText(int e) { return std::strerror(e); }

}  // namespace

JsonlFile::JsonlFile(const std::string& path) : path_(path) {
  if (path == "-") {
    fd_ = STDOUT_FILENO;
    owns_fd_ = false;
    return;
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(path + ": cannot create the skeleton file: " + ErrnoText(errno));
}

JsonlFile::~JsonlFile() { Close(); }

bool JsonlFile::Write(const std::string& line) {
  if (failed_ || fd_ < 0) return false;
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = n < 0 ? errno : ENOSPC;
      error_ = path_ + ": writing failed after " + std::to_string(lines_) + " lines: " + ErrnoText(e);
      failed_ = true;
      // Whatever part of the line went out is cut off again: the file ends on a whole line.
      if (owns_fd_ && done > 0 && ::ftruncate(fd_, bytes_) != 0) {
        error_ += " (and the partial line could not be cut off: " + ErrnoText(errno) + ")";
      }
      return false;
    }
    done += static_cast<size_t>(n);
  }
  bytes_ += static_cast<int64_t>(line.size());
  ++lines_;
  return true;
}

bool JsonlFile::Close() {
  if (fd_ < 0) return !failed_;
  bool ok = true;
  if (owns_fd_) {
    if (::fsync(fd_) != 0 && errno != EINVAL) {
      ok = false;
      if (error_.empty()) error_ = path_ + ": flushing to disk failed: " + ErrnoText(errno);
    }
    if (::close(fd_) != 0) {
      ok = false;
      if (error_.empty()) error_ = path_ + ": closing failed: " + ErrnoText(errno);
    }
  }
  fd_ = -1;
  return ok && !failed_;
}

UdpPeer::UdpPeer(const std::string& host_port) : address_(host_port) {
  std::string host, port;
  if (!host_port.empty() && host_port[0] == '[') {
    const size_t close = host_port.find(']');
    if (close == std::string::npos || close + 1 >= host_port.size() || host_port[close + 1] != ':') {
      throw std::invalid_argument("--udp '" + host_port + "': expected [ipv6]:port");
    }
    host = host_port.substr(1, close - 1);
    port = host_port.substr(close + 2);
  } else {
    const size_t colon = host_port.rfind(':');
    if (colon == std::string::npos || colon == 0) {
      throw std::invalid_argument("--udp '" + host_port + "': expected HOST:PORT");
    }
    host = host_port.substr(0, colon);
    port = host_port.substr(colon + 1);
  }
  char* end = nullptr;
  const long p = port.empty() ? -1 : std::strtol(port.c_str(), &end, 10);
  if (port.empty() || *end != '\0' || p < 1 || p > 65535) {
    throw std::invalid_argument("--udp '" + host_port + "': the port must be a number in 1..65535");
  }
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &found);
  if (rc != 0) throw std::runtime_error("--udp '" + host_port + "': cannot resolve '" + host + "': " + gai_strerror(rc));
  std::string last_error = "no address";
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      last_error = ErrnoText(errno);
      continue;
    }
    // Connected, so that the kernel reports an unreachable peer on the next send.
    if (::connect(fd, a->ai_addr, a->ai_addrlen) == 0) {
      fd_ = fd;
      break;
    }
    last_error = ErrnoText(errno);
    ::close(fd);
  }
  ::freeaddrinfo(found);
  if (fd_ < 0) throw std::runtime_error("--udp '" + host_port + "': " + last_error);
}

UdpPeer::~UdpPeer() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpPeer::Send(const std::string& line) {
  for (int attempt = 0; attempt < 2; ++attempt) {
    const ssize_t n = ::send(fd_, line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(line.size())) {
      ++sent_;
      return true;
    }
    const int e = n < 0 ? errno : EMSGSIZE;
    // A refusal is the error of an earlier datagram (the peer's port was closed); this one
    // is sent again once, and goes out when the peer is back.
    if (e == ECONNREFUSED && attempt == 0) {
      ++refused_;
      error_ = address_ + ": nobody is listening (connection refused)";
      continue;
    }
    if (e == EINTR && attempt == 0) continue;
    ++failed_;
    error_ = address_ + ": " + (e == EMSGSIZE ? std::string("line too long for one datagram") : ErrnoText(e));
    return false;
  }
  ++failed_;
  return false;
}

}  // namespace voxmocap::live
