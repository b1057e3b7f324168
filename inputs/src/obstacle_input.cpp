#include "rowpilot/inputs/obstacle_input.hpp"

#include <algorithm>
#include <charconv>
#include <utility>
#include <variant>

namespace rowpilot::inputs {

namespace {

constexpr std::size_t kMaxDatagramBytes = 2048;

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t at = 0;
  while (at < line.size()) {
    const std::size_t start = line.find_first_not_of(" \t", at);
    if (start == std::string_view::npos) break;
    const std::size_t end = std::min(line.find_first_of(" \t", start), line.size());
    out.push_back(line.substr(start, end - start));
    at = end;
  }
  return out;
}

std::optional<double> number(std::string_view s) {
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc{} || r.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

// One line's report, or why not.
std::variant<maps::ObstacleReport, std::string> report_of(const std::vector<std::string_view>& w) {
  const std::string verb(w[0]);
  if (verb == "clear") {
    if (w.size() != 2) return "'clear' needs one <id>, or *";
    return w[1] == "*" ? maps::clear_all_obstacles() : maps::clear_obstacle(std::string(w[1]));
  }
  if (verb != "disc" && verb != "polygon") return "'" + verb.substr(0, 16) + "' is not disc, polygon or clear";
  if (w.size() < 2) return "'" + verb + "' needs an <id>";
  // The options at the end, then the numbers between.
  std::size_t end = w.size();
  double life = 0.0, height = 0.0;
  bool has_life = false, has_height = false;
  while (end > 2 && w[end - 1].find('=') != std::string_view::npos) {
    const std::string_view opt = w[end - 1];
    const std::string_view key = opt.substr(0, opt.find('='));
    const auto value = number(opt.substr(opt.find('=') + 1));
    if (!value) return "'" + std::string(opt.substr(0, 32)) + "' is not life=<s> or height=<m> with a number";
    if (key == "life" && !has_life) {
      life = *value, has_life = true;
    } else if (key == "height" && !has_height) {
      height = *value, has_height = true;
    } else {
      return "'" + std::string(key.substr(0, 16)) + "=' is not life= or height=, or is given twice";
    }
    --end;
  }
  std::vector<double> v;
  for (std::size_t i = 2; i < end; ++i) {
    const auto x = number(w[i]);
    if (!x) return "'" + std::string(w[i].substr(0, 32)) + "' is not a number";
    v.push_back(*x);
  }
  const std::string id(w[1]);
  if (verb == "disc") {
    if (v.size() != 3) return "'disc' needs <id> <x_m> <y_m> <radius_m>";
    return maps::disc_obstacle(id, {v[0], v[1]}, v[2], life, height);
  }
  if (v.size() < 6 || v.size() % 2 != 0) return "'polygon' needs <id> and 3 or more vertices as <x_m> <y_m> pairs";
  std::vector<Vec2> vertices;
  for (std::size_t i = 0; i < v.size(); i += 2) vertices.push_back({v[i], v[i + 1]});
  return maps::polygon_obstacle(id, std::move(vertices), life, height);
}

std::string shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

ObstacleDatagram parse_obstacle_datagram(std::string_view text) {
  ObstacleDatagram d;
  if (text.size() > kMaxDatagramBytes) {
    d.error = "longer than 2048 bytes";
    return d;
  }
  std::size_t number_of_line = 0;
  for (std::size_t at = 0; at <= text.size();) {
    const std::size_t next = std::min(text.find('\n', at), text.size());
    std::string_view line = text.substr(at, next - at);
    at = next + 1;
    ++number_of_line;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const auto w = words(line);
    if (w.empty()) continue;
    auto r = report_of(w);
    if (auto* why = std::get_if<std::string>(&r)) {
      d.reports.clear();
      d.error = "line " + std::to_string(number_of_line) + ": " + *why;
      return d;
    }
    d.reports.push_back(std::move(std::get<maps::ObstacleReport>(r)));
  }
  if (d.reports.empty()) d.error = "no report in it";
  return d;
}

std::string obstacle_line(const maps::ObstacleReport& r) {
  switch (r.action) {
    case maps::ObstacleAction::clear:
      return "clear " + r.id;
    case maps::ObstacleAction::clear_all:
      return "clear *";
    case maps::ObstacleAction::place:
      break;
  }
  std::string line = r.centre ? "disc " + r.id + " " + shortest(r.centre->x) + " " + shortest(r.centre->y) + " " + shortest(r.radius_m)
                              : "polygon " + r.id;
  for (const Vec2& v : r.vertices) line += " " + shortest(v.x) + " " + shortest(v.y);
  if (r.lifetime_s > 0.0) line += " life=" + shortest(r.lifetime_s);
  if (r.height_m > 0.0) line += " height=" + shortest(r.height_m);
  return line;
}

ObstacleDecoder::ObstacleDecoder(InputKey key, AuthOptions options)
    : auth_(std::in_place, kObstacleTag, std::move(key), std::move(options)) {}

std::vector<maps::ObstacleReport> ObstacleDecoder::feed(std::string_view datagram) {
  if (auth_) {
    const auto payload = auth_->open(datagram);
    if (!payload) return {};
    datagram = *payload;
  }
  ObstacleDatagram d = parse_obstacle_datagram(datagram);
  if (d.error) {
    ++unparsed_;
    last_error_ = *d.error;
  }
  return std::move(d.reports);
}

UdpObstacleInput::UdpObstacleInput(const std::string& host, int port, ObstacleDecoder decoder)
    : socket_(host, port, "obstacle input"), decoder_(std::move(decoder)) {}

std::vector<maps::ObstacleReport> UdpObstacleInput::poll() {
  std::vector<maps::ObstacleReport> out;
  received_ += socket_.drain([&](std::string_view datagram) {
    for (maps::ObstacleReport& r : decoder_.feed(datagram)) out.push_back(std::move(r));
  });
  return out;
}

}  // namespace rowpilot::inputs
