#include <dstmd/app/sweep_manifest.hpp>

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include <dstmd/core/input_error.hpp>

#include "text_file.hpp"

namespace dstmd {

// Generated at build time (cmake/commit_id.cmake).
extern const char* const kBuildCommit;
extern const char* const kBuildVersion;

namespace {

using nlohmann::json;
constexpr const char* kFormat = "dstmd-sweep 1";

std::string iso_utc(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

json stage_json(const StageRecord& s) {
  return json{{"index", s.index},
              {"directory", s.directory},
              {"rate", s.rate},
              {"strain", s.strain},
              {"first_step", s.first_step},
              {"last_step", s.last_step},
              {"steps", s.last_step - s.first_step},
              {"status", s.status},
              {"step", s.step},
              {"wall_seconds", s.wall_seconds},
              {"ns_per_particle_step", s.ns_per_particle_step},
              {"outputs", s.outputs}};
}

}  // namespace

const std::string& dstmd_version() {
  static const std::string v = kBuildVersion;
  return v;
}
const std::string& dstmd_commit() {
  static const std::string c = kBuildCommit;
  return c;
}

void write_manifest(const std::string& path, SweepManifest m) {
  const std::time_t now = std::time(nullptr);
  char host[256] = {0};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = 0;
  m.host = host;
  m.pid = static_cast<long>(getpid());
  m.updated = iso_utc(now);
  m.updated_unix = static_cast<double>(now);
  json stages = json::array();
  for (const auto& s : m.stages) stages.push_back(stage_json(s));
  json member = nullptr;
  if (m.member_index) member = json{{"index", *m.member_index}, {"settings", m.member_settings}};
  const json j{{"format", kFormat},
               {"dstmd", {{"version", m.version}, {"commit", m.commit}}},
               {"status", m.status},
               {"message", m.message},
               {"member", member},
               {"particles", m.particles},
               {"lx", m.lx},
               {"ly", m.ly},
               {"small_diameter", m.small_diameter},
               {"host", m.host},
               {"pid", m.pid},
               {"updated", m.updated},
               {"updated_unix", m.updated_unix},
               {"profile_source", m.profile_source},
               {"profile", m.profile},
               {"stages", stages}};
  replace_text_file(path, j.dump(1) + "\n");
}

SweepManifest read_manifest(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open the sweep manifest");
  json j;
  try {
    j = json::parse(in);
    if (j.at("format").get<std::string>() != kFormat)
      throw InputError(path, 0, "format", "not a dstmd sweep manifest (format '" +
                                              j.at("format").get<std::string>() + "')");
    SweepManifest m;
    m.version = j.at("dstmd").at("version").get<std::string>();
    m.commit = j.at("dstmd").at("commit").get<std::string>();
    m.status = j.at("status").get<std::string>();
    m.message = j.value("message", "");
    if (!j.at("member").is_null()) {
      m.member_index = j.at("member").at("index").get<std::size_t>();
      m.member_settings = j.at("member").at("settings").get<std::string>();
    }
    m.particles = j.at("particles").get<std::size_t>();
    m.lx = j.value("lx", 0.0);
    m.ly = j.value("ly", 0.0);
    m.small_diameter = j.value("small_diameter", 0.0);
    m.host = j.at("host").get<std::string>();
    m.pid = j.at("pid").get<long>();
    m.updated = j.at("updated").get<std::string>();
    m.updated_unix = j.at("updated_unix").get<double>();
    m.profile_source = j.at("profile_source").get<std::string>();
    m.profile = j.at("profile").get<std::string>();
    for (const auto& s : j.at("stages")) {
      StageRecord r;
      r.index = s.at("index").get<std::size_t>();
      r.directory = s.at("directory").get<std::string>();
      r.rate = s.at("rate").get<double>();
      r.strain = s.at("strain").get<double>();
      r.first_step = s.at("first_step").get<std::int64_t>();
      r.last_step = s.at("last_step").get<std::int64_t>();
      r.status = s.at("status").get<std::string>();
      r.step = s.at("step").get<std::int64_t>();
      r.wall_seconds = s.at("wall_seconds").get<double>();
      r.ns_per_particle_step = s.at("ns_per_particle_step").get<double>();
      r.outputs = s.at("outputs").get<std::map<std::string, std::int64_t>>();
      m.stages.push_back(std::move(r));
    }
    return m;
  } catch (const json::exception& e) {
    throw InputError(path, 0, "", std::string("not a readable sweep manifest: ") + e.what());
  }
}

}  // namespace dstmd
