#pragma once
// The HTTP client of `sabat fetch` (libcurl): timeouts, retries with
// exponential backoff on 5xx, 429 (honouring Retry-After), 408 and dropped or
// stalled connections, resumption of an interrupted body with a Range
// request, byte ranges, and the checks that keep an error page or a cut body
// out of the cache. docs/fetch.md describes the policy.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "sabat/core/error.hpp"

namespace sabat::fetch {

struct HttpOptions {
  double connect_timeout_s = 20.0;  //!< TCP + TLS connection
  double timeout_s = 600.0;         //!< one request, whole transfer
  //! A transfer slower than stall_bytes_per_s for stall_time_s is cut (and
  //! retried): a server that stops sending.
  double stall_time_s = 60.0;
  long stall_bytes_per_s = 100;
  int max_attempts = 6;              //!< attempts per request (first + retries)
  double backoff_initial_s = 2.0;    //!< wait before the first retry; doubled each time
  double backoff_max_s = 120.0;      //!< longest wait between attempts
  double retry_after_max_s = 600.0;  //!< a longer Retry-After is not waited for: error
  //! Throws InputError naming the violated constraint.
  void validate() const;
};

//! A byte range [first, last], inclusive as in HTTP's Range header;
//! last = kOpenEnd: from first to the end of the resource.
inline constexpr std::uint64_t kOpenEnd = ~std::uint64_t{0};
struct ByteRange {
  std::uint64_t first = 0;
  std::uint64_t last = 0;
  std::uint64_t size() const { return last - first + 1; }
};

//! A request that failed for good (after the retries, or at once for a
//! status that is not retried). status is the last HTTP status (0: no HTTP
//! response: a connection or timeout error).
class HttpError : public RunError {
 public:
  HttpError(const std::string& what, long status) : RunError(what), status_(status) {}
  long status() const { return status_; }

 private:
  long status_;
};

//! What the body is expected to be: a binary body (GRIB, zip) must not look
//! like an HTML page; a text body (index files, sounding pages) may be
//! HTML only when html_ok.
enum class Body { Binary, Text, Html };

class HttpClient {
 public:
  //! log: one line per retry and per notable event ("retry 2/6 in 4 s: ...").
  explicit HttpClient(HttpOptions options, std::function<void(const std::string&)> log = {});
  ~HttpClient();
  HttpClient(const HttpClient&) = delete;
  HttpClient& operator=(const HttpClient&) = delete;

  //! GET of the whole resource, or of `range`. Retries as the file comment
  //! says; a body cut short is resumed from the byte where it stopped.
  //! HttpError with the URL, the status and what was expected otherwise; a
  //! 404 is not retried.
  std::string get(const std::string& url, Body body, std::optional<ByteRange> range = {});
  //! GET with a request body (POST) and headers, for APIs (CDS). No resume.
  std::string post(const std::string& url, const std::string& data,
                   const std::vector<std::string>& headers);
  //! GET with extra headers (API polling), whole body, text.
  std::string get_with_headers(const std::string& url, const std::vector<std::string>& headers);
  //! HEAD: the HTTP status (200, 404, ...), retried like a GET on 5xx, 429
  //! and connection errors; HttpError when no status could be had.
  long probe(const std::string& url);

  //! Bytes received over all requests (the downloads' traffic).
  std::uint64_t bytes_received() const { return bytes_received_; }
  //! Requests sent (attempts included).
  std::uint64_t requests() const { return requests_; }

 private:
  struct Reply {
    long status = 0;
    std::string body;
  };
  Reply request(const std::string& method, const std::string& url, Body body,
                std::optional<ByteRange> range, const std::string* post_data,
                const std::vector<std::string>& headers);
  void note(const std::string& line) const;

  HttpOptions options_;
  std::function<void(const std::string&)> log_;
  void* curl_ = nullptr;
  std::uint64_t bytes_received_ = 0;
  std::uint64_t requests_ = 0;
};

//! True when `body` starts (after white space) like an HTML document.
bool looks_like_html(const std::string& body);

}  // namespace sabat::fetch
