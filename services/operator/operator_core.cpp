#include "operator_core.hpp"

#include <poll.h>
#include <pwd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <iomanip>
#include <map>
#include <ostream>
#include <set>
#include <sstream>
#include <thread>

#include "estop_agent_protocol.hpp"
#include "undertow/dds_runtime/conversions.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace undertow::ops {

namespace topics = dds::topics;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

const char* healthName(idl::HealthState s) {
  switch (s) {
    case idl::HEALTH_STARTING: return "starting";
    case idl::HEALTH_OK: return "ok";
    case idl::HEALTH_DEGRADED: return "degraded";
    case idl::HEALTH_STOPPING: return "stopping";
  }
  return "?";
}

const char* activityName(idl::ServiceActivity a) {
  switch (a) {
    case idl::ACTIVITY_IDLE: return "idle";
    case idl::ACTIVITY_WAITING: return "waiting";
    case idl::ACTIVITY_WORKING: return "working";
  }
  return "?";
}

const char* errorName(idl::ServiceError e) {
  switch (e) {
    case idl::SERVICE_ERROR_NONE: return "none";
    case idl::SERVICE_ERROR_ESTOP: return "estop";
    case idl::SERVICE_ERROR_PLAN: return "plan";
    case idl::SERVICE_ERROR_SIGNATURE: return "signature";
    case idl::SERVICE_ERROR_PEERS_SILENT: return "peers_silent";
  }
  return "?";
}

long long unixNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string vec(const std::vector<double>& v) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(3) << "[";
  for (std::size_t i = 0; i < v.size(); ++i) o << (i ? " " : "") << v[i];
  o << "]";
  return o.str();
}

const char* trialStatus(idl::TrialStatus s) {
  switch (s) {
    case idl::TRIAL_COMPLETED: return "completed";
    case idl::TRIAL_REJECTED: return "rejected";
    case idl::TRIAL_ABORTED: return "aborted";
    case idl::TRIAL_FAILED: return "failed";
  }
  return "?";
}

const char* planStatus(idl::PlanStatus s) {
  switch (s) {
    case idl::PLAN_OPTIMAL: return "optimal";
    case idl::PLAN_INFEASIBLE: return "infeasible";
    case idl::PLAN_UNBOUNDED: return "unbounded";
    case idl::PLAN_ERROR: return "error";
  }
  return "?";
}

/// The stage's name, as the supervisor's metrics and logs spell it.
const char* stageName(idl::CampaignStage stage) {
  switch (stage) {
    case idl::STAGE_INIT: return "init";
    case idl::STAGE_WAIT_SERVICES: return "wait_services";
    case idl::STAGE_LEARNING: return "learning";
    case idl::STAGE_SIGNATURE: return "signature";
    case idl::STAGE_PLAN: return "plan";
    case idl::STAGE_REFINE: return "refine";
    case idl::STAGE_EXECUTE: return "execute";
    case idl::STAGE_REPORT: return "report";
    case idl::STAGE_DONE: return "done";
    case idl::STAGE_FAILED: return "failed";
    case idl::STAGE_STOPPED: return "stopped";
    case idl::STAGE_REFUSED: return "refused";
  }
  return "?";
}

/// The newest campaign (largest id: ids are start times) among the latched
/// reports: waits up to `timeout` for the first (discovery), then 300 ms more.
std::optional<CampaignSeen> newestCampaign(dds::Reader<idl::CampaignReport>& reports, std::chrono::milliseconds timeout) {
  std::map<unsigned long long, CampaignSeen> seen;
  auto end = Clock::now() + timeout;
  bool first = true;
  while (Clock::now() < end) {
    if (!seen.empty() && first) {
      first = false;
      end = std::min(end, Clock::now() + 300ms);
    }
    auto r = reports.take(20ms);
    if (!r) continue;
    CampaignSeen c{std::to_string(r->campaign_id()), stageName(r->stage()), r->detail(), r->finished(), r->trials(), r->t_opt_s()};
    seen[r->campaign_id()] = c;
  }
  if (seen.empty()) return std::nullopt;
  return seen.rbegin()->second;
}

}  // namespace

Status collectStatus(dds::Runtime& rt, std::chrono::milliseconds window) {
  auto& beats = rt.makeReader<idl::Heartbeat>(topics::kHeartbeat, topics::kProfileHeartbeat,
                                              [](const idl::Heartbeat& h) { return dds::check(h); });
  auto& states = rt.makeReader<idl::JointState>(topics::kJointState, topics::kProfileState,
                                                [](const idl::JointState& j) { return dds::check(j); });
  auto& reports = rt.makeReader<idl::CampaignReport>(topics::kCampaignReport, topics::kProfileLatched,
                                                     [](const idl::CampaignReport& r) { return dds::check(r); });
  std::map<std::string, std::pair<idl::Heartbeat, Clock::time_point>> last;
  std::map<std::string, TrialSeen> trials;
  std::map<unsigned long long, CampaignSeen> campaigns;
  // Discovery of the services' participants takes 0.1-3 s on a busy host:
  // listen until no new service (or matched heartbeat writer) has appeared for
  // `window`, at most 4 windows.
  const auto start = Clock::now();
  auto settled = start + window;
  int writers = 0;
  while (Clock::now() < std::min(settled, start + 4 * window)) {
    bool any = false;
    while (auto h = beats.take(0ms)) {
      // One row per service and arm ("gateway@left": several arms on one domain).
      const std::string name = h->arm().empty() ? h->service() : h->service() + "@" + h->arm();
      if (last.find(name) == last.end()) settled = Clock::now() + window;
      last[name] = {*h, Clock::now()};
      any = true;
    }
    if (beats.matchedWriters() > writers) {
      writers = beats.matchedWriters();
      settled = std::max(settled, Clock::now() + window);
    }
    while (auto j = states.take(0ms)) {
      trials[j->source() + "@" + j->arm()] = TrialSeen{j->source(), j->trial_id(), j->running()};
      any = true;
    }
    while (auto r = reports.take(0ms)) {
      campaigns[r->campaign_id()] = CampaignSeen{std::to_string(r->campaign_id()), stageName(r->stage()), r->detail(),
                                                 r->finished(), r->trials(), r->t_opt_s()};
      any = true;
    }
    if (!any) std::this_thread::sleep_for(10ms);
  }
  Status s;
  const auto now = Clock::now();
  for (const auto& [key, entry] : last) {
    const idl::Heartbeat& h = entry.first;
    s.services.push_back(ServiceSeen{h.service(), healthName(h.state()), h.detail(), activityName(h.activity()),
                                     errorName(h.error()), h.interface_version(),
                                     std::chrono::duration<double>(now - entry.second).count(), h.arm()});
  }
  if (!campaigns.empty()) s.campaign = campaigns.rbegin()->second;
  for (const auto& [src, t] : trials) s.trials.push_back(t);
  return s;
}

void printStatus(const Status& s, int domain, std::ostream& out) {
  out << "domain " << domain << ": " << s.services.size() << " service(s) seen\n";
  std::set<unsigned long> versions;
  for (const auto& v : s.services) versions.insert(v.interface_version);
  if (!versions.empty()) {
    out << "interface version(s) seen:";
    for (unsigned long v : versions) out << " " << v;
    const bool ok = versions.size() == 1 && *versions.begin() == idl::UNDERTOW_INTERFACE_VERSION;
    out << " (this CLI: " << idl::UNDERTOW_INTERFACE_VERSION << (ok ? ")" : "; MISMATCH: a supervisor refuses such services)") << "\n";
  }
  out << std::left << std::setw(14) << "SERVICE" << std::setw(10) << "ARM" << std::setw(10) << "STATE" << std::setw(9) << "ACTIVITY" << std::setw(13)
      << "ERROR" << std::setw(7) << "IFACE" << std::setw(8) << "AGE_S" << "DETAIL\n";
  for (const auto& v : s.services) {
    std::ostringstream age;
    age << std::fixed << std::setprecision(1) << v.age_s;
    out << std::left << std::setw(14) << v.service << std::setw(10) << (v.arm.empty() ? "-" : v.arm) << std::setw(10) << v.state << std::setw(9) << v.activity << std::setw(13)
        << v.error << std::setw(7) << ("v" + std::to_string(v.interface_version)) << std::setw(8) << age.str() << v.detail << "\n";
  }
  if (s.campaign) {
    const CampaignSeen& c = *s.campaign;
    out << "campaign " << c.campaign_id << ": stage " << c.state << (c.detail.empty() ? "" : " (" + c.detail + ")")
        << (c.finished ? ", finished" : "") << (c.trials ? ", " + std::to_string(c.trials) + " trials" : "") << "\n";
  } else {
    out << "campaign: none seen\n";
  }
  for (const auto& t : s.trials) {
    out << "trial (" << t.source << "): " << (t.trial_id == 0 ? std::string("none yet") : std::to_string(t.trial_id))
        << (t.trial_id == 0 ? "" : t.running ? " running" : " done") << "\n";
  }
}

void printTopics(std::ostream& out) {
  struct Row {
    const char *topic, *profile, *type;
  };
  const Row rows[] = {
      {topics::kJointState, topics::kProfileState, "JointState"},
      {topics::kTrialRequest, topics::kProfileTrial, "TrialRequest"},
      {topics::kTrialResult, topics::kProfileTrial, "TrialResult"},
      {topics::kLearnedPattern, topics::kProfileLatched, "LearnedPattern"},
      {topics::kRefinementRequest, topics::kProfileLatched, "RefinementRequest"},
      {topics::kSignature, topics::kProfileLatched, "DynamicsSignature"},
      {topics::kSignatureRequest, topics::kProfileLatched, "SignatureRequest"},
      {topics::kSynthesisRequest, topics::kProfileTrial, "SynthesisRequest"},
      {topics::kTorquePattern, topics::kProfileTrial, "TorquePattern"},
      {topics::kPlanRequest, topics::kProfileLatched, "PlanRequest"},
      {topics::kPlan, topics::kProfileLatched, "Plan"},
      {topics::kCampaignCommand, topics::kProfileCommand, "CampaignCommand"},
      {topics::kCampaignReport, topics::kProfileLatched, "CampaignReport"},
      {topics::kHeartbeat, topics::kProfileHeartbeat, "Heartbeat"},
  };
  out << std::left << std::setw(24) << "TOPIC" << std::setw(11) << "QOS" << "TYPE\n";
  for (const Row& r : rows) out << std::left << std::setw(24) << r.topic << std::setw(11) << r.profile << "undertow::idl::" << r.type << "\n";
}

CommandOutcome sendCommand(dds::Runtime& rt, CommandKind kind, const std::string& issuer, const std::string& note,
                           std::chrono::milliseconds timeout) {
  CommandOutcome o;
  const auto called = Clock::now();
  // The writer first: its matching is what an e-stop waits for. With
  // DDS-Security, an identity whose permissions do not grant publishing
  // ut/campaign_command gets no writer (its own access control refuses it).
  dds::Writer<idl::CampaignCommand>* writer = nullptr;
  try {
    writer = &rt.makeWriter<idl::CampaignCommand>(topics::kCampaignCommand, topics::kProfileCommand,
                                                   [](const idl::CampaignCommand& c) { return dds::check(c); });
  } catch (const std::runtime_error& e) {
    o.refused = true;
    o.message = std::string("refused: this participant may not publish ") + topics::kCampaignCommand +
                (rt.options().security.enabled ? " (its DDS-Security permissions do not grant it)" : "") + ": " + e.what();
    return o;
  }
  auto& beats = rt.makeReader<idl::Heartbeat>(topics::kHeartbeat, topics::kProfileHeartbeat,
                                              [](const idl::Heartbeat& h) { return dds::check(h); });
  idl::CampaignCommand c;
  c.issuer(issuer);
  c.note(note);
  if (kind == CommandKind::Estop) {
    c.kind(idl::CAMPAIGN_ESTOP);
  } else {
    auto& reports = rt.makeReader<idl::CampaignReport>(topics::kCampaignReport, topics::kProfileLatched,
                                                       [](const idl::CampaignReport& r) { return dds::check(r); });
    const auto campaign = newestCampaign(reports, timeout / 2);
    if (!campaign) {
      o.message = "no campaign seen on ut/campaign_report" + (rt.options().arm.empty() ? std::string() : " for arm " + rt.options().arm);
      return o;
    }
    o.campaign_id = campaign->campaign_id;
    const unsigned long long id = std::strtoull(campaign->campaign_id.c_str(), nullptr, 10);
    c.kind(kind == CommandKind::Stop ? idl::CAMPAIGN_STOP : idl::CAMPAIGN_START);
    c.command_id(kind == CommandKind::Stop ? id + 1 : id);  // a START carries the campaign id
  }
  const auto spent = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - called);
  CommandOutcome sent = sendOn(*writer, beats, kind, c, "", timeout - spent, {});
  sent.campaign_id = o.campaign_id;
  const auto shift = [&spent](double& t) { if (t >= 0) t += static_cast<double>(spent.count()); };
  shift(sent.matched_ms);
  shift(sent.acknowledged_ms);
  shift(sent.confirmed_ms);
  return sent;
}

CommandOutcome sendOn(dds::Writer<idl::CampaignCommand>& commands, dds::Reader<idl::Heartbeat>& beats, CommandKind kind,
                      const idl::CampaignCommand& c, const std::string& arm, std::chrono::milliseconds timeout,
                      const std::function<void(const CommandOutcome&)>& on_first_write) {
  CommandOutcome o;
  const auto called = Clock::now();
  const auto end = called + timeout;
  const auto since = [&called]() { return std::chrono::duration<double, std::milli>(Clock::now() - called).count(); };
  if (kind != CommandKind::Estop) {
    o.campaign_id = std::to_string(kind == CommandKind::Stop ? c.command_id() - 1 : c.command_id());
  }
  // Volatile: written whenever a reader is matched, every 20 ms, until confirmed
  // (estop) or, for stop/resume, until every command reader of the services
  // seen is matched (a gateway among them) and 300 ms more have passed. The
  // first match alone is not enough: the supervisor's reader often matches
  // before the gateway's, and a stop that only the supervisor saw paused the
  // campaign while the gateway ran its trial to the end.
  std::set<std::string> readers_seen;
  std::map<std::string, bool> gateways;  // gateway@arm -> its latest heartbeat says e-stop active
  Clock::time_point first{}, all_matched{};
  std::size_t matched = 0;
  while (Clock::now() < end) {
    matched = static_cast<std::size_t>(std::max(0, commands.matchedReaders()));
    if (matched > 0 && o.matched_ms < 0) o.matched_ms = since();
    bool wrote = false;
    if (matched > 0 && commands.write(c)) {
      wrote = true;
      if (!o.sent) {
        o.sent = true;
        first = Clock::now();
        o.first_write_unix_ns = unixNowNs();
        if (on_first_write) on_first_write(o);
      }
    }
    for (auto h = beats.take(0ms); h; h = beats.take(0ms)) {
      if (!arm.empty() && h->arm() != arm) continue;
      const std::string svc = h->arm().empty() ? h->service() : h->service() + "@" + h->arm();
      const bool gateway = svc.rfind("gateway", 0) == 0;
      if (gateway) gateways[svc] = h->error() == idl::SERVICE_ERROR_ESTOP;
      if (gateway || svc.rfind("learning", 0) == 0 || svc.rfind("supervisor", 0) == 0) readers_seen.insert(svc);
    }
    if (kind == CommandKind::Estop && o.sent && !gateways.empty() &&
        std::all_of(gateways.begin(), gateways.end(), [](const auto& g) { return g.second; })) {
      o.confirmed = true;
      o.confirmed_ms = since();
      o.confirmed_unix_ns = unixNowNs();
      break;
    }
    if (kind != CommandKind::Estop && o.sent) {
      const bool complete = !gateways.empty() && matched >= readers_seen.size();
      if (!complete) all_matched = Clock::time_point{};
      else if (all_matched == Clock::time_point{}) all_matched = Clock::now();
      if (complete && Clock::now() - all_matched > 300ms && Clock::now() - first > 300ms) break;
    }
    // Reliable: the readers matched so far acknowledged the command (an
    // e-stop's delivery; the gateway's heartbeat then confirms the hold).
    if (wrote && !o.acknowledged && commands.waitForAcknowledgments(20ms)) {
      o.acknowledged = true;
      o.acknowledged_ms = since();
    } else {
      std::this_thread::sleep_for(wrote ? 5ms : 2ms);
    }
  }
  o.readers_matched = matched;
  o.readers_expected = readers_seen.size();
  o.gateways_seen = gateways.size();
  const bool gateway_seen = !gateways.empty();
  o.reached = o.sent && gateway_seen && matched >= readers_seen.size();
  std::string names;
  for (const auto& g : gateways) names += (names.empty() ? "" : ", ") + g.first;
  if (!o.sent) o.message = "no reader of ut/campaign_command matched within the timeout (no service on this domain?)";
  else if (kind == CommandKind::Estop && o.confirmed)
    o.message = gateways.size() == 1 ? "e-stop active on the gateway (" + names + ")"
                                     : "e-stop active on " + std::to_string(gateways.size()) + " gateways (" + names + ")";
  else if (kind == CommandKind::Estop)
    o.message = gateway_seen ? "e-stop sent, not confirmed by every gateway seen (" + names + ")"
                             : "e-stop sent, not confirmed by a gateway (none seen)";
  else if (!gateway_seen) o.message = std::string(kind == CommandKind::Stop ? "stop" : "resume") + " sent for campaign " + o.campaign_id + ", but no gateway was seen";
  else if (matched < readers_seen.size())
    o.message = std::string(kind == CommandKind::Stop ? "stop" : "resume") + " sent for campaign " + o.campaign_id + " to " +
                std::to_string(matched) + " of " + std::to_string(readers_seen.size()) + " command readers";
  else o.message = std::string(kind == CommandKind::Stop ? "stop" : "resume") + " sent for campaign " + o.campaign_id;
  return o;
}

std::string outcomeFigures(const CommandOutcome& o) {
  std::ostringstream out;
  out << " (first_write_unix_ns=" << o.first_write_unix_ns << " matched_ms=" << o.matched_ms
      << " acknowledged_ms=" << o.acknowledged_ms << " confirmed_ms=" << o.confirmed_ms
      << " confirmed_unix_ns=" << o.confirmed_unix_ns << ")";
  return out.str();
}

namespace {

/// Reads one LF-terminated line from `fd` within `timeout` (false: none, too long or closed).
bool readLine(int fd, std::string& line, std::chrono::milliseconds timeout) {
  line.clear();
  const auto end = Clock::now() + timeout;
  char c = 0;
  while (line.size() < kEstopAgentLineMax) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
    pollfd p{fd, POLLIN, 0};
    if (left <= 0 || ::poll(&p, 1, static_cast<int>(left)) <= 0) return false;
    if (::read(fd, &c, 1) != 1) return false;
    if (c == '\n') return true;
    line.push_back(c);
  }
  return false;
}

void writeLine(int fd, const std::string& line) {
  const std::string out = line + "\n";
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::send(fd, out.data() + done, out.size() - done, MSG_NOSIGNAL);
    if (n <= 0) return;  // the CLI went away: the e-stop goes on regardless
    done += static_cast<std::size_t>(n);
  }
}

std::vector<std::string> tabFields(const std::string& line) {
  std::vector<std::string> f(1);
  for (char c : line) {
    if (c == '\t') f.emplace_back();
    else f.back().push_back(c);
  }
  return f;
}

/// "operator:USER@HOST via agent" for the peer of a Unix socket.
std::string peerIssuer(int fd) {
  ucred cred{};
  socklen_t len = sizeof cred;
  std::string user = "?";
  if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) == 0) {
    passwd pw{};
    passwd* found = nullptr;
    char buf[1024];
    user = ::getpwuid_r(cred.uid, &pw, buf, sizeof buf, &found) == 0 && found ? found->pw_name : "uid" + std::to_string(cred.uid);
  }
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  return "operator:" + user + "@" + host + " via agent";
}

}  // namespace

int runEstopAgent(dds::Runtime& rt, const std::string& socket_path, int domain, std::ostream& log,
                  const std::function<bool()>& keep_going) {
  sockaddr_un addr{};
  if (socket_path.empty() || socket_path.size() >= sizeof addr.sun_path) {
    log << "undertow agent: socket path '" << socket_path << "': empty or longer than " << sizeof addr.sun_path - 1 << " bytes\n";
    return 1;
  }
  // The endpoints first, so that they are matched long before an e-stop.
  dds::Writer<idl::CampaignCommand>* writer = nullptr;
  try {
    writer = &rt.makeWriter<idl::CampaignCommand>(topics::kCampaignCommand, topics::kProfileCommand,
                                                   [](const idl::CampaignCommand& c) { return dds::check(c); });
  } catch (const std::runtime_error& e) {
    log << "undertow agent: this participant may not publish " << topics::kCampaignCommand << ": " << e.what() << "\n";
    return 1;
  }
  auto& beats = rt.makeReader<idl::Heartbeat>(topics::kHeartbeat, topics::kProfileHeartbeat,
                                              [](const idl::Heartbeat& h) { return dds::check(h); });
  std::memcpy(addr.sun_path, socket_path.c_str(), socket_path.size() + 1);
  addr.sun_family = AF_UNIX;
  const int listener = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  ::unlink(socket_path.c_str());  // a stale socket of an agent that died
  if (listener < 0 || ::bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(listener, 8) != 0 ||
      ::chmod(socket_path.c_str(), 0660) != 0) {
    log << "undertow agent: cannot listen on '" << socket_path << "': " << std::strerror(errno) << "\n";
    if (listener >= 0) ::close(listener);
    return 1;
  }
  log << "undertow agent: e-stops on '" << socket_path << "' (domain " << domain << ")" << std::endl;
  int matched = 0;
  while (keep_going()) {
    if (writer->matchedReaders() != matched) {
      matched = writer->matchedReaders();
      log << "undertow agent: " << topics::kCampaignCommand << " readers matched: " << matched << std::endl;
    }
    pollfd p{listener, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) {
      beats.take(0ms);  // keep the queue short: only heartbeats after a write count
      continue;
    }
    const int fd = ::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    std::string line;
    const auto f = readLine(fd, line, 1000ms) ? tabFields(line) : std::vector<std::string>{};
    if (f.size() != 4 || f[0] != "estop") {
      writeLine(fd, "refused\tbad request");
    } else if (f[1] != "-" && f[1] != std::to_string(domain)) {
      writeLine(fd, "refused\tthis agent serves domain " + std::to_string(domain) + ", not " + f[1]);
    } else {
      while (beats.take(0ms)) {
      }
      const std::string arm = f[2] == "-" ? std::string() : f[2];
      idl::CampaignCommand c;
      c.kind(idl::CAMPAIGN_ESTOP);
      c.issuer(peerIssuer(fd));
      c.note(f[3]);
      c.arm(arm);
      const auto o = sendOn(*writer, beats, CommandKind::Estop, c, arm, 5000ms, [fd](const CommandOutcome& first) {
        writeLine(fd, "sent\tfirst_write_unix_ns=" + std::to_string(first.first_write_unix_ns));
      });
      writeLine(fd, std::string("done\t") + (o.confirmed ? "0" : "1") + "\t" + o.message + " via agent" + outcomeFigures(o));
      log << "undertow agent: e-stop from " << c.issuer() << (arm.empty() ? "" : " for arm " + arm) << ": " << o.message
          << outcomeFigures(o) << std::endl;
    }
    ::close(fd);
  }
  ::close(listener);
  ::unlink(socket_path.c_str());
  return 0;
}

int echo(dds::Runtime& rt, const std::string& topic, std::ostream& out, int count, std::chrono::milliseconds timeout,
         const std::function<bool()>& keep_going) {
  std::function<std::optional<std::string>()> next;
  if (topic == "joint_state") {
    auto& r = rt.makeReader<idl::JointState>(topics::kJointState, topics::kProfileState);
    next = [&r]() -> std::optional<std::string> {
      auto s = r.take(100ms);
      if (!s) return std::nullopt;
      std::ostringstream o;
      o << std::fixed << std::setprecision(3) << s->source() << " seq=" << s->sequence_number() << " trial=" << s->trial_id()
        << (s->running() ? " running" : " idle") << " t=" << s->time_s() << " q=" << vec(s->q_rad()) << " qd=" << vec(s->qd_rad_s())
        << " u=" << vec(s->u_A());
      return o.str();
    };
  } else if (topic == "trial_result") {
    auto& r = rt.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
    next = [&r]() -> std::optional<std::string> {
      auto s = r.take(100ms);
      if (!s) return std::nullopt;
      std::ostringstream o;
      o << "trial=" << s->trial_id() << " motion=" << s->motion_id() << " status=" << trialStatus(s->status())
        << " samples=" << s->samples_completed() << " rms_rad=" << s->rms_joint_error_rad() << " wall_s=" << s->wall_time_s()
        << (s->reason().empty() ? "" : " reason=\"" + s->reason() + "\"");
      return o.str();
    };
  } else if (topic == "plan") {
    auto& r = rt.makeReader<idl::Plan>(topics::kPlan, topics::kProfileLatched);
    next = [&r]() -> std::optional<std::string> {
      auto s = r.take(100ms);
      if (!s) return std::nullopt;
      std::ostringstream o;
      o << "campaign=" << s->campaign_id() << " round=" << s->round() << " status=" << planStatus(s->status())
        << " t_opt_s=" << s->t_opt_s() << " samples=" << s->lambda_opt().size() << " solve_ms=" << s->solve_time_ms()
        << (s->reason().empty() ? "" : " reason=\"" + s->reason() + "\"");
      return o.str();
    };
  } else if (topic == "report") {
    auto& r = rt.makeReader<idl::CampaignReport>(topics::kCampaignReport, topics::kProfileLatched);
    next = [&r]() -> std::optional<std::string> {
      auto s = r.take(100ms);
      if (!s) return std::nullopt;
      std::ostringstream o;
      o << "campaign=" << s->campaign_id() << " state=" << stageName(s->stage()) << (s->detail().empty() ? "" : " detail=\"" + s->detail() + "\"")
        << (s->finished() ? " finished t_opt_s=" + std::to_string(s->t_opt_s()) + " trials=" + std::to_string(s->trials()) : "");
      return o.str();
    };
  } else {
    return -1;
  }
  int printed = 0;
  const auto end = Clock::now() + timeout;
  while (keep_going() && (count == 0 || printed < count) && (timeout.count() == 0 || Clock::now() < end)) {
    if (auto line = next()) {
      out << *line << std::endl;
      ++printed;
    }
  }
  return printed;
}

}  // namespace undertow::ops
