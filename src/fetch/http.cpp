#include "sabat/fetch/http.hpp"

#include <curl/curl.h>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

namespace sabat::fetch {

namespace {

std::once_flag g_curl_init;

size_t append_body(char* data, size_t size, size_t count, void* user) {
  static_cast<std::string*>(user)->append(data, size * count);
  return size * count;
}

//! libcurl errors after which the same request may succeed: the connection
//! could not be made, was dropped, stalled or timed out.
bool transient(CURLcode rc) {
  switch (rc) {
    case CURLE_COULDNT_CONNECT:
    case CURLE_COULDNT_RESOLVE_HOST:
    case CURLE_OPERATION_TIMEDOUT:
    case CURLE_PARTIAL_FILE:
    case CURLE_RECV_ERROR:
    case CURLE_SEND_ERROR:
    case CURLE_GOT_NOTHING:
    case CURLE_SSL_CONNECT_ERROR:
    case CURLE_HTTP2:
    case CURLE_HTTP2_STREAM:
      return true;
    default:
      return false;
  }
}

std::string html_title(const std::string& body) {
  std::string lower = body.substr(0, 4096);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  const auto a = lower.find("<title>");
  const auto b = lower.find("</title>");
  if (a == std::string::npos || b == std::string::npos || b <= a + 7) return {};
  return body.substr(a + 7, b - a - 7);
}

}  // namespace

void HttpOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw InputError(fmt::format("http: {} = {}: must be a finite number > 0", name, v));
  };
  positive(connect_timeout_s, "connect_timeout_s");
  positive(timeout_s, "timeout_s");
  positive(stall_time_s, "stall_time_s");
  positive(backoff_initial_s, "backoff_initial_s");
  positive(backoff_max_s, "backoff_max_s");
  positive(retry_after_max_s, "retry_after_max_s");
  if (stall_bytes_per_s < 1)
    throw InputError(fmt::format("http: stall_bytes_per_s = {}: must be >= 1", stall_bytes_per_s));
  if (max_attempts < 1 || max_attempts > 100)
    throw InputError(fmt::format("http: max_attempts = {}: must be in 1..100", max_attempts));
  if (backoff_max_s < backoff_initial_s)
    throw InputError(fmt::format("http: backoff_max_s = {} must be >= backoff_initial_s = {}",
                                 backoff_max_s, backoff_initial_s));
}

bool looks_like_html(const std::string& body) {
  std::size_t i = 0;
  while (i < body.size() && i < 64 && std::isspace(static_cast<unsigned char>(body[i]))) ++i;
  std::string head = body.substr(i, 15);
  std::transform(head.begin(), head.end(), head.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return head.rfind("<!doctype html", 0) == 0 || head.rfind("<html", 0) == 0 ||
         head.rfind("<head", 0) == 0 || head.rfind("<?xml", 0) == 0;
}

HttpClient::HttpClient(HttpOptions options, std::function<void(const std::string&)> log)
    : options_(options), log_(std::move(log)) {
  options_.validate();
  std::call_once(g_curl_init, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
  curl_ = curl_easy_init();
  if (curl_ == nullptr) throw RunError("http: curl_easy_init failed");
}

HttpClient::~HttpClient() {
  curl_easy_cleanup(static_cast<CURL*>(curl_));
}

void HttpClient::note(const std::string& line) const {
  if (log_) log_(line);
}

std::string HttpClient::get(const std::string& url, Body body, std::optional<ByteRange> range) {
  return request("GET", url, body, range, nullptr, {}).body;
}

std::string HttpClient::post(const std::string& url, const std::string& data,
                             const std::vector<std::string>& headers) {
  return request("POST", url, Body::Text, std::nullopt, &data, headers).body;
}

std::string HttpClient::get_with_headers(const std::string& url,
                                         const std::vector<std::string>& headers) {
  return request("GET", url, Body::Text, std::nullopt, nullptr, headers).body;
}

long HttpClient::probe(const std::string& url) {
  return request("HEAD", url, Body::Text, std::nullopt, nullptr, {}).status;
}

// Long function: one retry loop whose state (the bytes so far, the resume offset, the attempt)
// every branch updates.
HttpClient::Reply HttpClient::request(const std::string& method, const std::string& url, Body body,
                                      std::optional<ByteRange> range, const std::string* post_data,
                                      const std::vector<std::string>& headers) {
  CURL* c = static_cast<CURL*>(curl_);
  const bool head = method == "HEAD";
  const bool resumable = post_data == nullptr && !head;
  std::string data;            // the body received so far (resumed attempts append)
  std::uint64_t expected = 0;  // the whole body's length, once a response told it
  bool expected_known = false;
  const bool open_range = range && range->last == kOpenEnd;
  if (range && !open_range) {
    expected = range->size();
    expected_known = true;
  }
  std::string last_problem;
  long last_status = 0;
  char errbuf[CURL_ERROR_SIZE];
  for (int attempt = 1; attempt <= options_.max_attempts; ++attempt) {
    curl_easy_reset(c);
    std::string chunk;
    errbuf[0] = '\0';
    curl_easy_setopt(c, CURLOPT_URL, url.c_str());
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(c, CURLOPT_ERRORBUFFER, errbuf);
    curl_easy_setopt(c, CURLOPT_FOLLOWLOCATION, 1L);
    curl_easy_setopt(c, CURLOPT_MAXREDIRS, 8L);
    curl_easy_setopt(c, CURLOPT_USERAGENT, "sabat-fetch");
    curl_easy_setopt(c, CURLOPT_CONNECTTIMEOUT_MS,
                     static_cast<long>(options_.connect_timeout_s * 1000.0));
    curl_easy_setopt(c, CURLOPT_TIMEOUT_MS, static_cast<long>(options_.timeout_s * 1000.0));
    curl_easy_setopt(c, CURLOPT_LOW_SPEED_LIMIT, options_.stall_bytes_per_s);
    curl_easy_setopt(c, CURLOPT_LOW_SPEED_TIME,
                     std::max(1L, static_cast<long>(std::lround(options_.stall_time_s))));
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, append_body);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, &chunk);
    if (head) curl_easy_setopt(c, CURLOPT_NOBODY, 1L);
    if (post_data != nullptr) {
      curl_easy_setopt(c, CURLOPT_POSTFIELDS, post_data->c_str());
      curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(post_data->size()));
    }
    curl_slist* list = nullptr;
    for (const std::string& h : headers) list = curl_slist_append(list, h.c_str());
    if (list != nullptr) curl_easy_setopt(c, CURLOPT_HTTPHEADER, list);
    std::string range_text;
    const bool resuming = !data.empty();
    if (open_range) {
      range_text = fmt::format("{}-", range->first + data.size());
    } else if (range) {
      range_text = fmt::format("{}-{}", range->first + data.size(), range->last);
    } else if (resuming) {
      range_text = fmt::format("{}-", data.size());
    }
    if (!range_text.empty()) curl_easy_setopt(c, CURLOPT_RANGE, range_text.c_str());

    ++requests_;
    const CURLcode rc = curl_easy_perform(c);
    if (list != nullptr) curl_slist_free_all(list);
    long status = 0;
    curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &status);
    curl_off_t retry_after = 0;
    curl_easy_getinfo(c, CURLINFO_RETRY_AFTER, &retry_after);
    curl_off_t content_length = -1;
    curl_easy_getinfo(c, CURLINFO_CONTENT_LENGTH_DOWNLOAD_T, &content_length);
    char* ctype = nullptr;
    curl_easy_getinfo(c, CURLINFO_CONTENT_TYPE, &ctype);
    const std::string content_type = ctype != nullptr ? ctype : "";
    bytes_received_ += chunk.size();
    last_status = status;
    const std::string where_range =
        range_text.empty() ? "" : fmt::format(" (bytes {})", range_text);

    bool retry = false;
    double wait_s = 0.0;
    if (rc != CURLE_OK) {
      // A body cut short (connection dropped, stalled, timed out) keeps
      // what arrived when the server answered the request as asked (206 to a
      // range, 200 to a plain GET), and the next attempt asks for the rest.
      if (resumable && status >= 200 && status < 300 && !chunk.empty()) {
        const bool as_asked = range_text.empty() ? status == 200 : status == 206;
        if (as_asked) {
          if (!expected_known && content_length >= 0 && !resuming && !range) {
            expected = static_cast<std::uint64_t>(content_length);
            expected_known = true;
          }
          data += chunk;
          // All the bytes asked for, and yet the server claimed more and
          // closed: its Content-Length is wrong, so are perhaps the bytes.
          // Start again from the first byte.
          if (expected_known && data.size() >= expected) {
            data.clear();
            expected_known = range.has_value() && !open_range;
          }
        }
      }
      last_problem =
          fmt::format("{}{}: {} ({} bytes of the body received so far)", url, where_range,
                      *errbuf ? errbuf : curl_easy_strerror(rc), data.size());
      if (!transient(rc)) throw HttpError(last_problem, status);
      retry = true;
    } else if (status == 404 || status == 410) {
      if (head) return {status, {}};
      throw HttpError(fmt::format("{}: HTTP {} (not found)", url, status), status);
    } else if (status == 429 || status == 408 || status >= 500) {
      last_problem = fmt::format("{}{}: HTTP {}", url, where_range, status);
      if (retry_after > 0) {
        if (static_cast<double>(retry_after) > options_.retry_after_max_s)
          throw HttpError(fmt::format("{}; the server asks to retry after {} s, more than the "
                                      "{} s sabat waits",
                                      last_problem, retry_after, options_.retry_after_max_s),
                          status);
        wait_s = static_cast<double>(retry_after);
        last_problem += fmt::format(", Retry-After {} s", retry_after);
      }
      retry = true;
    } else if (status < 200 || status >= 300) {
      if (head) return {status, {}};
      throw HttpError(fmt::format("{}{}: HTTP {}, expected 200 or 206", url, where_range, status),
                      status);
    } else if (head) {
      return {status, {}};
    } else {
      const bool html_type = content_type.find("text/html") != std::string::npos;
      if (body != Body::Html && (looks_like_html(chunk) || (body == Body::Binary && html_type))) {
        const std::string title = html_title(chunk);
        last_problem = fmt::format(
            "{}{}: the server sent an HTML page{} ({} bytes, Content-Type '{}') where {} was "
            "expected",
            url, where_range, title.empty() ? "" : fmt::format(" \"{}\"", title), chunk.size(),
            content_type, body == Body::Binary ? "a data file" : "a text index");
        data.clear();
        expected_known = range.has_value() && !open_range;
        retry = true;
      } else {
        if (!range_text.empty() && status == 200) {
          if (range)
            throw HttpError(fmt::format("{}: the server ignored the Range header (asked for bytes "
                                        "{}, answered 200 with the whole file)",
                                        url, range_text),
                            status);
          data.clear();  // a resume answered with the whole file: start again from it
        }
        if (!resuming && !range && content_length >= 0) {
          expected = static_cast<std::uint64_t>(content_length);
          expected_known = true;
        }
        data += chunk;
        if (expected_known && data.size() != expected) {
          last_problem = fmt::format("{}{}: the body has {} bytes, expected {}{}", url, where_range,
                                     data.size(), expected,
                                     range ? " (the requested range)" : " (Content-Length)");
          data.clear();
          expected_known = range.has_value() && !open_range;
          retry = true;
        } else {
          return {status, std::move(data)};
        }
      }
    }
    if (!retry) break;
    if (attempt == options_.max_attempts) break;
    const double backoff =
        std::min(options_.backoff_max_s, options_.backoff_initial_s * std::ldexp(1.0, attempt - 1));
    wait_s = std::max(wait_s, backoff);
    note(fmt::format("retry {}/{} in {:g} s: {}", attempt + 1, options_.max_attempts, wait_s,
                     last_problem));
    std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
  }
  throw HttpError(
      fmt::format("{} (gave up after {} attempts)", last_problem, options_.max_attempts),
      last_status);
}

}  // namespace sabat::fetch
