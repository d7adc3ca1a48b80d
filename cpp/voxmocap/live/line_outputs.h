// Where skeleton lines go: a JSON Lines file and a UDP peer. Neither throws once open: a
// write that fails is reported through error() and counted, so that one failing output
// never stops the others or the capture.
#pragma once

#include <cstdint>
#include <string>

namespace voxmocap::live {

// A JSON Lines file, or standard output for "-". Each line goes out whole in one write;
// a write that fails part-way (a full disk) is cut back off the file, so the file always
// ends with a complete line, and the file then takes no more lines (it is valid, and what
// follows would have a hole in it).
class JsonlFile {
 public:
  // Throws std::runtime_error naming the path when it cannot be created.
  explicit JsonlFile(const std::string& path);
  ~JsonlFile();
  JsonlFile(const JsonlFile&) = delete;
  JsonlFile& operator=(const JsonlFile&) = delete;

  // False once writing has failed (error() says why).
  bool Write(const std::string& line);
  // Flushes to the disk and closes; idempotent. False if that failed.
  bool Close();

  bool failed() const { return failed_; }
  const std::string& error() const { return error_; }
  const std::string& path() const { return path_; }
  int64_t lines() const { return lines_; }

 private:
  std::string path_;
  int fd_ = -1;
  bool owns_fd_ = true;
  bool failed_ = false;
  std::string error_;
  int64_t lines_ = 0;
  int64_t bytes_ = 0;
};

// One datagram a line to host:port (an IPv4 or IPv6 address or a host name). UDP has no
// connection: a peer that is not listening shows as refused sends (ICMP port unreachable),
// counted, and the lines go on being sent, so a consumer started later picks the stream up.
class UdpPeer {
 public:
  // "host:port" or "[v6]:port". Throws std::invalid_argument for a malformed address,
  // std::runtime_error when the host cannot be resolved.
  explicit UdpPeer(const std::string& host_port);
  ~UdpPeer();
  UdpPeer(const UdpPeer&) = delete;
  UdpPeer& operator=(const UdpPeer&) = delete;

  // False when this line was not sent (error() says why).
  bool Send(const std::string& line);

  const std::string& address() const { return address_; }
  int64_t sent() const { return sent_; }
  int64_t failed() const { return failed_; }
  int64_t refused() const { return refused_; }
  const std::string& error() const { return error_; }

 private:
  std::string address_;
  int fd_ = -1;
  int64_t sent_ = 0, failed_ = 0, refused_ = 0;
  std::string error_;
};

}  // namespace voxmocap::live
