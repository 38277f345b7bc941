// Helper of encryption_netns_test.sh: one side of a CampaignCommand exchange
// over the tether profile (deploy/netns), with or without DDS-Security.
//
//   security_probe send|receive DOMAIN PARTICIPANT_FILE PROFILE QOS_FILE NOTE SECONDS [PKI_DIR IDENTITY]
//
// send: writes a CampaignCommand whose note is NOTE every 100 ms for SECONDS
// (exit 0 if a reader was matched at some point, 3 otherwise). receive: exits 0 after printing
// "received note=NOTE" for the first command with that note, 3 if none came
// within SECONDS. Exit 2 on a bad argument or configuration.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>

#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/topics.hpp"

int main(int argc, char** argv) {
  using namespace std::chrono_literals;
  namespace ud = undertow::dds;
  if (argc != 8 && argc != 10) {
    std::cerr << "usage: security_probe send|receive DOMAIN PARTICIPANT_FILE PROFILE QOS_FILE NOTE SECONDS [PKI_DIR IDENTITY]\n";
    return 2;
  }
  const std::string mode = argv[1], note = argv[6];
  const auto seconds = std::chrono::milliseconds(static_cast<long>(std::atof(argv[7]) * 1000));
  ud::RuntimeOptions o;
  o.service = "security_probe_" + mode;
  o.domain_id = std::atoi(argv[2]);
  o.participant_file = argv[3];
  o.participant_profile = argv[4];
  o.qos_file = argv[5];
  if (argc == 10) o.security = ud::securityFromDir(argv[8], argv[9]);
  try {
    ud::Runtime rt(o);
    const auto end = std::chrono::steady_clock::now() + seconds;
    if (mode == "send") {
      auto& w = rt.makeWriter<undertow::idl::CampaignCommand>(ud::topics::kCampaignCommand, ud::topics::kProfileCommand);
      undertow::idl::CampaignCommand c;
      c.kind(undertow::idl::CAMPAIGN_STOP);
      c.issuer("security_probe");
      c.note(note);
      int matched = 0;
      for (unsigned long long id = 1; std::chrono::steady_clock::now() < end; ++id) {
        c.command_id(id);
        w.write(c);
        matched = std::max(matched, w.matchedReaders());
        std::this_thread::sleep_for(100ms);
      }
      std::cout << "matched readers (max) " << matched << "\n";
      return matched > 0 ? 0 : 3;
    }
    if (mode == "receive") {
      auto& r = rt.makeReader<undertow::idl::CampaignCommand>(ud::topics::kCampaignCommand, ud::topics::kProfileCommand);
      const auto remaining = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
      auto c = r.takeIf([&](const undertow::idl::CampaignCommand& x) { return x.note() == note; }, remaining);
      if (!c) {
        std::cout << "nothing received\n";
        return 3;
      }
      std::cout << "received note=" << c->note() << "\n";
      return 0;
    }
    std::cerr << "security_probe: mode must be send or receive\n";
    return 2;
  } catch (const ud::SecurityError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const ud::QosError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
}
