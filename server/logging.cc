#include "server/logging.h"

#include <spdlog/sinks/stdout_sinks.h>

namespace motiondb::server {

Result<std::shared_ptr<Log>> Log::Create(const std::string& format, const std::string& level) {
  if (format != "text" && format != "json") {
    return InvalidArgument("log format must be text or json, got \"" + format + "\"");
  }
  const auto lvl = spdlog::level::from_str(level);
  // from_str answers "off" for any unknown name; accept "off" only when asked for.
  if (lvl == spdlog::level::off && level != "off") {
    return InvalidArgument("unknown log level \"" + level + "\"");
  }
  auto sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>("motiondbd", sink);
  logger->set_level(lvl);
  logger->flush_on(spdlog::level::info);  // a log line per call is the point: never buffer it
  const bool json = format == "json";
  if (json) {
    logger->set_pattern(R"({"time":"%Y-%m-%dT%H:%M:%S.%eZ","level":"%l",%v})",
                        spdlog::pattern_time_type::utc);
  } else {
    logger->set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %l %v", spdlog::pattern_time_type::utc);
  }
  return std::make_shared<Log>(std::move(logger), json);
}

Log::Log(std::shared_ptr<spdlog::logger> logger, bool json)
    : logger_(std::move(logger)), json_(json) {}

std::string Log::Format(std::string_view event, const LogFields& fields) const {
  if (json_) {
    // The pattern supplies the braces and the time and level members.
    std::string out = "\"event\":" + nlohmann::json(std::string(event)).dump();
    for (const auto& [k, v] : fields) {
      out += "," + nlohmann::json(k).dump() + ":" +
             v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    }
    return out;
  }
  std::string out(event);
  for (const auto& [k, v] : fields) {
    out += " " + k + "=";
    if (v.is_string()) {
      const auto& s = v.get_ref<const std::string&>();
      // Quote values with spaces or quotes so a line stays machine-splittable.
      if (s.empty() || s.find_first_of(" \"=\t\n") != std::string::npos) {
        out += v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
      } else {
        out += s;
      }
    } else {
      out += v.dump();
    }
  }
  return out;
}

void Log::Event(spdlog::level::level_enum level, std::string_view event, const LogFields& fields) {
  if (!logger_->should_log(level)) return;
  logger_->log(level, "{}", Format(event, fields));
}

}  // namespace motiondb::server
