// motiondbd's log: one line per event on stderr, as text or as JSON lines.
//
// text:  2026-12-14T21:00:00.123Z info call id=7 method=GetClip code=OK latency_ms=0.41
// json:  {"time":"2026-12-14T21:00:00.123Z","level":"info","event":"call","id":"7",...}
// Times are UTC. A Log is cheap to share by reference; it is thread-safe (spdlog _mt sink).
#pragma once

#include <spdlog/spdlog.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/status.h"

namespace motiondb::server {

using LogFields = std::vector<std::pair<std::string, nlohmann::json>>;

class Log {
 public:
  // format: "text" | "json"; level: spdlog level name. kInvalidArgument otherwise.
  static Result<std::shared_ptr<Log>> Create(const std::string& format, const std::string& level);
  // A log that writes to the given sink (tests capture lines this way).
  Log(std::shared_ptr<spdlog::logger> logger, bool json);

  void Event(spdlog::level::level_enum level, std::string_view event, const LogFields& fields);
  void Info(std::string_view event, const LogFields& fields = {}) {
    Event(spdlog::level::info, event, fields);
  }
  void Warn(std::string_view event, const LogFields& fields = {}) {
    Event(spdlog::level::warn, event, fields);
  }
  void Error(std::string_view event, const LogFields& fields = {}) {
    Event(spdlog::level::err, event, fields);
  }
  void Flush() { logger_->flush(); }

  // The line (without time and level) that Event writes, for tests.
  std::string Format(std::string_view event, const LogFields& fields) const;

 private:
  std::shared_ptr<spdlog::logger> logger_;
  bool json_;
};

}  // namespace motiondb::server
